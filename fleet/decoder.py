"""Algorithm 9: decode an order of operations into a schedule (compiled with numba).

Given an order of operation ids, each operation in turn goes to the drone, among the drones based at its
candidate stations, that **finishes it first**, starting no earlier than the drone's own previous work
ends, than the job's previous operation allows, and than the battery allows. Ties (Algorithm 9's strict
``<`` keeps the first one found): candidate stations are tried cheapest round trip first, and a station's
drones by the time they got home, so a tie goes to the cheaper station and to the drone that has waited
(and charged) longest.

Battery (assumptions 5 and 7): measured in seconds of flight, full (``capacity_s``) at the start; a drone
idle at home charges at ``charge_rate`` seconds of flight per second, up to full. So a drone is described
by ``ready`` (back home from its last operation) and ``full_at`` (when it would be full if left idle),
and its battery at ``t >= ready`` is ``capacity - rate * max(0, full_at - t)``. An operation of energy
``e`` may start at ``t`` when that is ``>= e``; the earliest such start is
``max(release, ready, full_at - (capacity - e) / rate)``: the recharge wait of Algorithm 9 is the part
beyond ``max(release, ready)``. This closed form lets the inner loop stop at the first drone of a
station that is ready and charged enough at the release time: no later drone there can finish earlier.

Without idle charging (``charge_while_idle=False``, the other reading of getRequiredRechargeTime), a
drone's battery rises only in the wait just before a flight it is too short for, by exactly what that
flight needs; ties then go to the first drone of the first (cheapest) station.

When the next operation of a job may start (``handoff``): ``"home"`` (0), after the previous drone is
back home, which is what the thesis' flat k = 15 figures imply; or ``"dropped"`` (1), as soon as the
parcel is put down at the station.

Orders are **repaired** before decoding (:func:`repair`): the k-th occurrence of job j's operations in
the order becomes job j's k-th remaining operation, so any permutation is a valid order; and with
priorities, all operations of higher-priority jobs come first (a stable partition), so express jobs are
served first.
"""

from __future__ import annotations

import numpy as np

try:  # numba is a dependency; without it the same code runs as plain Python (slowly)
    from numba import njit
except ImportError:  # pragma: no cover
    def njit(*args, **kwargs):
        if args and callable(args[0]):
            return args[0]
        return lambda f: f

__all__ = ["HANDOFF", "DecoderState", "Decoder", "initial_state"]

HANDOFF = {"home": 0, "dropped": 1}


class DecoderState:
    """Where the fleet stands before decoding: per drone ``ready`` and ``full_at`` (s), per job the
    ``release`` of its next operation (s) and ``next_op`` (its id; ``first + count`` when done).

    A removed drone has ``ready = inf``: the decoder never picks it.
    """

    def __init__(self, ready: np.ndarray, full_at: np.ndarray, release: np.ndarray, next_op: np.ndarray):
        self.ready = np.asarray(ready, dtype=np.float64)
        self.full_at = np.asarray(full_at, dtype=np.float64)
        self.release = np.asarray(release, dtype=np.float64)
        self.next_op = np.asarray(next_op, dtype=np.int64)


def initial_state(table) -> DecoderState:
    """Every drone home and full at t = 0, every job at its release time with all operations to do."""
    n = table.n_drones
    return DecoderState(np.zeros(n), np.zeros(n), table.release.copy(), table.first.copy())


@njit(cache=True)
def _repair(order, op_job, op_class, n_classes, next_op, out):
    n = order.shape[0]
    if n_classes > 1:
        counts = np.zeros(n_classes + 1, dtype=np.int64)
        for i in range(n):
            counts[op_class[order[i]] + 1] += 1
        for c in range(n_classes):
            counts[c + 1] += counts[c]
        tmp = np.empty(n, dtype=np.int64)
        for i in range(n):
            c = op_class[order[i]]
            tmp[counts[c]] = order[i]
            counts[c] += 1
    else:
        tmp = order
    nxt = next_op.copy()
    for i in range(n):
        j = op_job[tmp[i]]
        out[i] = nxt[j]
        nxt[j] += 1


@njit(cache=True)
def _decode(order, op_job, opt_ptr, opt_station, opt_time, opt_energy, opt_drop, drone_ptr,
            capacity, rate, handoff, energy_weight, idle, ready0, full0, release0, slots0,
            start, end, drone, option):
    ready = ready0.copy()
    full_at = full0.copy()
    release = release0.copy()
    slots = slots0.copy()  # per station, its drones by ready time (ascending)
    inv_rate = 1.0 / rate
    makespan = 0.0
    for i in range(order.shape[0]):
        o = order[i]
        j = op_job[o]
        r = release[j]
        best = np.inf  # finish time + energy_weight * energy of the best choice so far
        best_end = 0.0
        best_slot = -1
        best_c = -1
        best_start = 0.0
        for c in range(opt_ptr[o], opt_ptr[o + 1]):
            p = opt_time[c]
            penalty = energy_weight * opt_energy[c]
            if r + p + penalty >= best:
                if energy_weight == 0.0:
                    break  # options come cheapest first: none of the rest can finish earlier
                continue
            slack = (capacity - opt_energy[c]) * inv_rate
            s = opt_station[c]
            g_best = np.inf
            for k in range(drone_ptr[s], drone_ptr[s + 1]):
                d = slots[k]
                g = ready[d]
                if g >= g_best:
                    break  # sorted by ready: no later drone can start earlier
                h = full_at[d] - slack
                if h > g:
                    g = h
                if g < g_best:
                    g_best = g
                    t = r if r > g else g
                    f = t + p
                    if f + penalty < best:
                        best = f + penalty
                        best_end = f
                        best_slot = k
                        best_c = c
                        best_start = t
                if g <= r:
                    break  # ready and charged at the release: nobody here finishes earlier
        if best_slot < 0:
            return -1.0 - i  # no drone can fly operation at position i
        d = slots[best_slot]
        deficit = full_at[d] - best_start
        if deficit < 0.0:
            deficit = 0.0
        battery_end = capacity - rate * deficit - opt_energy[best_c]
        best = best_end
        ready[d] = best
        full_at[d] = best + (capacity - battery_end) * inv_rate
        release[j] = best if handoff == 0 else best_start + opt_drop[best_c]
        # keep the station's drones sorted by ready time
        k = best_slot
        last = drone_ptr[opt_station[best_c] + 1] - 1
        while k < last and ready[slots[k + 1]] <= best:
            slots[k] = slots[k + 1]
            k += 1
        slots[k] = d
        start[o] = best_start
        end[o] = best
        drone[o] = d
        option[o] = best_c
        if best > makespan:
            makespan = best
    return makespan


@njit(cache=True)
def _decode_noidle(order, op_job, opt_ptr, opt_station, opt_time, opt_energy, opt_drop, drone_ptr,
                   capacity, rate, handoff, energy_weight, idle, ready0, full0, release0, slots0,
                   start, end, drone, option):
    """Algorithm 9 when drones charge only in the wait before a flight that needs it."""
    ready = ready0.copy()
    release = release0.copy()
    n = ready.shape[0]
    battery = np.zeros(n)
    for d in range(n):
        if ready0[d] < np.inf:
            b = capacity - rate * (full0[d] - ready0[d])
            battery[d] = 0.0 if b < 0.0 else (capacity if b > capacity else b)
    inv_rate = 1.0 / rate
    makespan = 0.0
    for i in range(order.shape[0]):
        o = order[i]
        j = op_job[o]
        r = release[j]
        best = np.inf
        best_end = 0.0
        best_d = -1
        best_c = -1
        best_start = 0.0
        for c in range(opt_ptr[o], opt_ptr[o + 1]):
            p = opt_time[c]
            e = opt_energy[c]
            penalty = energy_weight * e
            if r + p + penalty >= best:
                if energy_weight == 0.0:
                    break
                continue
            s = opt_station[c]
            for d in range(drone_ptr[s], drone_ptr[s + 1]):
                t = ready[d] if ready[d] > r else r
                if battery[d] < e:
                    t += (e - battery[d]) * inv_rate
                f = t + p
                if f + penalty < best:
                    best = f + penalty
                    best_end = f
                    best_d = d
                    best_c = c
                    best_start = t
        if best_d < 0:
            return -1.0 - i
        d = best_d
        e = opt_energy[best_c]
        b = battery[d] if battery[d] > e else e
        battery[d] = b - e
        ready[d] = best_end
        release[j] = best_end if handoff == 0 else best_start + opt_drop[best_c]
        start[o] = best_start
        end[o] = best_end
        drone[o] = d
        option[o] = best_c
        if best_end > makespan:
            makespan = best_end
    return makespan


@njit(cache=True)
def _decode_many(orders, needs, op_job, op_class, n_classes, next_op, opt_ptr, opt_station, opt_time,
                 opt_energy, opt_drop, drone_ptr, capacity, rate, handoff, energy_weight, idle, ready0, full0,
                 release0, slots0, n_total, out_makespan):
    m = orders.shape[1]
    fixed = np.empty(m, dtype=np.int64)
    start = np.empty(n_total, dtype=np.float64)
    end = np.empty(n_total, dtype=np.float64)
    drone = np.empty(n_total, dtype=np.int64)
    option = np.empty(n_total, dtype=np.int64)
    for k in range(orders.shape[0]):
        if not needs[k]:
            continue
        _repair(orders[k], op_job, op_class, n_classes, next_op, fixed)
        orders[k, :] = fixed
        if idle:
            out_makespan[k] = _decode(fixed, op_job, opt_ptr, opt_station, opt_time, opt_energy, opt_drop,
                                      drone_ptr, capacity, rate, handoff, energy_weight, idle, ready0, full0,
                                      release0, slots0, start, end, drone, option)
        else:
            out_makespan[k] = _decode_noidle(fixed, op_job, opt_ptr, opt_station, opt_time, opt_energy,
                                             opt_drop, drone_ptr, capacity, rate, handoff, energy_weight, idle,
                                             ready0, full0, release0, slots0, start, end, drone, option)


class Decoder:
    """Algorithm 9 bound to one operation table and one starting state (see the module docstring)."""

    def __init__(self, table, handoff: str = "home", state: DecoderState | None = None,
                 energy_weight: float = 0.0, charge_while_idle: bool = True):
        """``table``: :class:`fleet.jobs.OperationTable`; ``handoff``: "home" or "dropped"; ``state``: where
        the fleet stands (default: all home and full at 0); ``energy_weight``: 0 for Algorithm 9, > 0 to
        minimise ``finish + energy_weight * energy`` instead (:mod:`fleet.schedulers.memetic`);
        ``charge_while_idle``: False to charge only in the wait before a flight that needs it."""
        if handoff not in HANDOFF:
            raise ValueError(f"handoff must be one of {sorted(HANDOFF)}, got {handoff!r}")
        self.table = table
        self.handoff = handoff
        self.energy_weight = float(energy_weight)
        self.charge_while_idle = bool(charge_while_idle)
        self.state = state if state is not None else initial_state(table)
        pri = table.priority[table.op_job]
        levels = np.unique(pri)[::-1]
        self.op_class = np.searchsorted(-levels, -pri).astype(np.int64)
        self.n_classes = int(len(levels))
        remaining = [np.arange(self.state.next_op[j], table.first[j] + table.count[j])
                     for j in range(len(table.jobs))]
        # each station's drones by ready time, then by full_at, then by id: ties go to the drone that
        # has waited (and charged) longest
        st = self.state
        keys = np.lexsort((np.arange(table.n_drones), st.full_at, st.ready, table.drone_station))
        self.slots = keys.astype(np.int64)
        self.remaining = np.concatenate(remaining).astype(np.int64) if remaining else np.zeros(0, np.int64)

    @property
    def n(self) -> int:
        """How many operations an order holds (the remaining ones)."""
        return int(self.remaining.shape[0])

    def _args(self):
        t = self.table
        return (t.opt_ptr, t.opt_station, t.opt_time, t.opt_energy, t.opt_drop, t.drone_ptr,
                t.capacity_s, t.charge_rate, HANDOFF[self.handoff], self.energy_weight,
                int(self.charge_while_idle))

    def repair(self, order: np.ndarray) -> np.ndarray:
        """A precedence- (and priority-) respecting copy of an order of the remaining operation ids."""
        out = np.empty(len(order), dtype=np.int64)
        _repair(np.asarray(order, dtype=np.int64), self.table.op_job, self.op_class, self.n_classes,
                self.state.next_op, out)
        return out

    def decode(self, order: np.ndarray) -> dict[str, np.ndarray | float]:
        """Decode one order (repaired first): per operation ``start``, ``end`` (s), ``drone``, ``option``
        (NaN / -1 for operations not in the order) and the ``makespan`` (s)."""
        fixed = self.repair(order)
        n = self.table.n_ops
        start = np.full(n, np.nan)
        end = np.full(n, np.nan)
        drone = np.full(n, -1, dtype=np.int64)
        option = np.full(n, -1, dtype=np.int64)
        s = self.state
        kernel = _decode if self.charge_while_idle else _decode_noidle
        f = kernel(fixed, self.table.op_job, *self._args(), s.ready, s.full_at, s.release, self.slots,
                   start, end, drone, option)
        if f < 0:
            o = int(fixed[int(-1.0 - f)])
            op = self.table.operations[o]
            raise_no_drone(self.table, op)
        return {"order": fixed, "start": start, "end": end, "drone": drone, "option": option,
                "makespan": float(f)}

    def makespans(self, orders: np.ndarray, needs: np.ndarray | None = None,
                  out: np.ndarray | None = None) -> np.ndarray:
        """Repair ``orders`` (P, n) **in place** and decode each row whose ``needs`` is true; the makespans
        (s) go to ``out`` (P,). A row no drone can fly gets a negative value."""
        orders = np.ascontiguousarray(orders, dtype=np.int64)
        p = orders.shape[0]
        needs = np.ones(p, dtype=np.bool_) if needs is None else np.asarray(needs, dtype=np.bool_)
        out = np.zeros(p) if out is None else out
        s = self.state
        t = self.table
        _decode_many(orders, needs, t.op_job, self.op_class, self.n_classes, s.next_op, *self._args(),
                     s.ready, s.full_at, s.release, self.slots, t.n_ops, out)
        return out


def raise_no_drone(table, op) -> None:
    from fleet.errors import ScheduleError

    job = table.jobs[op.job]
    raise ScheduleError(f"job {job.id}: no remaining drone can fly operation {op.index}")
