"""The vectorised stream builders give the same bytes as the one-vehicle pymavlink builders."""

from __future__ import annotations

import numpy as np
import pytest
from sim_harness import mission, run_until, start_mission

from sim.vehicle import build_message
from sim.wire import FAST_BUILDERS


@pytest.mark.parametrize("name", sorted(FAST_BUILDERS))
def test_fast_builders_match_the_reference(swarms, name):
    s = swarms(3, wind_en=(2.0, -1.0))
    for i in range(3):
        s.vehicle(i).inbox.load_plan(mission(s.vehicle(i).home_geo, [(16, 0, 0, 10 + i, ()), (16, 50, 20 * i, 10, ())]))
        start_mission(s, i)
    run_until(s, lambda: False, 6.3)
    s.set_vehicle_faults(2, gps_loss=True)
    cls, payloads = FAST_BUILDERS[name](s._stream_frame(), np.arange(3))
    for i in range(3):
        ref = build_message(name, s.vehicle(i))
        if ref is None:
            assert payloads[i] is None
            continue
        expect = ref.unpacker.pack(*[getattr(ref, f) for f in cls.ordered_fieldnames]).rstrip(b"\0") or b"\0"
        assert type(ref) is cls and payloads[i] == expect
    assert s.airborne.all()
