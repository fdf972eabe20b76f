"""The dispatcher's request queue and handler, without a loop: orders queued together go to the core in
one go, a refused batch is retried order by order so only the bad one fails, and every other request
gets its answer or the core's error on its own future."""

from __future__ import annotations

import threading

import pytest

from fleet.dispatch.events import CancelOrder, NewOrder, NewOrders, NoFly, Notify
from fleet.dispatch.options import DispatchError
from fleet.dispatch.requests import RequestHandler, RequestKind, RequestQueue
from fleet.jobs import Job
from planner import Prism


class _Core:
    """Records the events handed to it; refuses any order whose id starts with ``bad``."""

    def __init__(self) -> None:
        self.events: list[object] = []

    def handle(self, event, now_s: float) -> list:
        jobs = event.jobs if isinstance(event, NewOrders) else (event.job,) if isinstance(event, NewOrder) else ()
        if any(j.id.startswith("bad") for j in jobs):
            raise DispatchError(f"order {next(j.id for j in jobs if j.id.startswith('bad'))}: refused")
        self.events.append((event, now_s))
        if isinstance(event, NoFly) and not event.lifted:
            return [Notify("no-fly-added", {"replanning": ["drone1"]})]
        return []

    def status(self) -> dict[str, int]:
        return {"delivered": 3}


def _job(job_id: str) -> Job:
    return Job(job_id, (10.0, 0.0, 0.0))


def _handler(core: _Core, executed: list) -> RequestHandler:
    return RequestHandler(core, executed.extend, clock_s=lambda: 12.5, intents_document=lambda: {"n": 0})


def test_orders_queued_together_reach_the_core_as_one_batch():
    core, executed, q = _Core(), [], RequestQueue()
    answers = [q.put(RequestKind.ORDER, _job(f"p{i}")) for i in range(3)]
    _handler(core, executed).carry_out(q.take_all())
    assert [type(e) for e, _ in core.events] == [NewOrders]
    assert core.events[0][1] == 12.5
    assert [a.result(timeout=0) for a in answers] == ["p0", "p1", "p2"]
    assert q.take_all() == []


def test_a_refused_batch_is_tried_order_by_order_and_only_the_bad_one_fails():
    core, q = _Core(), RequestQueue()
    good, bad, also_good = (q.put(RequestKind.ORDER, _job(i)) for i in ("p1", "bad2", "p3"))
    _handler(core, []).carry_out(q.take_all())
    assert [type(e) for e, _ in core.events] == [NewOrder, NewOrder]
    assert good.result(timeout=0) == "p1" and also_good.result(timeout=0) == "p3"
    with pytest.raises(DispatchError, match="order bad2: refused"):
        bad.result(timeout=0)


def test_each_kind_gets_its_answer_in_the_order_queued():
    core, q = _Core(), RequestQueue()
    zone = Prism.box(0.0, 0.0, 0.0, 5.0, 5.0, 50.0, id="z1")
    no_fly = q.put(RequestKind.NO_FLY, zone)
    cancel = q.put(RequestKind.CANCEL, "p7")
    lifted = q.put(RequestKind.NO_FLY_LIFTED, zone)
    status = q.put(RequestKind.STATUS, None)
    intents = q.put(RequestKind.INTENTS, None)
    _handler(core, []).carry_out(q.take_all())
    assert no_fly.result(timeout=0) == ["drone1"]
    assert cancel.result(timeout=0) == "p7"
    assert lifted.result(timeout=0) == "z1"
    assert status.result(timeout=0) == {"delivered": 3}
    assert intents.result(timeout=0) == {"n": 0}
    assert [type(e) for e, _ in core.events] == [NoFly, CancelOrder, NoFly]
    assert core.events[2][0].lifted


def test_the_queue_knows_the_loop_thread_and_an_unanswered_ask_times_out():
    q = RequestQueue()
    assert not q.loop_started and not q.on_loop_thread()
    q.serve_from_this_thread()
    assert q.loop_started and q.on_loop_thread()
    seen: list[bool] = []
    other = threading.Thread(target=lambda: seen.append(q.on_loop_thread()))
    other.start()
    other.join(timeout=5.0)
    assert seen == [False]
    with pytest.raises(TimeoutError):
        q.ask(RequestKind.STATUS, None, timeout_s=0.05)
