"""A run has an end (issue 20, item 2) and the shipped parameter files are the defaults.

``WinchState.last_segment`` marks the last segment of a run: the certifier reports "run complete"
(OK in /diagnostics, no DATA_FAULT, no stall alarm for the silence after it) and certifies the next
run from its segment 0 as a new run (no restart fault); a run that stops without its end still
raises the stall alarm.  ``cdpr-run winch_sim`` exits by itself at the end of its run, so a second
winch_sim is a new run without a "two publishers" fault; the recorder keeps the run's tail when
everything is stopped at once (what ``ros2 launch`` does when winch_sim has exited).
"""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path
from typing import Any

import pytest
import yaml
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message, serialize_message

from cdpr_monitor import params, runner
from cdpr_monitor.nodes import common
from cdpr_monitor.nodes.certifier import Certifier
from cdpr_monitor.stream import RESTART, StreamMonitor
from cdpr_msgs.msg import CableState, SlackAlarm, WinchState
from helpers.ros import Listener, Suite
from helpers.waiting import wait_for

CASE = params.load_case()
OK, WARN = 0, 1  # diagnostic_msgs/DiagnosticStatus levels (rclpy gives the constants as bytes)


def _segments(duration: float) -> list[Any]:
    setup = runner.build(CASE)
    return list(setup.controller.segments(duration))


# --------------------------------------------------------------------------- the message field


def test_last_segment_round_trip() -> None:
    """winch_sim's own CDR writer, rclpy's serialization and both direct readers agree on
    ``last_segment``; the bytes are exact for rosbags (a bag reader rejects a wrong size)."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    msg_dir = Path(__file__).resolve().parents[2] / "msg_defs" / "cdpr_msgs" / "msg"
    store.register(get_types_from_msg((msg_dir / "WinchState.msg").read_text(), "cdpr_msgs/msg/WinchState"))
    cdr = common.WinchCdr(CASE_INNER_PER_OUTER, [f"cable_{i + 1}" for i in range(8)])
    for seg in _segments(0.003):
        for last in (False, True):
            data, _, _ = cdr.messages(seg, last=last)
            assert deserialize_message(data, WinchState).last_segment is last
            got = common.winch_state_from_cdr(data)
            assert got is not None and got[1] is last and got[0].sequence == seg.sequence
            assert common.winch_state_last_segment(data) is last
            assert bool(store.deserialize_cdr(data, "cdpr_msgs/msg/WinchState").last_segment) is last
            via_rclpy = serialize_message(common.winch_state_msg(seg, CASE_INNER_PER_OUTER, last=last))
            assert common.winch_state_from_cdr(via_rclpy)[1] is last  # type: ignore[index]
            assert common.winch_state_last_segment(via_rclpy) is last
    # a WinchState of a publisher built before the field: read as not the last
    data, _, _ = cdr.messages(_segments(0.001)[0], last=True)
    assert common.winch_state_from_cdr(data[:-1])[1] is False  # type: ignore[index]
    assert common.winch_state_last_segment(data[:-1]) is False


CASE_INNER_PER_OUTER = runner.build(CASE).controller.inner_per_outer


def test_stream_after_the_end_of_a_run_is_a_new_run() -> None:
    """StreamMonitor.end_run: the next sequence 0 starts a new run, not a restart (which it is
    without the end)."""
    segs = _segments(0.01)
    ended = StreamMonitor(8)
    plain = StreamMonitor(8)
    for mon in (ended, plain):
        for s in segs:
            assert mon.accept(s).certify
    ended.end_run()
    d = ended.accept(segs[0])
    assert d.certify and not d.faults and ended.restarts == 0 and ended.runs == 2 and ended.completed == 1
    assert all((d := ended.accept(s)).certify and not d.faults for s in segs[1:])
    d = plain.accept(segs[0])
    assert d.certify and [f.kind for f in d.faults] == [RESTART] and plain.restarts == 1


# --------------------------------------------------------------------------- certifier, in-process


class Controller(Node):
    """A user's controller: publishes WinchState under its own node name."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("my_controller", **kwargs)
        self.pub = self.create_publisher(WinchState, common.TOPIC_WINCH_STATE, common.stream_qos())


class WatchedCertifier(Certifier):
    """The certifier, with the times its stall check ran."""

    def __init__(self, **kwargs: Any) -> None:
        self.watch_times: list[float] = []
        super().__init__(**kwargs)

    def _on_watch_timer(self) -> None:
        super()._on_watch_timer()
        self.watch_times.append(time.monotonic())


def _level_message(listener: Listener) -> list[tuple[int, str, dict[str, str]]]:
    out = []
    for d in list(listener.diagnostics):
        for st in d.status:
            out.append((int.from_bytes(st.level, "little") if isinstance(st.level, bytes) else int(st.level),
                        st.message, {kv.key: kv.value for kv in st.values}))
    return out


@pytest.mark.ros
def test_run_complete_then_a_new_run_then_a_stall(suite: Suite) -> None:
    """Run 1 ends with last_segment: "run complete", OK, no stall alarm although the stream is
    silent for longer than stall_timeout; run 2 (sequence 0 again) is a new run certified from the
    case's initial configuration, no restart fault; run 3 stops without its end: the stall alarm."""
    stall = 0.5
    listener = suite.add(Listener)
    cert = suite.add(WatchedCertifier, parameter_overrides=[Parameter("stall_timeout", value=stall),
                                                            Parameter("diagnostics_period", value=0.1)])
    ctl = suite.add(Controller)
    suite.start()
    wait_for(lambda: ctl.pub.get_subscription_count() >= 1 and cert.state_pub.get_subscription_count() >= 1,
             30.0, "matching")
    per = CASE_INNER_PER_OUTER
    segs = _segments(0.03)
    n = len(segs)

    def publish_run(last: bool) -> None:
        for k, s in enumerate(segs):
            ctl.pub.publish(common.winch_state_msg(s, per, last=last and k == n - 1))

    for run in (1, 2):
        n0 = len(listener.states)
        publish_run(last=True)
        wait_for(lambda n0=n0: len(listener.states) >= n0 + n and cert.run_complete is not None, 60.0,
                 f"run {run} certified to its end")
        got = listener.states[n0:]
        assert [s.sequence for s in got] == list(range(n)), run
        assert all(s.status == CableState.FEASIBLE and s.configuration == "345678" for s in got), run
        assert cert.run_complete == (n - 1, segs[-1].end) and cert.runs_complete == run
        wait_for(lambda: any(lvl == OK and m.startswith("run complete") and v["run_complete"] == "True"
                             for lvl, m, v in _level_message(listener)), 10.0, "diagnostics: run complete, OK")
        # silent for longer than stall_timeout, the stall check having run after that: no stall
        t_silent = time.monotonic() + stall
        wait_for(lambda t=t_silent: sum(w > t for w in cert.watch_times) >= 2, 30.0, "two stall checks")
        assert not cert.stalled
        assert [a.message for a in listener.alarms if a.kind == SlackAlarm.DATA_FAULT] == [], run
        listener.diagnostics.clear()
    assert cert.stream.restarts == 0 and cert.stream.runs == 2 and cert.stream.completed == 2
    assert all(not lvl for lvl, m, v in _level_message(listener) if v.get("run_complete") == "True")
    # run 3 stops without its end: the stall alarm
    n0 = len(listener.states)
    publish_run(last=False)
    wait_for(lambda: len(listener.states) >= n0 + n, 60.0, "run 3")
    assert cert.run_complete is None
    wait_for(lambda: any("stream stalled" in a.message for a in listener.alarms), 30.0, "the stall alarm")
    stalled = [a for a in listener.alarms if "stream stalled" in a.message]
    assert len(stalled) == 1 and stalled[0].severity == SlackAlarm.WARN
    wait_for(lambda: any(lvl == WARN and "stalled" in m for lvl, m, _ in _level_message(listener)),
             10.0, "diagnostics stalled")


# --------------------------------------------------------------------------- separate processes


N = 100  # segments per run


@pytest.mark.ros
@pytest.mark.slow
def test_winch_sim_twice_with_the_defaults(tmp_path: Path, venv_dir: Path) -> None:
    """``cdpr-run certifier``, ``cdpr-run recorder`` and ``cdpr-run winch_sim`` twice, every
    parameter left at its default but the duration: each winch_sim exits by itself (0) at the end
    of its run; the certifier says "run complete" after each, raises no DATA_FAULT at all (no
    stall, no restart, no second publisher) and certifies the second run from segment 0; the bag,
    closed by SIGINT to the certifier and the recorder at once (what ros2 launch does when
    winch_sim has exited), holds both runs whole and the certifier's "run complete"."""
    from cdpr_monitor.nodes.winch_sim import PARAMETERS as WINCH
    from helpers.procs import Proc
    from helpers.procs import bag_checks as _bag_checks

    assert WINCH["exit_when_done"][0] is True and WINCH["wait_for_recorder"][0] is True
    bag = tmp_path / "bag"
    cert = Proc(venv_dir, tmp_path / "certifier.log", "certifier", "--ros-args", "-p", "stall_timeout:=0.5")
    rec = Proc(venv_dir, tmp_path / "recorder.log", "recorder", "-o", str(bag))
    sims: list[Proc] = []
    try:
        for run in range(2):
            sim = Proc(venv_dir, tmp_path / f"winch_sim_{run}.log", "winch_sim", "--ros-args",
                       "-p", f"duration:={N / 1000}")
            sims.append(sim)
            assert sim.wait(240.0) == 0, sim.text()  # by itself
            cert.wait_for_text("run complete", 60.0)
            assert cert.text().count("run complete") == run + 1, cert.text()
        # the scenario, not a wait: a rest in real time longer than stall_timeout after a complete run,
        # and no stall alarm for it (checked in the bag)
        time.sleep(1.0)
        for p in (cert, rec):  # at once
            os.killpg(os.getpgid(p.pid), signal.SIGINT)
        assert cert.wait(30.0) == 0 and rec.wait(30.0) == 0, cert.text() + rec.text()
    finally:
        for p in (cert, rec, *sims):
            p.kill()
    for p in (cert, rec, *sims):
        assert "Traceback" not in p.text(), p.text()
    assert "publishers" not in cert.text() and "restarted" not in cert.text(), cert.text()
    by_topic = _bag_checks(bag)
    winch = by_topic["/winch_state"]
    assert [m.sequence for m in winch] == list(range(N)) * 2
    assert [m.last_segment for m in winch] == ([False] * (N - 1) + [True]) * 2
    states = by_topic["/cable_state"]
    assert [m.sequence for m in states] == list(range(N)) * 2
    assert all(m.status == CableState.FEASIBLE for m in states)
    assert len(by_topic["/configuration_change"]) == 4
    assert [a.message for a in by_topic.get("/slack_alarm", []) if a.kind == SlackAlarm.DATA_FAULT] == []
    complete = [st for d in by_topic["/diagnostics"] for st in d.status if st.message.startswith("run complete")]
    assert complete and all(int.from_bytes(st.level, "little") == 0 if isinstance(st.level, bytes)
                            else st.level == 0 for st in complete)


# --------------------------------------------------------------------------- shipped parameter files


@pytest.mark.parametrize("node", ["winch_sim", "certifier", "recorder", "joint_input", "trajectory_checker"])
def test_shipped_parameter_file_equals_the_defaults(repo_root: Path, node: str) -> None:
    """params/nodes/<node>.yaml gives every parameter its declared default (the recorder's
    shipped topic list lacked velocity_controller/commands)."""
    import importlib

    table = importlib.import_module(f"cdpr_monitor.nodes.{node}").PARAMETERS
    shipped = yaml.safe_load((repo_root / "params" / "nodes" / f"{node}.yaml").read_text())
    values = shipped[f"/**/{node}"]["ros__parameters"]
    assert sorted(values) == sorted(table), node
    for name, value in values.items():
        default = table[name][0]
        assert value == default and type(value) is type(default), (node, name, value, default)


# --------------------------------------------------------------------------- the recorder's tail


class TailFeeder(Node):
    """Publishes WinchStates and, later, the certifier's CableStates."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("tail_feeder", **kwargs)
        self.winch = self.create_publisher(WinchState, common.TOPIC_WINCH_STATE, common.stream_qos())
        self.states = self.create_publisher(CableState, common.TOPIC_CABLE_STATE, common.stream_qos())


@pytest.mark.ros
def test_recorder_stopped_at_the_end_of_a_run_keeps_its_tail(suite: Suite, tmp_path: Path) -> None:
    """A recorder stopped right after it recorded the run's last WinchState (ros2 launch's
    shutdown when winch_sim has exited) waits for the certifier's CableState of that segment,
    published only once the close has begun."""
    import threading

    from cdpr_monitor import bagio
    from cdpr_monitor.nodes.recorder import Recorder

    closing = threading.Event()

    class ClosingRecorder(Recorder):
        polls_closing = 0  # polls of the close's wait for the tail

        def _await_tail(self) -> None:
            closing.set()
            super()._await_tail()

        def _poll(self, final: bool = False) -> None:
            self.polls_closing += closing.is_set()
            super()._poll(final)

    bag = tmp_path / "bag"
    rec = suite.add(ClosingRecorder, parameter_overrides=[Parameter("output", value=str(bag))])
    feeder = suite.add(TailFeeder)
    suite.start()
    wait_for(lambda: feeder.winch.get_subscription_count() >= 1 and feeder.states.get_subscription_count() >= 1,
             30.0, "matching")
    segs = _segments(0.01)
    n = len(segs)
    for k, s in enumerate(segs):
        feeder.winch.publish(common.winch_state_msg(s, CASE_INNER_PER_OUTER, last=k == n - 1))
    for k in range(n - 1):
        feeder.states.publish(common.gap_state_msg(k, segs[k].start, segs[k].end, "test"))
    wait_for(lambda: rec.counts.get("/winch_state", 0) == n and rec.counts.get("/cable_state", 0) == n - 1, 30.0,
             "the recorder")
    assert rec.run_end == n - 1

    def certifier_tail() -> None:
        # the close waits for the tail (it has polled twice without it) and would be over without that wait
        wait_for(lambda: rec.polls_closing >= 2, 30.0, "the close's wait for the tail")
        feeder.states.publish(common.gap_state_msg(n - 1, segs[-1].start, segs[-1].end, "test"))

    tail = threading.Thread(target=certifier_tail)
    tail.start()
    suite.executor.remove_node(rec)  # stopped: no executor spins it any more; close as run_main does
    rec.close()
    tail.join(30.0)
    seqs = [m.sequence for topic, _, m in bagio.read_rosbags(bag) if topic == "/cable_state"]
    assert seqs == list(range(n))


# --------------------------------------------------------------------------- item 3: start orders, loudly


@pytest.mark.ros
@pytest.mark.slow
def test_recorder_that_joins_late_says_so(tmp_path: Path, venv_dir: Path, repo_root: Path) -> None:
    """winch_sim told not to wait for a recorder (``wait_for_recorder false``) runs in real time
    beside a certifier; a recorder started once the stream is under way says at WARN that it
    joined late, and ``cdpr-monitor analyze`` says the bag starts late."""
    import subprocess

    from helpers.procs import Proc

    bag = tmp_path / "bag"
    cert = Proc(venv_dir, tmp_path / "certifier.log", "certifier")
    sim = Proc(venv_dir, tmp_path / "winch_sim.log", "winch_sim", "--ros-args", "-p", "duration:=600",
               "-p", "rate:=1", "-p", "max_in_flight:=0", "-p", "wait_for_recorder:=false")
    rec = None
    try:
        sim.wait_for_text("starting", 180.0)
        rec = Proc(venv_dir, tmp_path / "recorder.log", "recorder", "-o", str(bag))
        rec.wait_for_text("joined late", 180.0)
        for p in (sim, cert, rec):
            os.killpg(os.getpgid(p.pid), signal.SIGINT)
        assert sim.wait(30.0) == 0 and cert.wait(30.0) == 0 and rec.wait(30.0) == 0
    finally:
        for p in (cert, sim, *([rec] if rec else [])):
            p.kill()
    assert rec is not None
    assert "WARN" in next(line for line in rec.text().splitlines() if "joined late" in line)
    out = subprocess.run([str(venv_dir / "bin" / "cdpr-monitor"), "analyze", str(bag)], capture_output=True,
                         text=True, timeout=300, env=dict(os.environ), cwd=repo_root)
    assert out.returncode == 0, out.stderr
    assert "STARTS LATE: segments 0.." in out.stdout, out.stdout


@pytest.mark.ros
@pytest.mark.slow
def test_recorder_timeout_starts_without_a_recorder_and_warns(tmp_path: Path, venv_dir: Path) -> None:
    """With ``recorder_timeout`` and no recorder, winch_sim starts after it with a warning, and
    exits by itself at the end of its run."""
    from helpers.procs import Proc

    cert = Proc(venv_dir, tmp_path / "certifier.log", "certifier")
    sim = Proc(venv_dir, tmp_path / "winch_sim.log", "winch_sim", "--ros-args", "-p", "duration:=0.05",
               "-p", "recorder_timeout:=0.5")
    try:
        assert sim.wait(240.0) == 0, sim.text()
        os.killpg(os.getpgid(cert.pid), signal.SIGINT)
        assert cert.wait(30.0) == 0
    finally:
        for p in (cert, sim):
            p.kill()
    warning = next(line for line in sim.text().splitlines() if "no ready recorder after 0.5 s" in line)
    assert "WARN" in warning
    assert "published all 50 segments" in sim.text() and "run complete" in cert.text()


@pytest.mark.ros
@pytest.mark.slow
def test_winch_sim_that_stays_up_withdraws_its_stream(suite: Suite, tmp_path: Path, venv_dir: Path) -> None:
    """``exit_when_done false``: at the end of its run ``cdpr-run winch_sim`` stays up but its
    stream publishers leave the graph, so a second winch_sim's run is a new run without a "2
    publishers" fault (what a finished winch_sim still alive gave)."""
    from helpers.procs import Proc

    listener = suite.add(Listener)
    suite.start()
    cert = Proc(venv_dir, tmp_path / "certifier.log", "certifier", "--ros-args", "-p", "diagnostics_period:=0.1")
    args = ["--ros-args", "-p", "duration:=0.03", "-p", "wait_for_recorder:=false"]
    first = Proc(venv_dir, tmp_path / "winch_sim_1.log", "winch_sim", *args, "-p", "exit_when_done:=false")
    second = None
    try:
        first.wait_for_text("stream publishers withdrawn", 240.0)
        cert.wait_for_text("run complete", 60.0)
        second = Proc(venv_dir, tmp_path / "winch_sim_2.log", "winch_sim", *args, "-r", "__node:=winch_sim_2")
        assert second.wait(240.0) == 0, second.text()
        wait_for(lambda: len(listener.states) >= 60, 60.0, "both runs' CableStates")
        assert first.p.poll() is None  # still up
        for p in (first, cert):
            os.killpg(os.getpgid(p.pid), signal.SIGINT)
        assert first.wait(30.0) == 0 and cert.wait(30.0) == 0
    finally:
        for p in (cert, first, *([second] if second else [])):
            p.kill()
    assert [s.sequence for s in listener.states] == list(range(30)) * 2
    assert all(s.status == CableState.FEASIBLE for s in listener.states)
    assert cert.text().count("run complete") == 2
    assert [a.message for a in listener.alarms if a.kind == SlackAlarm.DATA_FAULT] == []
