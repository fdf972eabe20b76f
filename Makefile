# Two commands set everything up on a fresh clone: `make demo` and `make test`.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test test-fast test-sitl bench lint typecheck venv clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test,dev]'
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/skyrelay world info data/helsinki.json
	$(VENV)/bin/skyrelay demo

# Two workers (pytest-xdist), as many as CI's cores: most of the suite waits on simulators flying
# faster than real time, each wanting a core; the slowest tests are listed at the end.
TEST_WORKERS ?= 2
test: $(STAMP)
	$(PY) -m pytest -n $(TEST_WORKERS) --dist worksteal --durations=15 -rs

# The tests that start no simulator, SITL, browser or subprocess (tests/conftest.py marks the others
# `slow`; with SKYRELAY_TEST_FAST=1 a test not marked that starts one fails, naming it).
test-fast: $(STAMP)
	SKYRELAY_TEST_FAST=1 $(PY) -m pytest -m "not slow" -n $(TEST_WORKERS) --dist worksteal --durations=10

# Only the tests against real PX4 and ArduCopter SITL (they skip, saying why, without
# SKYRELAY_PX4_SITL / SKYRELAY_ARDUPILOT_SITL); one worker: a real SITL wants a core of its own.
test-sitl: $(STAMP)
	$(PY) -m pytest -m sitl -n 1 -rs --durations=15

bench: $(STAMP)
	$(PY) -m pip install --quiet -e '.[bench]' || echo "OMPL not installable here: OMPL columns will be empty"
	@for b in bench/*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

lint: $(STAMP)
	$(VENV)/bin/ruff check .

# mypy over the modules listed in pyproject.toml's [tool.mypy] `files` (the typed ones; the list grows).
typecheck: $(STAMP)
	$(PY) -m mypy

clean:
	rm -rf $(VENV) demo-out .pytest_cache .mypy_cache
