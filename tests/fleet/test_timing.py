"""The timing model against closed forms (straight, climb, landing), and the shape of turns and holds.

The closed forms are written here from the controller's rules (accelerate at ``a`` to cruise, brake on
``sqrt(2 a d)``, pass the waypoint at the acceptance radius), not from fleet.timing's code.
"""

import math
from dataclasses import replace

import numpy as np
import pytest

from fleet.timing import delivery_path, delivery_timeline, flight_energy_j, flight_timeline
from planner.cost import EnergyCost
from planner.kinematics import DEFAULT_KINEMATICS, PX4_PARAM_NAMES, Kinematics

K10 = DEFAULT_KINEMATICS.at_speed(10.0)


def _level(path):
    return flight_timeline(np.array(path, dtype=float), K10, ground_start=False, ground_end=False)


def test_straight_level_leg_matches_the_trapezoid_with_the_acceptance_radius():
    L, v, a, r = 200.0, 10.0, K10.acc_hor_mps2, K10.acceptance_m
    expected = v / a + (L - v * v / a) / v + (v - math.sqrt(2 * a * r)) / a
    tl = _level([[0, 0, 30], [L, 0, 30]])
    assert tl.duration_s == pytest.approx(expected, rel=0.01)
    assert tl.airborne_s == pytest.approx(tl.duration_s, abs=0.05)


def test_take_off_climb_and_landing_follow_the_vertical_rates():
    k = DEFAULT_KINEMATICS
    tl = flight_timeline(np.array([[0, 0, 0], [0, 0, 40], [0, 0, 0]], dtype=float), k)
    climb = tl.times_s[1]
    # 40 m at 3 m/s, plus the time to reach the rate (v/a_z) less the 0.5 m arrival tolerance
    assert 40 / k.up_mps < climb < 40 / k.up_mps + k.up_mps / k.acc_ver_mps2 + 0.5
    land = tl.times_s[2] - tl.times_s[1]
    expected = (40 - k.land_alt1_m) / k.down_mps + k.land_alt1_m / k.land_mps
    assert land == pytest.approx(expected, rel=0.03)
    assert tl.duration_s == pytest.approx(tl.times_s[-1] + k.disarm_land_s)
    assert tl.airborne_s == pytest.approx(tl.times_s[-1], abs=0.3)  # the first 5 cm are on the ground


def test_a_sharper_turn_takes_longer_and_braking_for_each_waypoint_costs_time():
    straight = _level([[0, 0, 30], [200, 0, 30]]).duration_s
    square = _level([[0, 0, 30], [100, 0, 30], [100, 100, 30]]).duration_s
    back = _level([[0, 0, 30], [100, 0, 30], [0, 0, 30]]).duration_s
    gentle = _level([[0, 0, 30], [100, 0, 30], [200, 30, 30]]).duration_s
    gentle_straight = _level([[0, 0, 30], [100 + math.hypot(100, 30), 0, 30]]).duration_s
    assert straight < square < back
    assert gentle_straight < gentle < square + 1.0
    # the controller brakes toward every waypoint (to sqrt(2 a r) at the radius), collinear or not
    split = _level([[0, 0, 30], [100, 0, 30], [200, 0, 30]]).duration_s
    assert split > straight + 1.0


def test_a_hold_adds_its_seconds_and_the_vehicle_stays_put():
    path = [[0, 0, 0], [0, 0, 30], [100, 0, 30], [100, 0, 0]]
    plain = flight_timeline(np.array(path, dtype=float), K10)
    held = flight_timeline(np.array(path, dtype=float), K10, holds=[(2, 7.0)])
    assert held.duration_s == pytest.approx(plain.duration_s + 7.0, abs=0.05)
    t_arrive = held.times_s[2]
    np.testing.assert_allclose(held.at(t_arrive + 3.5), [100, 0, 30])
    assert held.time_at(2) == pytest.approx(t_arrive + 7.0)
    # hovering costs its power (and whatever the settling around the point costs)
    assert flight_energy_j(held, K10) >= flight_energy_j(plain, K10) + 7.0 * K10.hover_w - 1.0


def test_take_off_point_is_inserted_when_the_first_waypoint_is_not_overhead():
    tl = flight_timeline(np.array([[0, 0, 0], [50, 0, 20], [50, 0, 0]], dtype=float), K10, holds=[(1, 2.0)])
    np.testing.assert_allclose(tl.points[1], [0, 0, 20])
    assert tl.holds == ((2, 2.0),)
    assert np.all(np.diff(tl.times_s) > 0)
    np.testing.assert_allclose(tl.at(0.0), [0, 0, 0])
    np.testing.assert_allclose(tl.at(1e6), [50, 0, 0])


def test_faster_vehicles_fly_faster_and_params_change_the_timeline():
    path = np.array([[0, 0, 0], [0, 0, 40], [300, 0, 40], [300, 0, 0]], dtype=float)
    slow = flight_timeline(path, Kinematics.from_params({"MPC_Z_VEL_MAX_DN": 1.0}).at_speed(10))
    base = flight_timeline(path, K10)
    fast = flight_timeline(path, Kinematics.from_params({"MPC_Z_VEL_MAX_DN": 3.0, "MPC_ACC_HOR": 5.0}).at_speed(10))
    assert slow.duration_s > base.duration_s > fast.duration_s


def test_delivery_timeline_has_the_grab_and_release_hovers_low_over_the_stations():
    parts = [np.array([[0, 0, 40], [300, 0, 40]]), np.array([[300, 0, 40], [300, 300, 40]]),
             np.array([[300, 300, 40], [0, 0, 40]])]
    tl, (grab, release) = delivery_timeline((0, 0, 0), (300, 0, 0), (300, 300, 0), parts, K10)
    np.testing.assert_allclose(tl.points[grab], [300, 0, 1.5])
    np.testing.assert_allclose(tl.points[release], [300, 300, 1.5])
    assert dict(tl.holds) == {grab: K10.gripper_hold_s, release: K10.gripper_hold_s}
    path, holds, _ = delivery_path((0, 0, 0), (300, 0, 0), (300, 300, 0), parts)
    assert len(path) == len(tl.points) and holds[0][0] == grab
    # 1.02 km at 10 m/s, 38.5 m down and up at each station, two holds, 40 m up and down at home
    cruise = (600 + math.hypot(300, 300)) / 10
    lower = cruise + 2 * (38.5 / 1.5 + 38.5 / 3 + 2.0) + 40 / 3 + 30 / 1.5 + 10 / 0.7
    assert lower < tl.duration_s < lower * 1.1


def test_energy_counts_the_track_and_the_airborne_time():
    tl = _level([[0, 0, 30], [200, 0, 30]])
    flown = 200.0 - K10.acceptance_m  # the leg ends at the acceptance radius
    assert tl.cost_m == pytest.approx(flown, abs=0.5)
    assert flight_energy_j(tl, K10) == pytest.approx(K10.j_per_m * tl.cost_m + K10.hover_w * tl.airborne_s)
    no_turns = flight_timeline(np.array([[0, 0, 30], [200, 0, 30]], dtype=float), K10, ground_start=False,
                               ground_end=False, cost=EnergyCost(w_turn=0.0))
    square = flight_timeline(np.array([[0, 0, 30], [100, 0, 30], [100, 100, 30]], dtype=float), K10,
                             ground_start=False, ground_end=False)
    assert square.cost_m > no_turns.cost_m + EnergyCost().w_turn * math.pi / 2 * 0.9  # about a right angle


def test_kinematics_from_params_keeps_defaults_for_missing_or_bad_values():
    k = Kinematics.from_params({"MPC_XY_CRUISE": 8, "MPC_Z_VEL_MAX_UP": 0.0, "MPC_ACC_HOR": float("nan"),
                                "UNRELATED": 3})
    assert k.cruise_mps == 8 and k.up_mps == DEFAULT_KINEMATICS.up_mps and k.acc_hor_mps2 == 3.0
    assert Kinematics.from_params(k.to_params()) == replace(k, gripper_hold_s=DEFAULT_KINEMATICS.gripper_hold_s)
    assert DEFAULT_KINEMATICS.at_speed(30).cruise_mps == DEFAULT_KINEMATICS.max_hor_mps
    with pytest.raises(ValueError, match="cruise_mps"):
        Kinematics(cruise_mps=0)


def test_the_simulator_reads_its_defaults_from_the_table():
    from sim.wire import DEFAULTS, ParameterTable

    table = ParameterTable()
    for field, name in PX4_PARAM_NAMES.items():
        assert table[name] == getattr(DEFAULT_KINEMATICS, field) == DEFAULTS[name][0]


@pytest.mark.parametrize("bad", [np.zeros((0, 3)), np.array([[0, 0, np.nan], [1, 1, 1]])])
def test_bad_paths_are_refused(bad):
    with pytest.raises(ValueError, match="flight path"):
        flight_timeline(bad)


def test_a_hold_outside_the_path_is_refused():
    with pytest.raises(ValueError, match="hold at point 5"):
        flight_timeline(np.array([[0, 0, 0], [0, 0, 10]], dtype=float), holds=[(5, 1.0)])
