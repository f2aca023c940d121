"""The certifier's stream rules as users meet them: ``cdpr-run certifier`` in its own process,
a hand-written controller (a publisher in this process) restarted from sequence 0, hostile
values, a second publisher, a second subscriber, a stall, an overfull queue; ``cdpr-run
winch_sim`` run twice.  Every wait is on a condition (with a generous timeout), not a sleep.
"""

from __future__ import annotations

import os
import subprocess
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from rclpy.node import Node

from cdpr_monitor import params, runner
from cdpr_monitor.nodes import common
from cdpr_msgs.msg import CableState, SlackAlarm, WinchState
from helpers.procs import stop_piped as stop
from helpers.ros import Listener, Suite
from helpers.waiting import wait_for

pytestmark = pytest.mark.ros

CASE = params.load_case()


class Controller(Node):
    """A user's controller: publishes WinchState (stream QoS) under its own node name."""

    def __init__(self, name: str = "my_controller", **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.pub = self.create_publisher(WinchState, common.TOPIC_WINCH_STATE, common.stream_qos())


class SecondListener(Node):
    """One more subscriber on cable_state (what ``ros2 topic hz cable_state`` adds)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("second_listener", **kwargs)
        self.sequences: list[int] = []
        self.create_subscription(CableState, common.TOPIC_CABLE_STATE,
                                 lambda m: self.sequences.append(m.sequence), common.stream_qos())


def certifier_process(venv_dir: Path, *params_: str) -> subprocess.Popen[str]:
    args = [str(venv_dir / "bin" / "cdpr-run"), "certifier", "--ros-args", "-p", "diagnostics_period:=0.1"]
    for p in params_:
        args += ["-p", p]
    return subprocess.Popen(args + ["--log-level", "warn"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, env=dict(os.environ))


def messages(duration: float) -> list[WinchState]:
    setup = runner.build(CASE)
    return [common.winch_state_msg(s, setup.controller.inner_per_outer) for s in setup.controller.segments(duration)]


def altered(msg: WinchState, field: str, i: int, value: Callable[[float], float]) -> WinchState:
    out = common.winch_state_msg(common.segment_from_msg(msg), 1)
    arr = list(getattr(out, field))
    arr[i] = value(arr[i])
    setattr(out, field, arr)
    return out


def diag(listener: Listener, key: str) -> list[str]:
    return [kv.value for d in listener.diagnostics for st in d.status for kv in st.values if kv.key == key]


def latest(d: Any) -> dict[str, str]:
    """The key-values of a DiagnosticArray's first status."""
    return {kv.key: kv.value for kv in d.status[0].values} if d.status else {}


def alarms(listener: Listener, words: str) -> list[SlackAlarm]:
    return [a for a in listener.alarms if a.kind == SlackAlarm.DATA_FAULT and words in a.message]


def states_of(listener: Listener, since: int) -> dict[int, list[CableState]]:
    out: dict[int, list[CableState]] = {}
    for s in listener.states[since:]:
        out.setdefault(s.sequence, []).append(s)
    return out


def one_state_each(ctl: Controller, listener: Listener, msgs: list[Any]) -> dict[int, list[CableState]]:
    """Publish ``msgs`` (sequences 0..) on ``ctl``'s publisher and wait for a CableState for each;
    returns them by sequence, exactly one each (asserted)."""
    for m in msgs:
        ctl.pub.publish(m)
    wait_for(lambda: len(listener.states) >= len(msgs), 120.0, "a state for every segment")
    by_seq = states_of(listener, 0)
    assert sorted(by_seq) == list(range(len(msgs))) and all(len(v) == 1 for v in by_seq.values())
    return by_seq


@pytest.mark.slow
def test_restart_hostile_values_second_publisher_stall(suite: Suite, venv_dir: Path) -> None:
    listener = suite.add(Listener)
    second = suite.add(SecondListener)
    ctl = suite.add(Controller)
    proc = certifier_process(venv_dir, "stall_timeout:=0.5")
    try:
        suite.start()
        wait_for(lambda: (ctl.pub.get_subscription_count() >= 1 and len(listener.diagnostics) > 0
                          and listener.hears_one())
                 or proc.poll() is not None, 180.0, "the certifier process")
        assert proc.poll() is None, stop(proc)
        msgs = messages(0.03)
        # 1. a run 0..29, certified
        for m in msgs:
            ctl.pub.publish(m)
        wait_for(lambda: len(listener.states) >= 30, 60.0, "30 CableStates")
        assert [s.sequence for s in listener.states] == list(range(30))
        assert all(s.status == CableState.FEASIBLE for s in listener.states)
        # caught up and idle: nothing behind, the lag reads 0 (the lag warning clears)
        caught_up = {"lag_wall_now_s": "0.000000", "segments_behind": "0", "segments_certified": "30"}
        wait_for(lambda: any(caught_up.items() <= latest(d).items() for d in listener.diagnostics), 60.0,
                 "diagnostics caught up")
        # 2. the stream stops: stall alarm (WARN), diagnostics say stalled
        wait_for(lambda: bool(alarms(listener, "stream stalled")), 60.0, "the stall alarm")
        assert alarms(listener, "stream stalled")[0].severity == SlackAlarm.WARN
        wait_for(lambda: "True" in diag(listener, "stalled"), 60.0, "diagnostics stalled")
        # 3. the controller restarts from sequence 0 with hostile values in it
        n0 = len(listener.states)
        run2 = list(msgs[:20])
        run2[5] = altered(run2[5], "length", 3, lambda v: v - 0.01)  # -1 cm glitch on one segment
        run2[9] = altered(run2[9], "commanded_velocity", 2, lambda v: 1e3)  # 1e3 m/s
        run2[13] = altered(run2[13], "length", 0, lambda v: 1e300)  # 1e300 m on the slack cable 1
        for m in run2:
            ctl.pub.publish(m)
        wait_for(lambda: len(listener.states) >= n0 + 20, 60.0, "the restarted run's CableStates")
        after = states_of(listener, n0)
        assert sorted(after) == list(range(20)) and all(len(v) == 1 for v in after.values())
        restart = alarms(listener, "publisher restarted")
        assert restart and restart[0].severity == SlackAlarm.WARN
        for k in (5, 9, 13):
            assert after[k][0].status == CableState.GAP, (k, after[k][0].reason)
            assert after[k + 1][0].status == CableState.FEASIBLE, (k + 1, after[k + 1][0].reason)
        assert "length_tolerance" in after[5][0].reason
        assert "max_cable_speed" in after[9][0].reason and "cable_length_range" in after[13][0].reason
        assert all(s[0].status == CableState.FEASIBLE for k, s in after.items() if k not in (5, 9, 13))
        assert all(s[0].configuration == "345678" for k, s in after.items() if k not in (5, 9, 13))
        wait_for(lambda: bool(alarms(listener, "winch_state resumed")), 60.0, "the resumption")
        wait_for(lambda: "1" in diag(listener, "restarts"), 60.0, "diagnostics restarts")
        # 4. a second publisher appears: named in an alarm and in the diagnostics
        other = suite.add(Controller, name="second_controller")
        wait_for(lambda: bool(alarms(listener, "/second_controller")), 60.0, "the second-publisher alarm")
        text = alarms(listener, "/second_controller")[0].message
        assert "2 publishers" in text and "/my_controller" in text
        wait_for(lambda: "2" in diag(listener, "winch_state_publishers"), 60.0, "diagnostics publishers")
        suite.remove(other)
        # the second subscriber on cable_state got every state too
        wait_for(lambda: len(second.sequences) >= len(listener.states), 60.0, "the second subscriber")
    finally:
        out = stop(proc)
    assert "Traceback" not in out, out


class Holder(Node):
    """A cable_state subscription the certifier's publisher cannot match (it asks a 1 ms deadline,
    the publisher offers none): the certifier holds its first publication for ``start_hold``, and
    a burst meanwhile fills its queue whatever the machine's speed."""

    def __init__(self, **kwargs: Any) -> None:
        from rclpy.duration import Duration

        super().__init__("holder", **kwargs)
        qos = common.latched_qos(common.STREAM_DEPTH)
        qos.deadline = Duration(nanoseconds=1_000_000)
        self.create_subscription(CableState, common.TOPIC_CABLE_STATE, lambda _m: None, qos)


@pytest.mark.slow
def test_overfull_queue_is_reported(suite: Suite, venv_dir: Path) -> None:
    """max_queue 1 and a burst of 400 segments while the worker holds its first publication (a
    subscription it cannot match, :class:`Holder`): what is dropped is reported and every sequence
    number gets exactly one state (certified or GAP).  (The subscription's callback queues each
    WinchState as the executor hands it over; without the hold a worker that keeps up would take
    each one before the next and nothing would be dropped.)"""
    listener = suite.add(Listener)
    ctl = suite.add(Controller)
    suite.add(Holder)
    proc = certifier_process(venv_dir, "max_queue:=1", "max_gap_states:=1000", "stall_timeout:=0.0",
                             "start_hold:=3.0")
    try:
        suite.start()
        wait_for(lambda: (ctl.pub.get_subscription_count() >= 1 and len(listener.diagnostics) > 0
                          and listener.hears_one())
                 or proc.poll() is not None, 180.0, "the certifier process")
        assert proc.poll() is None, stop(proc)
        msgs = messages(0.4)
        by_seq = one_state_each(ctl, listener, msgs)
        wait_for(lambda: any(int(v) > 0 for v in diag(listener, "segments_processed"))
                 and int(diag(listener, "segments_behind")[-1]) == 0, 60.0, "diagnostics caught up")
        dropped = max(int(v) for v in diag(listener, "segments_dropped"))
        gaps = [k for k, v in by_seq.items() if v[0].status == CableState.GAP]
        assert dropped > 0, "max_queue 1 and a burst of 400: nothing dropped?"
        assert len(gaps) == dropped
        assert alarms(listener, "dropped: the certifier's queue held max_queue = 1")
        assert all(by_seq[k][0].reason.endswith("missing") for k in gaps)
    finally:
        out = stop(proc)
    assert "Traceback" not in out, out


@pytest.mark.slow
def test_winch_sim_restarted(suite: Suite, venv_dir: Path) -> None:
    """``cdpr-run winch_sim`` run twice beside one ``cdpr-run certifier`` (no recorder): the
    second run (sequence 0 again, after the first one's last_segment) is a new run, certified to
    its end, not a restart."""
    listener = suite.add(Listener)
    proc = certifier_process(venv_dir)
    sims: list[subprocess.Popen[str]] = []
    try:
        suite.start()
        wait_for(lambda: (len(listener.diagnostics) > 0 and listener.hears_one()) or proc.poll() is not None, 180.0,
                 "the certifier process")
        assert proc.poll() is None, stop(proc)
        for run in range(2):
            n0 = len(listener.states)
            sim = subprocess.Popen([str(venv_dir / "bin" / "cdpr-run"), "winch_sim", "--ros-args", "-p",
                                    "duration:=0.05", "-p", "publish_clock:=false", "-p", "wait_for_recorder:=false",
                                    "--log-level", "warn"],
                                   stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=dict(os.environ))
            sims.append(sim)
            wait_for(lambda n0=n0, sim=sim: len(listener.states) >= n0 + 50 or sim.poll() not in (None, 0), 180.0,
                     f"run {run + 1}'s CableStates")
            out = stop(sim)
            assert "Traceback" not in out, out
            after = states_of(listener, n0)
            assert sorted(after) == list(range(50)), (run, sorted(after))
            assert all(v[0].status == CableState.FEASIBLE for v in after.values()), run
        assert not alarms(listener, "publisher restarted")  # the first run ended with its last segment
        wait_for(lambda: "2" in diag(listener, "runs") and "2" in diag(listener, "runs_complete"), 60.0,
                 "diagnostics runs")
    finally:
        for s in sims:
            stop(s)
        out = stop(proc)
    assert "Traceback" not in out, out


def test_malformed_message_is_a_gap(suite: Suite) -> None:
    """A WinchState whose serialized data is cut short (a hostile or broken publisher): reported,
    no certificate from it, the worker goes on and re-acquires."""
    from rclpy.parameter import Parameter
    from rclpy.serialization import serialize_message

    from cdpr_monitor.nodes.certifier import Certifier

    listener = suite.add(Listener)
    certifier = suite.add(Certifier, parameter_overrides=[Parameter("diagnostics_period", value=0.1)])
    ctl = suite.add(Controller)
    suite.start()
    wait_for(lambda: ctl.pub.get_subscription_count() >= 1 and certifier.state_pub.get_subscription_count() >= 1,
             120.0, "matching")
    msgs = messages(0.01)
    for m in msgs[:5]:
        ctl.pub.publish(m)
    ctl.pub.publish(serialize_message(msgs[5])[:60])  # the header and sequence, then cut
    for m in msgs[6:]:
        ctl.pub.publish(m)
    wait_for(lambda: certifier.received >= 10 and certifier.idle and len(listener.states) >= 10, 60.0,
             "the certifier")
    by_seq = states_of(listener, 0)
    assert sorted(by_seq) == list(range(10)) and all(len(v) == 1 for v in by_seq.values()), by_seq
    assert by_seq[5][0].status == CableState.GAP and "internal error" in by_seq[5][0].reason
    assert by_seq[6][0].status == CableState.FEASIBLE
    assert certifier._worker.is_alive() and certifier.faults >= 1


def test_worker_takes_the_winch_states_itself(suite: Suite) -> None:
    """The certifier's worker thread takes the WinchStates from DDS itself (its inbox node and
    executor): a certifier that no executor spins still certifies every segment, in order, and
    counts them; destroyed, it stops its worker."""
    from rclpy.parameter import Parameter

    from cdpr_monitor.nodes.certifier import Certifier

    listener = suite.add(Listener)
    ctl = suite.add(Controller)
    suite.start()
    certifier = Certifier(context=suite.context, parameter_overrides=[Parameter("start_hold", value=0.0)])
    try:
        wait_for(lambda: ctl.pub.get_subscription_count() >= 1 and certifier.state_pub.get_subscription_count() >= 1,
                 120.0, "matching")
        msgs = messages(0.2)
        by_seq = one_state_each(ctl, listener, msgs)
        assert all(v[0].status in (CableState.FEASIBLE, CableState.NEAR_TAUT) for v in by_seq.values())
        assert certifier.received == len(msgs) and certifier.idle
        worker = certifier._worker
        assert worker is not None and worker.is_alive()
    finally:
        certifier.destroy_node()
    assert not worker.is_alive()


def test_dds_reader_holds_more_than_5000(rclpy_context: Any) -> None:
    """Fast DDS's default 5000-sample reader limit is lifted (params/fastdds_profiles.xml, set by
    cdpr_monitor.nodes.common): a reader that does not take for 8000 messages loses none."""
    from rclpy.duration import Duration
    from std_msgs.msg import Int64

    assert os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"].endswith("fastdds_profiles.xml")
    a = Node("cap_publisher", context=rclpy_context)
    b = Node("cap_subscriber", context=rclpy_context)
    try:
        sub = b.create_subscription(Int64, "cap_test", lambda m: None, common.input_qos())
        pub = a.create_publisher(Int64, "cap_test", common.stream_qos())
        wait_for(lambda: pub.get_subscription_count() >= 1 and sub.get_publisher_count() >= 1, 120.0, "matching")
        for i in range(8000):
            pub.publish(Int64(data=i))
            if i % 500 == 499:  # the writer's KEEP_LAST(1000) history acknowledged before it could overflow
                assert pub.wait_for_all_acked(Duration(seconds=60)), f"not acknowledged after {i + 1} samples"
        got: list[int] = []

        def take_all() -> bool:
            with sub.handle:
                while (m := sub.handle.take_message(Int64, False)) is not None:
                    got.append(m[0].data)
            return len(got) >= 8000

        wait_for(take_all, 60.0, "8000 samples")
        assert got == list(range(8000))
    finally:
        a.destroy_node()
        b.destroy_node()


def test_segment_from_cdr_equals_rclpy_deserialization() -> None:
    """The certifier's direct CDR reader gives exactly what rclpy's deserialization gives (bit
    for bit, NaN and infinities included), and declines (None) what it does not handle."""
    import math

    from rclpy.serialization import deserialize_message, serialize_message

    from cdpr_msgs.msg import WinchState

    msgs = messages(0.02)
    odd = common.winch_state_msg(common.segment_from_msg(msgs[3]), 1)
    odd.length = [math.nan, -math.inf, 1e300] + list(odd.length[3:7])  # 7 entries
    odd.header.frame_id = "a_longer_frame_id_of_odd_length"
    bounded = common.winch_state_msg(common.segment_from_msg(msgs[4]), 1)
    bounded.length_error = [1e-6] * 8
    bounded.velocity_error = [1e-3, math.nan, 0.0]  # wrong count and NaN: read as given, refused by check()
    bounded.actuator_time_constant_min, bounded.actuator_time_constant_max = 4e-3, 6e-3
    only_t = common.winch_state_msg(common.segment_from_msg(msgs[6]), 1)
    only_t.actuator_time_constant_max = 1.0
    for m in [*msgs, odd, bounded, only_t]:
        data = serialize_message(m)
        got = common.segment_from_cdr(data)
        want = common.segment_from_msg(deserialize_message(data, WinchState))
        assert got is not None
        assert (got.sequence, got.start, got.duration, got.time_constant) == (
            want.sequence, want.start, want.duration, want.time_constant)
        for a, b in ((got.length, want.length), (got.velocity, want.velocity), (got.commanded, want.commanded),
                     *zip(got.errors(), want.errors(), strict=True)):
            assert a.dtype == b.dtype and a.tobytes() == b.tobytes()
        assert (got.bounded, got.time_constant_range) == (want.bounded, want.time_constant_range)
    assert common.segment_from_cdr(serialize_message(bounded)).bounded  # type: ignore[union-attr]
    empty = common.winch_state_msg(common.segment_from_msg(msgs[0]), 1)
    empty.actuator_velocity = []
    assert common.segment_from_cdr(serialize_message(empty)) is None
    data = serialize_message(msgs[5])
    # (rclpy's buffer may end in spare bytes past the message)
    for cut in (8, 20, 40, 60, 100, len(data) - 12, len(data) - 20, len(data) - 60):
        assert common.segment_from_cdr(data[:cut]) is None, cut
