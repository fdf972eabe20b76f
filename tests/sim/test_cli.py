"""``skyrelay sim`` as a subprocess: the first line, event lines, the control channel, bad input."""

from __future__ import annotations

import json
import socket

import pytest
from sim_harness import _rng

from sim import ControlError, SwarmProcess
from sim.process import ports_free
from skyrelay.cli import main


def _ports():
    for _ in range(50):
        base = _rng.randrange(21000, 59000, 10)
        if ports_free(list(range(base, base + 40))):
            return base
    raise RuntimeError("no free ports")


def test_cli_runs_prints_events_and_serves_the_control_channel():
    base = _ports()
    p = SwarmProcess(["--vehicles", "2", "--speedup", "20", "--gcs-remote-port", str(base),
                      "--api-remote-base", str(base + 1), "--gcs-port-base", str(base + 20),
                      "--api-port-base", str(base + 30), "--fault", '{"vehicle": 0, "link": "api", "loss": 0.5}'])
    try:
        assert p.gcs_port_base == base + 20 and p.gcs_remote_port == base and p.vehicles == 2
        status = p.request("status")
        assert status["vehicles"] == 2 and status["ports"][1]["api"] == base + 31
        assert p.request("state", vehicle=0)["faults"]["links"]["api"]["loss"] == 0.5  # set at start
        p.request("add_parcel", parcel="box-1", enu=[0, 0, 0])
        p.request("faults", vehicle=1, motor_failure=True)
        p.request("faults", vehicle=0, link="gcs", loss=0.25, outages=[[100, 200]])
        state = p.request("state", vehicle=0)
        assert state["faults"]["links"]["gcs"]["loss"] == 0.25 and state["faults"]["links"]["gcs"]["outages"]
        assert p.request("custody", parcel="box-1")[0]["action"] == "placed"
        assert p.request("parcels")["box-1"]["holder"] is None
        events = p.request("events", since=0)
        assert any(e["sysid"] == 2 and "motor failure" in e["text"] for e in events)
        with pytest.raises(ControlError, match="probability"):
            p.request("faults", vehicle=0, loss=3)
        with pytest.raises(ControlError, match="unknown op"):
            p.request("no-such-op")
        with pytest.raises(ControlError, match="no vehicle 5"):
            p.request("state", vehicle=5)
        with socket.create_connection(("127.0.0.1", p.control_port), timeout=5) as raw:
            garbage = bytes(b for b in range(256) if b != ord("\n"))  # one line: no newline inside
            raw.sendall(b"{not json\n[1, 2]\n" + garbage + b"\n")
            buf = b""
            for _ in range(50):
                if buf.count(b"\n") >= 3:
                    break
                buf += raw.recv(4096)
            replies = [json.loads(x) for x in buf.splitlines()]
            assert [r["ok"] for r in replies] == [False, False, False]
            assert "bad JSON" in replies[0]["error"] and "JSON object" in replies[1]["error"]
        assert p.request("status")["vehicles"] == 2  # still serving after garbage
        assert p.wait_line("vehicle 2: motor failure") is not None
    finally:
        assert p.stop() == 0


def test_cli_bad_input_is_one_line_and_exit_2(tmp_path, capsys):
    bad = tmp_path / "homes.txt"
    bad.write_text("47.4,8.5,400\nnot a home\n")
    key = tmp_path / "empty.key"
    key.write_bytes(b"")
    for args, needle in [(["sim", "--loss", "2"], "--loss"), (["sim", "--homes", str(bad)], "line 2"),
                         (["sim", "--speedup", "0"], "--speedup"), (["sim", "--vehicles", "0"], "--vehicles"),
                         (["sim", "--signing-key", str(key)], "empty signing key"),
                         (["sim", "--world", str(tmp_path / "none.json")], "none.json")]:
        assert main(args) == 2, args
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("skyrelay: error:") and needle in lines[0], lines


def test_homes_file_places_each_vehicle(tmp_path):
    from sim_harness import open_swarm

    from sim import load_homes

    path = tmp_path / "homes.json"
    path.write_text('[[47.40, 8.54, 500], {"lat": 47.41, "lon": 8.55, "alt": 420}]')
    homes = load_homes(path)
    s = open_swarm(2, homes=homes)
    try:
        for i, (lat, lon, alt) in enumerate(homes):
            st = s.state(i)
            assert abs(st["lat"] - lat) < 1e-7 and abs(st["lon"] - lon) < 1e-7 and abs(st["alt"] - alt) < 1e-3
            assert st["home"] == [lat, lon, alt]
    finally:
        s.stop()
