"""``wait_until``: the value the predicate gave when it held, or its last falsy value when time ran
out. (Calls and values only: no claim about how long anything took.)"""

from __future__ import annotations

from tests.waiting import wait_until


def test_it_returns_the_first_truthy_value_and_calls_no_more():
    answers = iter([None, 0, "ready", "too late"])
    calls = []

    def third_time() -> str | int | None:
        calls.append(1)
        return next(answers)

    assert wait_until(third_time, 60.0, interval_s=0.001) == "ready"
    assert len(calls) == 3


def test_when_time_runs_out_it_gives_the_last_falsy_value():
    given: list[list[int]] = []

    def never() -> list[int]:
        given.append([])  # a new falsy value each call
        return given[-1]

    assert wait_until(never, 0.02, interval_s=0.001) is given[-1]


def test_a_blocking_predicate_needs_no_interval():
    calls = []

    def on_the_fifth() -> bool:
        calls.append(1)
        return len(calls) == 5

    assert wait_until(on_the_fifth, 60.0, interval_s=0) is True
    assert len(calls) == 5
