"""``skyrelay sim``: run the kinematic MAVLink swarm until interrupted (or for ``--duration`` seconds).

Prints one line per vehicle event (``t=  12.34s vehicle 3: mode AUTO.MISSION``) on stdout, after a
first line ``skyrelay sim: N vehicles, GCS ports A..B -> R, API ports C..D, control port P`` that
scripts can parse. The control channel is described in the ``sim`` package docstring.

More than ``--per-network`` (254) vehicles are sharded (:mod:`sim.process.shards`): network ``n`` (0-based)
has its own system ids 1.. and network 0's ports plus ``n * --network-stride`` (1000), and the
networks run in ``--processes`` child processes (default one per network up to the CPU count). Then
the first line is ``skyrelay sim: N vehicles in K networks over P processes (...)``, followed by one
line per network ``skyrelay sim: network n: <the single-network line>``, and event lines start with
``network n: ``. ``--fault``'s ``vehicle`` is then the global 0-based index; a control channel
(``--control-port P``) is one per network, on ``P + n`` (or any free port each with 0).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import queue
import re
import signal
import sys
import threading

__all__ = ["register"]

_PARSER: argparse.ArgumentParser | None = None  # kept to pass a sharded run's options on to its children

SUMMARY = "run simulated PX4 vehicles (MAVLink over UDP, PX4 SITL ports)"


def register(subparsers) -> None:
    global _PARSER
    p = _PARSER = subparsers.add_parser("sim", help=SUMMARY,
                              description="Run simulated PX4 vehicles (PX4 SITL's ports, modes and mission "
                                          "protocol) until interrupted, one line per vehicle event. More than "
                                          "--per-network (254) vehicles are sharded over MAVLink networks, each "
                                          "with its own system ids 1..: network n (0-based) uses network 0's "
                                          "ports plus n*--network-stride (1000), so network 1 is GCS 19570+i -> "
                                          "15550 and API 15580+i -> 15540..15549; the networks run in "
                                          "--processes child processes.")
    p.add_argument("--vehicles", type=int, default=1, metavar="N", help="number of vehicles (default 1)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--home", metavar="LAT,LON,ALT", help="home of vehicle 0 (others on a 5 m grid); "
                       "default PX4's 47.397742,8.545594,488")
    where.add_argument("--homes", metavar="FILE", help="one home per vehicle: JSON list or lat,lon,alt lines")
    p.add_argument("--speedup", default="1", metavar="S", help="simulated seconds per wall second, or 'max'")
    p.add_argument("--rate", type=float, default=50.0, metavar="HZ", help="physics rate (default 50)")
    p.add_argument("--world", metavar="FILE", help="world JSON: vehicles crash into its buildings")
    p.add_argument("--loss", type=float, default=0.0, metavar="P", help="datagram loss probability, every link")
    p.add_argument("--latency", type=float, default=0.0, metavar="MS", help="one-way link latency, milliseconds")
    p.add_argument("--signing-key", metavar="FILE", help="MAVLink 2 signing key (32 bytes, 64 hex, or a passphrase)")
    p.add_argument("--wind", default=None, metavar="E,N", help="steady wind, m/s toward east and north")
    p.add_argument("--station", action="append", default=[], metavar="LAT,LON[,RADIUS]",
                   help="a charging station (repeatable; radius metres, default 5)")
    p.add_argument("--fault", action="append", default=[], metavar="JSON",
                   help="a fault at start, as the control channel's faults op: "
                        "'{\"vehicle\": 1, \"motor_failure\": true}', '{\"link\": \"gcs\", \"outages\": [[30, 60]]}'")
    p.add_argument("--host", default="127.0.0.1", help="address the vehicles bind (default 127.0.0.1)")
    p.add_argument("--remote-host", default="127.0.0.1", help="where the links stream to (default 127.0.0.1)")
    p.add_argument("--gcs-port-base", type=int, default=18570, metavar="PORT", help="GCS link of vehicle i: PORT+i")
    p.add_argument("--gcs-remote-port", type=int, default=14550, metavar="PORT", help="GCS links stream to PORT")
    p.add_argument("--api-port-base", type=int, default=14580, metavar="PORT", help="API link of vehicle i: PORT+i")
    p.add_argument("--api-remote-base", type=int, default=14540, metavar="PORT",
                   help="API link of vehicle i streams to PORT+min(i, 9)")
    p.add_argument("--control-port", type=int, default=None, metavar="PORT",
                   help="JSON control channel on TCP 127.0.0.1:PORT (0 = any free port)")
    p.add_argument("--duration", type=float, default=None, metavar="S", help="stop after S simulated seconds")
    p.add_argument("--seed", type=int, default=0, help="seed of the fault random draws")
    p.add_argument("--autopilot", choices=("px4", "ardupilot"), default="px4",
                   help="personality on the wire: PX4 SITL (default) or ArduCopter 4.5 (modes, mission storage, texts)")
    p.add_argument("--tcp-port-base", default="auto", metavar="PORT",
                   help="MAVLink TCP server of vehicle i on PORT+10*i, as ArduPilot SITL (default: 5760 with "
                        "--autopilot ardupilot, none with px4; 'none' turns it off)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="set a vehicle parameter of every vehicle at start (repeatable), e.g. MIS_MAX_ITEMS=500")
    p.add_argument("--separation", default="10,5", metavar="H,V",
                   help="separation minima in metres, horizontal and vertical: closer is a near miss (10,5)")
    p.add_argument("--vehicle-radius", type=float, default=0.5, metavar="M",
                   help="each vehicle's radius for vehicle-vehicle collisions (default 0.5 m; 0: none)")
    p.add_argument("--sysid", type=int, default=1, metavar="N",
                   help="MAVLink system id of vehicle 0 (1..254, default 1); vehicle i has N+i")
    p.add_argument("--per-network", type=int, default=254, metavar="N",
                   help="vehicles per MAVLink network (1..254, default 254); more vehicles are sharded over "
                        "networks, each with its own system ids 1..")
    p.add_argument("--network-stride", type=int, default=1000, metavar="PORTS",
                   help="network n uses network 0's ports plus n*PORTS (default 1000: network 1 is 19570+i -> "
                        "15550 and 15580+i -> 15540..15549; 4 networks of 254 fit)")
    p.add_argument("--processes", type=int, default=None, metavar="P",
                   help="child processes of a sharded swarm (default: one per network, up to the CPU count)")
    p.add_argument("--shard", type=int, default=None, help=argparse.SUPPRESS)  # a child: run group K only
    p.add_argument("--quiet", action="store_true", help="print only the first line(s)")
    p.set_defaults(func=run)


def _stations(specs: list[str]) -> list[tuple[float, float, float]]:
    from sim.errors import SimConfigError

    out = []
    for spec in specs:
        try:
            parts = [float(x) for x in spec.split(",")]
        except ValueError:
            raise SimConfigError(f"--station {spec!r}: expected LAT,LON[,RADIUS]") from None
        if len(parts) not in (2, 3):
            raise SimConfigError(f"--station {spec!r}: expected LAT,LON[,RADIUS]")
        out.append((parts[0], parts[1], parts[2] if len(parts) == 3 else 5.0))
    return out


def _wind(spec: str | None) -> tuple[float, float]:
    from sim.errors import SimConfigError

    if not spec:
        return (0.0, 0.0)
    try:
        e, n = (float(x) for x in spec.split(","))
    except ValueError:
        raise SimConfigError(f"--wind {spec!r}: expected E,N in m/s") from None
    if not (math.isfinite(e) and math.isfinite(n)):
        raise SimConfigError(f"--wind {spec!r}: expected finite E,N in m/s")
    return (e, n)


def _params(specs: list[str]) -> dict[str, float]:
    from sim.errors import SimConfigError

    out = {}
    for spec in specs:
        name, eq, value = spec.partition("=")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            eq = ""
        if not eq or not name.strip():
            raise SimConfigError(f"--param {spec!r}: expected NAME=VALUE with a number")
    return out


def _tcp_base(spec: str, autopilot: str) -> int | None:
    from sim.errors import SimConfigError

    if spec == "auto":
        return 5760 if autopilot == "ardupilot" else None
    if spec == "none":
        return None
    try:
        return int(spec)
    except ValueError:
        raise SimConfigError(f"--tcp-port-base {spec!r}: expected a port, 'auto' or 'none'") from None


def _separation(spec: str) -> tuple[float, float]:
    from sim.errors import SimConfigError

    try:
        h, v = (float(x) for x in spec.split(","))
    except ValueError:
        raise SimConfigError(f"--separation {spec!r}: expected H,V in metres") from None
    return (h, v)


def _faults(specs: list[str], networks) -> list[tuple[int, dict, str]]:
    """``--fault`` specs -> ``(network, request, spec)``; a ``vehicle`` is the global index, made the
    network's; a fault without a vehicle goes to every network."""
    from sim.errors import SimConfigError

    total = sum(net.vehicles for net in networks)
    out = []
    for spec in specs:
        try:
            request = json.loads(spec)
        except json.JSONDecodeError as exc:
            raise SimConfigError(f"--fault {spec!r}: bad JSON ({exc.msg})") from None
        if not isinstance(request, dict):
            raise SimConfigError(f"--fault {spec!r}: expected a JSON object")
        g = request.get("vehicle")
        if isinstance(g, int) and not isinstance(g, bool) and len(networks) > 1:
            if not 0 <= g < total:
                raise SimConfigError(f"--fault {spec!r}: vehicle {g} is not in 0..{total - 1}")
            net = next(n for n in networks if n.first <= g < n.first + n.vehicles)
            out.append((net.index, {**request, "vehicle": g - net.first}, spec))
        else:
            out.extend((net.index, request, spec) for net in networks)
    return out


def _apply_fault(swarm, request: dict, spec: str) -> None:
    from sim.errors import SimConfigError
    from sim.swarm import serve_request

    reply = serve_request(swarm, json.dumps({**request, "op": "faults"}).encode())
    if not reply["ok"]:
        raise SimConfigError(f"--fault {spec!r}: {reply['error']}")


def _config(args: argparse.Namespace):
    """Network 0's configuration (all of it, when there is one network)."""
    from planner.world import World
    from sim import PX4_HOME, SwarmConfig, load_homes, load_key, parse_home, parse_speedup
    from sim.errors import SimConfigError

    if not 0.0 <= args.loss <= 1.0:
        raise SimConfigError(f"--loss must be a probability in [0, 1], got {args.loss}")
    if not (math.isfinite(args.latency) and args.latency >= 0):
        raise SimConfigError(f"--latency must be a finite number of ms >= 0, got {args.latency}")
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        raise SimConfigError(f"--duration must be a finite number of seconds > 0, got {args.duration}")
    if not (math.isfinite(args.rate) and args.rate > 0):
        raise SimConfigError(f"--rate must be a finite number of Hz > 0, got {args.rate}")
    if args.control_port is not None and not 0 <= args.control_port <= 65535:
        raise SimConfigError(f"--control-port must be in 0..65535, got {args.control_port}")
    if not 1 <= args.per_network <= 254:
        raise SimConfigError(f"--per-network must be in 1..254 (one byte of system ids), got {args.per_network}")
    world = World.load(args.world) if args.world else None
    return SwarmConfig(
        vehicles=min(args.vehicles, args.per_network),
        home=parse_home(args.home) if args.home else PX4_HOME,
        homes=load_homes(args.homes) if args.homes else None,
        speedup=parse_speedup(args.speedup), rate_hz=args.rate, world=world,
        signing_key=load_key(args.signing_key) if args.signing_key else None,
        loss=args.loss, latency_s=args.latency / 1000.0, seed=args.seed,
        host=args.host, remote_host=args.remote_host, gcs_port_base=args.gcs_port_base,
        gcs_remote_port=args.gcs_remote_port, api_port_base=args.api_port_base,
        api_remote_base=args.api_remote_base, wind_en=_wind(args.wind), sysid=args.sysid,
        separation_m=_separation(args.separation), vehicle_radius_m=args.vehicle_radius,
        params=_params(args.param), autopilot=args.autopilot,
        tcp_port_base=_tcp_base(args.tcp_port_base, args.autopilot))


def run(args: argparse.Namespace) -> int:
    from sim.errors import SimConfigError
    from sim.process import default_processes, group_networks, plan_networks

    networks = plan_networks(args.vehicles, _config(args), args.per_network, args.network_stride)
    faults = _faults(args.fault, networks)
    groups = group_networks(networks, default_processes(len(networks)) if args.processes is None else args.processes)
    if args.shard is not None:
        if not 0 <= args.shard < len(groups):
            raise SimConfigError(f"--shard must be in 0..{len(groups) - 1}, got {args.shard}")
        return _serve(groups[args.shard], args, faults, sharded=True)
    if len(networks) > 1:
        print(f"skyrelay sim: {args.vehicles} vehicles in {len(networks)} networks over {len(groups)} processes "
              f"(network n: network 0's ports + n*{args.network_stride}, its own system ids)", flush=True)
    if len(groups) == 1:
        return _serve(groups[0], args, faults, sharded=len(networks) > 1)
    return _supervise(groups, args)


def _ports_line(net, channel, sharded: bool) -> str:
    c, n = net.config, net.vehicles
    extra = f", control port {channel.port}" if channel is not None else ""
    if c.tcp_port_base is not None:
        extra += f", TCP ports {c.tcp_port(0)}..{c.tcp_port(n - 1)}"
    where = f"network {net.index}: " if sharded else ""
    return (f"skyrelay sim: {where}{n} vehicles, GCS ports {c.gcs_port(0)}..{c.gcs_port(n - 1)} -> "
            f"{c.gcs_remote_port}, API ports {c.api_port(0)}..{c.api_port(n - 1)} -> "
            f"{c.api_remote_port(0)}..{c.api_remote_port(n - 1)}{extra}")


def _build_swarms(networks, args: argparse.Namespace, faults: list[tuple[int, dict, str]], sharded: bool) -> list:
    """One swarm per network with its control channel, stations and faults, its ports line printed;
    every swarm made so far is stopped when one cannot be made."""
    from sim import Swarm
    from sim.swarm import ControlChannel

    swarms, channels = [], []
    try:
        for net in networks:
            swarms.append(Swarm(net.config))
            port = args.control_port and args.control_port + net.index  # 0: any free port, each
            channels.append(ControlChannel(swarms[-1], port) if args.control_port is not None else None)
        for net, swarm, channel in zip(networks, swarms, channels, strict=True):
            print(_ports_line(net, channel, sharded), flush=True)
            if not args.quiet:
                prefix = f"network {net.index}: " if sharded else ""
                swarm.listeners.append(lambda ev, prefix=prefix: print(f"{prefix}{ev}", flush=True))
            for lat, lon, r in _stations(args.station):
                swarm.add_station(lat, lon, r)
            for n, request, spec in faults:
                if n == net.index:
                    _apply_fault(swarm, request, spec)
    except BaseException:
        for swarm in swarms:
            swarm.stop()
        raise
    return swarms


def _serve(networks, args: argparse.Namespace, faults: list[tuple[int, dict, str]], sharded: bool) -> int:
    """Run ``networks`` in this process, one swarm each, until interrupted or ``--duration``."""
    swarms = _build_swarms(networks, args, faults, sharded)
    stop = threading.Event()
    previous = signal.signal(signal.SIGTERM, lambda *_: stop.set())
    parent = os.getppid()  # a child of a sharded run ends with its parent, also one killed outright
    try:
        if args.duration is not None and len(swarms) == 1:
            swarms[0].run_for(args.duration)
        else:
            for swarm in swarms:
                swarm.start()
            while not stop.wait(0.05) and all(s.error is None for s in swarms):
                if args.shard is not None and os.getppid() != parent:
                    break
                if args.duration is not None and min(s.t for s in swarms) >= args.duration:
                    break
    except KeyboardInterrupt:
        pass
    finally:
        signal.signal(signal.SIGTERM, previous)
        for swarm in swarms:
            swarm.stop()
        sys.stdout.flush()
    errors = [s.error for s in swarms if s.error is not None]
    if errors:
        print(f"skyrelay: error: the simulator stopped: {errors[0]}", file=sys.stderr)
        return 1
    return 0


def _child_args(args: argparse.Namespace, shard: int, processes: int) -> list[str]:
    """This run's options, as given, for child ``shard`` of ``processes``."""
    out: list[str] = []
    for action in _PARSER._actions:
        if not action.option_strings or action.dest in ("help", "shard", "processes"):
            continue
        value = getattr(args, action.dest, None)
        if value == action.default or value is None:
            continue
        flag = action.option_strings[-1]
        if isinstance(action, argparse._StoreTrueAction):
            out.append(flag)
        elif isinstance(action, argparse._AppendAction):
            for v in value:
                out += [flag, str(v)]
        else:
            out += [flag, str(value)]
    return [*out, "--processes", str(processes), "--shard", str(shard)]


_NETWORK_LINE = re.compile(r"^skyrelay sim: network (\d+): ")


def _supervise(groups, args: argparse.Namespace) -> int:
    """Run each group of networks in a child process; print their port lines in network order, then
    relay their event lines; stop them all when one fails, at SIGINT/SIGTERM, or when all end."""
    from sim.process import ShardChildren

    expected = sum(len(g) for g in groups)
    children = ShardChildren([_child_args(args, k, len(groups)) for k in range(len(groups))])
    stop = threading.Event()
    previous = signal.signal(signal.SIGTERM, lambda *_: stop.set())
    ports: dict[int, str] = {}
    pending: list[str] = []
    alive, failed = len(groups), 0
    try:
        while alive and not stop.is_set():
            try:
                k, line = children.lines.get(timeout=0.2)
            except queue.Empty:
                continue
            if line is None:
                alive -= 1
                code = children.procs[k].wait(timeout=10)
                if code:
                    failed = code
                    break
                continue
            m = _NETWORK_LINE.match(line)
            if m and len(ports) < expected:
                ports[int(m.group(1))] = line
                if len(ports) == expected:
                    print("\n".join([*(ports[n] for n in sorted(ports)), *pending]), flush=True)
            elif len(ports) < expected:
                pending.append(line)
            else:
                print(line, flush=True)
    except KeyboardInterrupt:
        pass
    finally:
        signal.signal(signal.SIGTERM, previous)
        codes = children.stop()
        sys.stdout.flush()
    return failed or next((c for c in codes if c and c > 0), 0)
