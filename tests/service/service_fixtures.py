"""A running ``skyrelay serve`` for the service tests: the real simulator (its own process, real UDP),
the real dispatcher on a real SQLite file, uvicorn on a free 127.0.0.1 port."""

from __future__ import annotations

import sys
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "skyrelay"))  # the small city of the dispatch tests

from dispatch_fixtures import small_city  # noqa: E402

from fleet.dispatch import Dispatcher, DispatchOptions  # noqa: E402
from fleet.telemetry import VehicleSpec  # noqa: E402
from skyrelay.service import Service  # noqa: E402
from skyrelay.sim_process import SimProcess  # noqa: E402

__all__ = ["running_service", "small_city", "TOKEN", "NEAR"]

TOKEN = "test-token-0123456789abcdef"
#: in the depot's cell (depot at (60, 80)): one leg each
NEAR = [(85.0, 95.0), (35.0, 65.0), (80.0, 60.0), (40.0, 100.0), (60.0, 108.0)]


@contextmanager
def running_service(tmp_path: Path, speedup: float = 30.0, started: bool = True):
    """(service, simulator): a run with no parcel yet, taking orders (``started=False``: the service not
    started yet, for a caller that starts it itself; it is stopped at the end either way)."""
    world, path, instance, homes, specs = small_city(tmp_path)
    instance = replace(instance, jobs=(), _table=None)
    stations = [tuple(world.to_geodetic([s.position])[0][:2]) for s in instance.model.stations]
    with SimProcess.start(homes, speedup=speedup, world_path=str(path), stations=stations) as sim:
        specs = [VehicleSpec(s.id, f"udpin:127.0.0.1:{sim.gcs_remote_port}", s.sysid, s.station) for s in specs]
        d = Dispatcher(world, instance, specs, tmp_path / "run.sqlite", DispatchOptions(algorithm="fjf", serve=True))
        d.plan_schedule()
        svc = Service(d, TOKEN, port=0,
                      place_parcel=lambda oid, enu: sim.request("add_parcel", parcel=oid, enu=enu), simulated=True)
        if started:
            svc.start()
        try:
            yield svc, sim
        finally:
            svc.stop()
