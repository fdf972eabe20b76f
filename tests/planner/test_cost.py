"""The energy cost against hand-computed examples."""

import math

import numpy as np
import pytest

from planner.cost import LENGTH_ONLY, EnergyCost, turn_angles_deg


def test_hand_computed_path_without_turn_weight():
    c = EnergyCost(w_length=1.0, w_climb=2.0, w_descent=0.5, w_turn=0.0)
    # up 10, across 50 (a 3-4-5 triangle), down 10
    pc = c.path_cost(np.array([[0, 0, 0], [0, 0, 10], [30, 40, 10], [30, 40, 0]], float))
    assert pc.length == pytest.approx(70.0)
    assert pc.climb == pytest.approx(10.0)
    assert pc.descent == pytest.approx(10.0)
    assert pc.turns == 2
    assert pc.turn_deg == pytest.approx(180.0)
    assert pc.cost == pytest.approx(70 + 2 * 10 + 0.5 * 10)


def test_turn_cost_counts_only_above_threshold():
    c = EnergyCost(w_length=1.0, w_climb=0.0, w_descent=0.0, w_turn=3.0, turn_threshold_deg=10.0)
    assert c.turn_cost(10.0) == 0.0
    assert c.turn_cost(9.0) == 0.0
    assert c.turn_cost(90.0) == pytest.approx(3.0 * math.pi / 2)
    # a 5 degree kink and a right angle: one turn
    a = math.radians(5)
    path = np.array([[0, 0, 0], [10, 0, 0], [10 + 10 * math.cos(a), 10 * math.sin(a), 0],
                     [10 + 10 * math.cos(a), 10 * math.sin(a) + 10, 0]])
    pc = c.path_cost(path)
    assert pc.turns == 1
    assert pc.length == pytest.approx(30.0)
    assert pc.cost == pytest.approx(30.0 + 3.0 * math.radians(85.0))


def test_repeated_points_are_not_turns():
    p = np.array([[0, 0, 5], [5, 0, 5], [5, 0, 5], [10, 0, 5]], float)
    assert list(turn_angles_deg(p)) == [0.0]
    assert EnergyCost().path_cost(p).turns == 0


def test_move_cost_vectorised_matches_scalar_and_triangle_inequality():
    c = EnergyCost()
    rng = np.random.default_rng(1)
    d = rng.normal(size=(200, 3)) * 20
    mc = c.move_cost(d)
    assert mc.shape == (200,)
    for i in range(5):
        dx, dy, dz = d[i]
        expect = math.sqrt(dx * dx + dy * dy + dz * dz) + 2.0 * max(dz, 0) + 0.5 * max(-dz, 0)
        assert mc[i] == pytest.approx(expect)
    # straight never costs more than via an intermediate point (admissible heuristic, sound pruning)
    e = rng.normal(size=(200, 3)) * 20
    assert np.all(c.move_cost(d + e) <= c.move_cost(d) + c.move_cost(e) + 1e-9)


def test_length_only_is_length():
    p = np.array([[0, 0, 0], [3, 4, 0], [3, 4, 12]], float)
    pc = LENGTH_ONLY.path_cost(p)
    assert pc.cost == pytest.approx(17.0) and pc.length == pytest.approx(17.0)


def test_short_paths_and_bad_weights():
    assert EnergyCost().path_cost(np.zeros((1, 3))).cost == 0.0
    with pytest.raises(ValueError, match="w_climb"):
        EnergyCost(w_climb=-1)
    with pytest.raises(ValueError, match="w_length"):
        EnergyCost(w_length=0)
