"""Fixtures of the planner tests; the worlds themselves are in ``planner_fixtures``."""

import pytest
from planner_fixtures import city_world


@pytest.fixture
def city():
    return city_world()
