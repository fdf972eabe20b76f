"""A table extended with new jobs (orders arriving during a run) is the table built for all the jobs."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from fleet.instance import thesis_instance
from fleet.jobs import StationGraph, build_operations, extend_operations, operations_for


def test_extending_a_table_gives_the_table_of_all_the_jobs():
    inst = thesis_instance(30, 2, seed=4)
    whole = inst.table()
    first = replace(inst, jobs=inst.jobs[:11], _table=None).table()
    graph = StationGraph(inst.model, inst.legs, inst.capacity_s)
    grown = extend_operations(extend_operations(first, inst.jobs[11:20], graph), inst.jobs[20:], graph)
    assert grown.jobs == whole.jobs and grown.routes == whole.routes and grown.operations == whole.operations
    for name in ("first", "count", "op_job", "op_index", "opt_ptr", "opt_station", "opt_time", "opt_drop",
                 "priority", "release", "drone_ptr"):
        assert np.array_equal(getattr(grown, name), getattr(whole, name)), name
    again = build_operations(inst.model, inst.jobs, inst.legs, inst.capacity_s, inst.charge_rate, graph=graph)
    assert again.operations == whole.operations
    one = operations_for(graph, inst.jobs[25])
    assert [o.options for o in one] == [o.options for o in whole.operations if o.job == 25]
