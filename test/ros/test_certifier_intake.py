"""The certifier's intake (nodes/intake.py) in-process, without DDS: arrival order, the queue
bound, what it refuses while the certifier is not active, and the runs of refused arrivals it
hands to the worker (with the arrival that follows them, or alone)."""

from __future__ import annotations

import time

from rclpy.serialization import serialize_message

from cdpr_monitor.nodes.intake import Intake, RefusedRun
from cdpr_msgs.msg import WinchState


def cdr(seq: int) -> bytes:
    msg = WinchState()
    msg.sequence = seq
    msg.header.frame_id = "world"
    return bytes(serialize_message(msg))


def test_arrival_order_and_reception_times() -> None:
    intake = Intake(max_queue=10)
    intake.accepting = True
    t0 = time.time()
    for k in range(5):
        intake.on_message(cdr(k))
    t1 = time.time()
    got = [intake.next() for _ in range(5)]
    times = [g[1] for g in got if g is not None]
    assert times == sorted(times) and t0 <= times[0] and times[-1] <= t1
    assert [g[0] for g in got if g is not None] == [cdr(k) for k in range(5)]
    assert intake.next() is None and intake.received == 5 and intake.dropped == 0 and intake.inactive == 0


def test_full_queue_drops_a_run_carried_by_the_next_arrival() -> None:
    intake = Intake(max_queue=2)
    intake.accepting = True
    for k in range(5):  # 0, 1 queued; 2, 3, 4 refused
        intake.on_message(cdr(k))
    assert intake.dropped == 3 and intake.queued == 2 and intake.refused_pending
    assert intake.take_last_run() is None  # arrivals still queued: not yet the last
    intake.next()
    intake.next()
    intake.on_message(cdr(5))
    item = intake.next()
    assert item is not None and item[2] == RefusedRun(2, 4, full=3, inactive=0)
    assert not intake.refused_pending


def test_not_active_arrivals_counted_and_reported_alone() -> None:
    intake = Intake(max_queue=100)
    for k in range(7):  # not accepting: the certifier is not active
        intake.on_message(cdr(k))
    assert intake.received == 7 and intake.inactive == 7 and intake.queued == 0
    intake.accepting = True
    run = intake.take_last_run()  # nothing followed them: reported alone
    assert run == RefusedRun(0, 6, full=0, inactive=7) and run.count == 7
    assert intake.take_last_run() is None


def test_a_refused_message_too_short_for_a_sequence_is_counted() -> None:
    """A hostile or broken WinchState (cut before its sequence number) refused: counted, no
    exception in the callback (the certifier's worker runs it), the run of readable ones intact."""
    intake = Intake(max_queue=10)
    intake.on_message(cdr(3))
    intake.on_message(b"\x00\x01\x00\x00\x01")
    intake.on_message(cdr(5))
    assert intake.received == 3 and intake.inactive == 3 and intake.queued == 0
    intake.accepting = True
    assert intake.take_last_run() == RefusedRun(3, 5, full=0, inactive=3)
    intake.accepting = False
    intake.on_message(b"")  # alone: counted, in no run
    assert intake.inactive == 4 and intake.queued == 0 and not intake.refused_pending
