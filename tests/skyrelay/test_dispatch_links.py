"""The dispatcher's vehicle links are opened once, whichever threads ask for them first: the service
reads the clock from its own thread while the loop opens the links in its own, and two openings bound
two readers to one ``udpin`` port (the vehicles' heartbeats went to the reader nobody waited on, and a
resumed run stood still). Real sockets on 127.0.0.1; no vehicle is needed to open a link."""

from __future__ import annotations

import socket
import threading

from dispatch_fixtures import small_city

from fleet.dispatch import Dispatcher, DispatchOptions
from fleet.telemetry import VehicleSpec


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_links_asked_for_by_many_threads_at_once_are_opened_once(tmp_path):
    world, _, instance, _, specs = small_city(tmp_path)
    port = _free_udp_port()
    specs = [VehicleSpec(s.id, f"udpin:127.0.0.1:{port}", s.sysid, s.station) for s in specs]
    d = Dispatcher(world, instance, specs, tmp_path / "run.sqlite", DispatchOptions(algorithm="fjf"))
    start, got = threading.Barrier(8), []

    def ask() -> None:
        start.wait(5.0)
        got.append(d.links)

    threads = [threading.Thread(target=ask) for _ in range(8)]
    try:
        for t in threads:
            t.start()
        for t in threads:
            t.join(10.0)
        assert len(got) == 8 and all(x is got[0] for x in got)
        readers = [t for t in threading.enumerate() if t.name == f"mavlink udpin:127.0.0.1:{port}"]
        assert len(readers) == 1, [t.name for t in readers]
    finally:
        d.close()


def test_a_vehicle_not_heard_yet_is_silent_since_the_links_opened_not_for_ever(tmp_path):
    """A resumed run's first turn can come before the vehicles' next messages are read: a vehicle never
    heard is silent for as long as the links have been open (the core takes it out after its link
    timeout), not for an infinite time (it was taken out at once, with every other)."""
    from fleet.telemetry import VehicleLinks

    port = _free_udp_port()
    links = VehicleLinks([VehicleSpec("a", f"udpin:127.0.0.1:{port}", 1, 0)])
    try:
        first = links.silent_s("a")
        assert 0.0 <= first < 5.0
        assert links.state("a").heard_wall_s == 0  # nothing was heard: the silence is the links' age
    finally:
        links.close()
