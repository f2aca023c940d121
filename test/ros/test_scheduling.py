"""The certifier's worker thread policy (thread_priority): SCHED_FIFO for that thread only, or
the normal scheduler with the reason, in the log and in /diagnostics."""

from __future__ import annotations

import errno
import os
import threading
from typing import Any

import pytest
from rclpy.parameter import Parameter

from cdpr_monitor.nodes import common
from cdpr_monitor.nodes.certifier import Certifier
from helpers.waiting import wait_until

pytestmark = pytest.mark.skipif(not hasattr(os, "sched_getscheduler"), reason="Linux scheduling API")


def _in_thread(priority: int) -> tuple[str, int, int]:
    """real_time_priority(priority) in a new thread: (its text, that thread's policy after it,
    the calling thread's policy after it)."""
    out: list[tuple[str, int]] = []

    def run() -> None:
        text = common.real_time_priority(priority)
        out.append((text, os.sched_getscheduler(0)))

    t = threading.Thread(target=run)
    t.start()
    t.join()
    return out[0][0], out[0][1], os.sched_getscheduler(0)


def test_priority_zero_leaves_the_thread_alone() -> None:
    text, policy, caller = _in_thread(0)
    assert text == "SCHED_OTHER (thread_priority 0)"
    assert policy == caller == os.SCHED_OTHER


def test_fifo_for_the_calling_thread_only_or_a_stated_refusal() -> None:
    text, policy, caller = _in_thread(10)
    assert caller == os.SCHED_OTHER  # the process's other threads keep theirs
    if text == "SCHED_FIFO 10":
        assert policy == os.SCHED_FIFO
    else:  # no CAP_SYS_NICE / rtprio limit on this machine: said, and nothing changed
        assert text.startswith("SCHED_OTHER (SCHED_FIFO 10 refused: "), text
        assert policy == os.SCHED_OTHER


def test_refusal_names_the_reason_and_the_remedy(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(*_: Any) -> None:
        raise PermissionError(errno.EPERM, "Operation not permitted")

    monkeypatch.setattr(os, "sched_setscheduler", refuse)
    text = common.real_time_priority(10)
    assert text == ("SCHED_OTHER (SCHED_FIFO 10 refused: Operation not permitted; grant CAP_SYS_NICE or an "
                    "rtprio limit, or set thread_priority to 0)")


def _diagnostic(node: Certifier, key: str) -> str:
    values = {kv.key: kv.value for kv in node.diagnostics().status[0].values}
    return values[key]


@pytest.mark.parametrize("priority", [0, 10])
def test_certifier_reports_its_worker_policy(rclpy_context: Any, priority: int) -> None:
    node = Certifier(context=rclpy_context, parameter_overrides=[Parameter("thread_priority", value=priority)])
    try:
        wait_until(lambda: node.worker_scheduling != "not started", 120.0)  # the worker thread has begun
        text = _diagnostic(node, "worker_scheduling")
        assert text == node.worker_scheduling
        # what the kernel says of the worker thread (Linux: a thread id is a pid for sched_*)
        actual = os.sched_getscheduler(node._worker.native_id)
        if priority == 0:
            assert text == "SCHED_OTHER (thread_priority 0)" and actual == os.SCHED_OTHER
        elif text == "SCHED_FIFO 10":
            assert actual == os.SCHED_FIFO and os.sched_getparam(node._worker.native_id).sched_priority == 10
        else:
            assert "refused" in text and actual == os.SCHED_OTHER, text
        assert os.sched_getscheduler(0) == os.SCHED_OTHER  # the test's (executor's) thread untouched
    finally:
        node.destroy_node()


def test_thread_priority_out_of_range_refused(rclpy_context: Any) -> None:
    with pytest.raises(Exception, match="thread_priority"):
        Certifier(context=rclpy_context, parameter_overrides=[Parameter("thread_priority", value=99)])


def test_cpu_latency_request_held_while_the_file_is_open(tmp_path: Any) -> None:
    """CpuLatencyRequest writes the 32-bit latency to the PM QoS file and holds it open until
    released; -1 holds nothing; a refusal is said with the remedy."""
    path = tmp_path / "cpu_dma_latency"  # a plain file in place of the device
    path.write_bytes(b"")
    req = common.CpuLatencyRequest()
    assert req.hold(-1, str(path)) == "not requested (cpu_dma_latency -1)" and not req.held
    assert req.hold(0, str(path)) == f"0 us held on {path}" and req.held
    assert path.read_bytes() == (0).to_bytes(4, "little", signed=True)
    fd = req._fd
    assert fd is not None and os.fstat(fd)  # open while held
    req.release()
    assert not req.held and req.state == "released"
    with pytest.raises(OSError):
        os.fstat(fd)
    req.release()  # idempotent
    missing = tmp_path / "absent" / "cpu_dma_latency"
    text = req.hold(0, str(missing))
    assert not req.held and text.startswith(f"none ({missing} 0 us refused: ") and "cpu_dma_latency to -1" in text


def test_certifier_holds_its_cpu_latency_request_only_while_active(rclpy_context: Any) -> None:
    """cpu_dma_latency 0: held while active (or the refusal said), released when deactivated;
    the default -1 holds nothing; /diagnostics shows which."""
    node = Certifier(context=rclpy_context, parameter_overrides=[Parameter("cpu_dma_latency", value=0)])
    try:
        text = _diagnostic(node, "cpu_dma_latency")
        assert text == node.cpu_latency.state
        if node.cpu_latency.held:
            assert text == "0 us held on /dev/cpu_dma_latency"
        else:
            assert text.startswith("none (/dev/cpu_dma_latency 0 us refused: "), text
        node.trigger_deactivate()
        assert not node.cpu_latency.held and _diagnostic(node, "cpu_dma_latency") in ("released", text)
    finally:
        node.destroy_node()
    other = Certifier(context=rclpy_context)
    try:
        assert not other.cpu_latency.held
        assert _diagnostic(other, "cpu_dma_latency") == "not requested (cpu_dma_latency -1)"
    finally:
        other.destroy_node()
