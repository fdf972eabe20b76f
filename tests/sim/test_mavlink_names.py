"""The simulator names MAVLink numbers through pymavlink, never by module-scope ints of its own.

A module-scope name bound to an int literal (or a tuple of them) is refused when its name is one
pymavlink's ``common`` or ``ardupilotmega`` dialect defines, or starts with ``MAV_``: such a number is
the dialect's to name (``mavlink.MAV_RESULT_DENIED``, ``ardupilotmega.COPTER_MODE_LAND``)."""

from __future__ import annotations

import ast
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega
from pymavlink.dialects.v20 import common as mavlink

import sim

PACKAGE = Path(sim.__file__).parent


def _is_int_literal(node: ast.expr) -> bool:
    if isinstance(node, ast.Constant):
        return type(node.value) is int
    if isinstance(node, ast.Tuple):
        return bool(node.elts) and all(_is_int_literal(e) for e in node.elts)
    if isinstance(node, ast.BinOp):
        return _is_int_literal(node.left) and _is_int_literal(node.right)
    return False


def _names(target: ast.expr) -> list[str]:
    if isinstance(target, ast.Name):
        return [target.id]
    if isinstance(target, ast.Tuple):
        return [n for e in target.elts for n in _names(e)]
    return []


def _hand_written(source: str) -> list[str]:
    found = []
    for node in ast.parse(source).body:
        if isinstance(node, ast.Assign) and _is_int_literal(node.value):
            for name in (n for t in node.targets for n in _names(t)):
                if name.startswith("MAV_") or hasattr(mavlink, name) or hasattr(ardupilotmega, name):
                    found.append(name)
    return found


def test_the_check_finds_a_planted_constant():
    assert _hand_written("MAV_RESULT_DENIED = 2\nx = 1\n") == ["MAV_RESULT_DENIED"]
    assert _hand_written("A, MAV_CMD_NAV_LAST = 1, 95\n") == ["MAV_CMD_NAV_LAST"]
    assert _hand_written("EKF_ATTITUDE = 1 | 2\n") == ["EKF_ATTITUDE"]
    assert _hand_written("DENIED = mavlink.MAV_RESULT_DENIED\nMAX_LINE = 64\n") == []


def test_sim_has_no_hand_written_mavlink_constant():
    found = {str(p.relative_to(PACKAGE)): names for p in sorted(PACKAGE.rglob("*.py"))
             if (names := _hand_written(p.read_text(encoding="utf-8")))}
    assert found == {}
