"""The examples in the missions docstrings run (they are the API's documentation)."""

from __future__ import annotations

import doctest
import importlib

import pytest

MODULES = ["missions.items", "missions.transfer", "missions.validation", "missions.thinning", "missions.fence",
           "missions.plan_file", "missions.wpl_file", "missions.track_geojson", "missions.modes",
           "missions.ardupilot_storage", "missions.px4_storage"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
