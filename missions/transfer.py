"""The MAVLink mission transfer, both sides, sans-I/O: no sockets, no threads, no clock of its own.

One protocol implementation serves both ends: :class:`MissionClientTransfer` (the ground station: our
pymavlink client in :mod:`missions.client`) and :class:`MissionTransferServer` (the vehicle: the ``sim``
package's mission server, and in-test responders). Both are driven the same way:

* ``handle(msg, now_s) -> Step`` for every received pymavlink message (the header's source ids matter:
  feed decoded messages, as ``mavutil`` or ``MAVLink.parse_buffer`` give them);
* ``poll(now_s) -> Step`` whenever ``next_deadline()`` has passed (calling it more often is harmless);
* a :class:`Step` holds ``messages`` (pymavlink ``MAVLink_*_message`` objects built with
  ``pymavlink.dialects.v20.common``, addressed but not packed: the transport packs them with its own
  ids) and ``events``;
* ``now_s`` is seconds on any monotonic clock, so tests use a fake one.

Timers are the spec's (1.5 s default, 0.25 s per item, 5 retries of the opening messages) with three
documented choices, in :class:`TransferTimeouts`: the item phase gives up on 5 s of silence, not on a
count of repetitions; the uploading client resends its last item after 0.125 s of silence; copies of a
message within 50 ms are network duplicates and are not answered. Fence (type 1) and rally (type 2)
transfers need MAVLink 2 framing (``mission_type`` is an extension field).

Public API (both sides):

* ``MissionClientTransfer(target_system=1, target_component=1, *, own_system=255, own_component=190,
  timeouts=None, set_current_message=False)`` with ``start_upload(items, now_s, mission_type=None)``,
  ``start_download(mission_type, now_s)``, ``start_clear(mission_type, now_s)``,
  ``start_set_current(seq, now_s)``, ``cancel(now_s)``, ``handle(msg, now_s)``, ``poll(now_s)``,
  ``next_deadline()``, ``busy``, ``op``; events ``TransferProgress``, ``TransferDone``,
  ``TransferFailed`` (``.error()`` -> the named exception).
* ``MissionTransferServer(system_id=1, component_id=1, *, timeouts=None, max_items=5000,
  check_item=validation.check_item, check_plan=validation.check_plan, mission_types=(0, 1, 2))`` with
  ``handle(msg, now_s)``, ``poll(now_s)``, ``next_deadline()``, ``plan(mission_type)``,
  ``plan_id(mission_type)``, ``set_plan(items, mission_type)``, ``busy``; events ``PlanAccepted``,
  ``PlanCleared``, ``UploadFailed``, ``SetCurrentRequested``.

Examples
--------
A client uploads to a server and downloads the plan back, in memory (``wire`` packs and parses each
message the way a real link does, so the source ids are set):

>>> from pymavlink.dialects.v20 import common as mavlink
>>> from missions.items import MissionItem
>>> from missions.transfer import MissionClientTransfer, MissionTransferServer, TransferDone
>>> gcs, fc = mavlink.MAVLink(None, 255, 190), mavlink.MAVLink(None, 1, 1)
>>> def wire(msgs, mav):
...     return [m2 for m in msgs for m2 in mavlink.MAVLink(None).parse_buffer(m.pack(mav)) or []]
>>> client, server = MissionClientTransfer(target_system=1), MissionTransferServer(system_id=1)
>>> plan = [MissionItem.at(i, mavlink.MAV_CMD_NAV_WAYPOINT, 47.3977 + i * 1e-4, 8.5456, 20.0, current=int(i == 0))
...         for i in range(3)]
>>> to_server, now, events = wire(client.start_upload(plan, now_s=0.0).messages, gcs), 0.0, []
>>> while client.busy:
...     to_client = [m for msg in to_server for m in server.handle(msg, now).messages]
...     steps = [client.handle(msg, now) for msg in wire(to_client, fc)]
...     events += [e for s in steps for e in s.events]
...     to_server = wire([m for s in steps for m in s.messages], gcs)
>>> events[-1]
TransferDone(op=<TransferOp.UPLOAD: 'upload'>, mission_type=0, items=None)
>>> server.plan(0) == tuple(plan)
True
"""

from missions.protocol import (
    FailReason,
    PlanAccepted,
    PlanCleared,
    SetCurrentRequested,
    Step,
    TransferDone,
    TransferFailed,
    TransferOp,
    TransferProgress,
    TransferTimeouts,
    UploadFailed,
)
from missions.transfer_client import MissionClientTransfer
from missions.transfer_server import ItemCheck, MissionTransferServer, PlanCheck

__all__ = [
    "MissionClientTransfer",
    "MissionTransferServer",
    "ItemCheck",
    "PlanCheck",
    "Step",
    "TransferTimeouts",
    "TransferOp",
    "FailReason",
    "TransferProgress",
    "TransferDone",
    "TransferFailed",
    "PlanAccepted",
    "PlanCleared",
    "UploadFailed",
    "SetCurrentRequested",
]
