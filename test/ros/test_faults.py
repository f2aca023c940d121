"""Fault tolerance of the node suite (issue 6, item 2), over real loopback DDS.

Extends test_nodes.py / test_recorder.py / test_params.py where they stop:

1. the certifier process killed with SIGKILL in the middle of a run and a new ``cdpr-run
   certifier`` process started while the winch keeps publishing in real time: the new one
   reports the gap (DATA_FAULT alarm, diagnostics ``gaps``), re-acquires, certifies nothing for
   the segments it never saw, its verdicts and events after re-acquisition agree with the
   offline run's, and it exits cleanly on SIGINT;
2. the recorder (a subprocess) killed with SIGKILL while recording the live suite (winch_sim +
   certifier): the run goes on; the bag is readable (bagio.iter_raw) and its analysis says
   TRUNCATED (test_recorder.py::test_kill9_leaves_a_readable_bag covers a hand-fed recorder);
3. faulty winch data that test_nodes.py::test_bad_inputs_and_gaps does not send (NaN velocity,
   infinite command, zero / negative duration, NaN start, zero length, wrong count of one array,
   time discontinuity, duplicate with other content, a very old segment re-sent, a missing one):
   no FEASIBLE CableState is ever published from bad data, every fault is alarmed and counted,
   the worker survives and re-acquires;
4. node parameters (params/nodes/*.yaml and -p overrides): every bad value refused at start
   with an error naming the parameter, and at run time by SetParametersResult(successful=False,
   reason=...); bad node parameter *files* (one mistake each) refused.
"""

from __future__ import annotations

import gc
import itertools
import math
import os
import signal
import subprocess
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml
from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.node import Node
from rclpy.parameter import Parameter

from cdpr_monitor import analysis, bagio, params, runner
from cdpr_monitor.nodes import common
from cdpr_monitor.nodes.certifier import Certifier
from cdpr_monitor.nodes.recorder import Recorder
from cdpr_monitor.nodes.winch_sim import WinchSim
from cdpr_msgs.msg import CableState, ConfigurationChange, SlackAlarm, WinchState
from helpers.procs import stop_piped as _stop
from helpers.ros import Listener, Suite, endpoint_gids, matched_with_new
from helpers.waiting import settle, wait_for

pytestmark = pytest.mark.ros

REPO = Path(__file__).resolve().parents[2]
BAD = REPO / "test" / "data" / "bad_params"


@pytest.fixture(scope="module")
def offline() -> runner.RunResult:
    """The offline run of the paper's case over 0.1 s (reports kept): the reference."""
    return runner.run_case(params.load_case(), 0.1, keep=True)


def _diag(listener: Listener, key: str) -> list[str]:
    return [kv.value for d in listener.diagnostics for st in d.status for kv in st.values if kv.key == key]


def _overlap(a: tuple[float, float], b: tuple[float, float]) -> bool:
    return a[0] <= b[1] and b[0] <= a[1]


# --------------------------------------------------------------------------- 1. restart


def _certifier_process(venv_dir: Path) -> subprocess.Popen[str]:
    """``cdpr-run certifier`` as its own process (the environment's ROS_DOMAIN_ID)."""
    return subprocess.Popen(
        [str(venv_dir / "bin" / "cdpr-run"), "certifier", "--ros-args", "-p", "diagnostics_period:=0.1",
         "--log-level", "warn"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=dict(os.environ))


class ReadyWatch(Node):
    """Keeps every message on ``ready`` (name, key-values) in arrival order."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("test_ready_watch", **kwargs)
        self.messages: list[tuple[str, dict[str, str]]] = []
        self.create_subscription(DiagnosticStatus, common.TOPIC_READY, self._on_ready, common.ready_qos())

    def _on_ready(self, msg: DiagnosticStatus) -> None:
        self.messages.append((msg.name, {kv.key: kv.value for kv in msg.values}))


def latest(d: Any) -> dict[str, str]:
    """The key-values of a DiagnosticArray's first status."""
    return {kv.key: kv.value for kv in d.status[0].values} if d.status else {}


@pytest.mark.slow
def test_certifier_restarted_mid_run(suite: Suite, venv_dir: Path) -> None:
    """A certifier process killed with SIGKILL (a crash) while the winch publishes in real time,
    and a new ``cdpr-run certifier`` process started: what a user with a respawning launch gets."""
    offline = runner.run_case(params.load_case(), 0.2, keep=True)
    listener = suite.add(Listener)
    ready = suite.add(ReadyWatch)
    first = _certifier_process(venv_dir)
    second: subprocess.Popen[str] | None = None
    try:
        # real time (rate 0.02: 0.2 s simulated in 10 s wall), no flow control: the winch keeps
        # publishing while no certifier listens; it starts once the certifier subscribed.  While
        # the second process starts (seconds on a loaded machine) the winch is held (rate 1e-9,
        # a live parameter): it resumes once the new certifier is matched both ways, so the test
        # does not depend on how fast a process starts or how soon DDS discovers it
        sim = suite.add(WinchSim, parameter_overrides=[
            Parameter("duration", value=0.2), Parameter("rate", value=0.02), Parameter("max_in_flight", value=0),
            Parameter("wait_for_subscribers", value=1), Parameter("start_delay", value=0.5),
            Parameter("publish_clock", value=False), Parameter("wait_for_recorder", value=False),
        ])
        suite.start()
        wait_for(lambda: listener.hears_one() or first.poll() is not None,
                 120.0, "the listener matched with the first certifier")
        wait_for(lambda: len(listener.states) >= 20 or first.poll() is not None, 120.0, "the first certifier")
        assert first.poll() is None, _stop(first)
        first.send_signal(signal.SIGKILL)
        first.communicate(timeout=30)
        # what the winch had published when the certifier died bounds what it certified (its last
        # CableStates may still be on their way to the listener on a loaded machine)
        published_at_kill = sim.published
        settle(lambda: len(listener.states), what="the first certifier's last CableStates")
        killed_at = max(st.sequence for st in listener.states)
        wait_for(lambda: sim.published >= published_at_kill + 15, 60.0, "the winch to go on publishing")
        assert sim.set_parameters([Parameter("rate", value=1e-9)])[0].successful  # hold the winch
        held_at = sim.published
        entities = [(listener, sub) for sub in listener.subscriptions] + [(sim, sim.winch_pub)]
        old = [endpoint_gids(node, e) for node, e in entities]
        seen_ready, seen_diag = len(ready.messages), len(listener.diagnostics)
        second = _certifier_process(venv_dir)

        def second_is_up() -> bool:
            # its ready message (kernel loaded, its winch_state reader matched with the winch), the
            # winch's writer and the listener's readers matched with it, one of its diagnostics heard
            announced = any(name.endswith("/certifier") and int(v.get("winch_state_publishers", 0)) >= 1
                            for name, v in ready.messages[seen_ready:])
            heard = any(latest(d).get("segments_received") == "0" for d in listener.diagnostics[seen_diag:])
            return announced and heard and all(matched_with_new(node, e, o) for (node, e), o in zip(entities, old))

        wait_for(lambda: second_is_up() or second.poll() is not None, 300.0,
                 "the second certifier ready and matched with the listener and the winch")
        assert second.poll() is None, _stop(second)
        assert sim.published <= held_at + 1  # held: at most the segment due when the rate changed
        assert sim.set_parameters([Parameter("rate", value=0.02)])[0].successful  # resume, in real time
        wait_for(lambda: sim.finished, 120.0, "the winch")
        n = sim.total
        assert n == 200
        try:
            wait_for(lambda: any(st.sequence == n - 1 for st in listener.states) or second.poll() is not None,
                     60.0, "the second certifier")
        except AssertionError:
            got = sorted({st.sequence for st in listener.states})
            diag = [(kv.key, kv.value) for d in listener.diagnostics[-2:] for st in d.status for kv in st.values]
            raise AssertionError(f"second certifier: CableStates {got[-5:]}, last diagnostics {diag}, "
                                 f"output: {_stop(second)[-3000:]}") from None
        assert second.poll() is None, _stop(second)
        settle(lambda: len(listener.states), what="the second certifier's CableStates")
    finally:
        for proc in (first, second):
            if proc is not None:
                out = _stop(proc)
    assert second is not None and second.returncode == 0, out  # SIGINT: a clean exit

    by_seq: dict[int, list[CableState]] = {}
    for st in listener.states:
        by_seq.setdefault(st.sequence, []).append(st)
    seen = sorted(by_seq)
    # the first certifier's verdicts are 0..stop without a hole; the second one's start after the hole
    stop = next((a for a, b in itertools.pairwise(seen) if b != a + 1), seen[-1])
    assert stop >= killed_at - 1, (stop, killed_at)
    resumed = min((k for k in seen if k > stop), default=n)
    missing = set(range(stop + 1, resumed))
    print(f"\n[test_faults] restart: first certifier (SIGKILL) up to segment {stop}, second from {resumed}; "
          f"{len(missing)} segments never certified")
    assert len(missing) >= 5
    assert seen == [k for k in range(n) if k not in missing]
    # nothing certified for the missing segments, no FEASIBLE state spans more than its segment
    assert not any(k in missing for k in by_seq)
    dt = 0.001
    for st in listener.states:
        if st.status == CableState.FEASIBLE:
            assert math.isclose(st.t_start, st.sequence * dt, abs_tol=1e-12), st.sequence
            assert math.isclose(st.t_end - st.t_start, dt, rel_tol=1e-9), st.sequence
    # the new certifier reports the gap: DATA_FAULT alarm naming the segment it started at, diagnostics
    faults = [a for a in listener.alarms if a.kind == SlackAlarm.DATA_FAULT]
    assert any(f"stream starts at segment {resumed}" in a.message and "re-acquiring" in a.message for a in faults), \
        [a.message for a in faults]
    wait_for(lambda: any(int(v) >= 1 for v in _diag(listener, "gaps")), 60.0, "diagnostics with the gap")
    # re-acquired at its first segment; from there every verdict agrees with the offline run's
    for k in range(resumed, n):
        (state,) = by_seq[k]
        rep = offline.reports[k]
        assert state.status == CableState.FEASIBLE, (k, state.reason)
        assert state.configuration == params.configuration_label(rep.taut), k
    # and the events after re-acquisition are the offline run's (same cables, overlapping brackets)
    t_resume = resumed * dt
    got = [c for c in listener.changes if c.t_lower >= t_resume]
    # the re-acquisition itself is published as a change of cause REACQUIRED
    reacquired = [c for c in got if c.cause == ConfigurationChange.REACQUIRED]
    assert len(reacquired) == 1 and not reacquired[0].taut_before, reacquired
    # acquired at the start of segment `resumed`: the configuration the offline run ends the
    # previous segment with (a change inside segment `resumed` follows as its own event)
    at_start = offline.reports[resumed - 1].taut if resumed > 0 else offline.initial
    assert reacquired[0].configuration_after == params.configuration_label(at_start)
    got = [c for c in got if c.cause != ConfigurationChange.REACQUIRED]
    want = [e for e in offline.events if e.t_lower >= t_resume]
    assert want, "the paper's case changes configuration at 0.0934, 0.0935, 0.1728 and 0.1872 s"
    assert len(got) == len(want)
    exact = 0
    for c, e in zip(got, want):
        assert (tuple(c.taut_before), tuple(c.taut_after), c.cable) == (
            tuple(i + 1 for i in e.before), tuple(i + 1 for i in e.after), e.cable + 1)
        assert c.certified and e.certified
        assert _overlap((c.t_lower, c.t_upper), (e.t_lower, e.t_upper))
        exact += (c.t_lower, c.t_upper) == (e.t_lower, e.t_upper)
    print(f"[test_faults] restart: {len(got)} events after re-acquisition agree with the offline run "
          f"({exact} with bit-identical brackets)")


# --------------------------------------------------------------------------- 2. kill -9 recorder


@pytest.mark.slow
def test_recorder_kill9_while_recording_the_live_suite(suite: Suite, tmp_path: Path, venv_dir: Path) -> None:
    bag = tmp_path / "live_kill9"
    proc = subprocess.Popen(
        [str(venv_dir / "bin" / "cdpr-run"), "recorder", "--ros-args", "-p", f"output:={bag}",
         "-p", "chunk_size:=4096", "--log-level", "warn"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=dict(os.environ))
    try:
        listener = suite.add(Listener)
        certifier = suite.add(Certifier, parameter_overrides=[Parameter("diagnostics_period", value=0.2)])
        # the recorder process counted by its ready message (alive, winch_state and cable_state
        # matched), not by the subscription count: a reader of a process killed by an earlier test
        # stays matched until its lease runs out
        sim = suite.add(WinchSim, parameter_overrides=[
            Parameter("duration", value=0.06), Parameter("wait_for_subscribers", value=2),
            Parameter("wait_for_recorder", value=True), Parameter("start_delay", value=1.0),
        ])
        suite.start()
        wait_for(lambda: certifier.processed >= 30 or proc.poll() is not None, 120.0, "the run to get going")
        assert proc.poll() is None, proc.stdout.read() if proc.stdout else ""
        # held mid-run (rate 1e-9, a live parameter) until the recorder's file holds complete chunks
        # of both topics: a recorder process lagging on a loaded machine has written nothing yet
        assert sim.set_parameters([Parameter("rate", value=1e-9)])[0].successful
        wait_for(lambda: {"/winch_state", "/cable_state"} <= {r.topic for r in bagio.iter_raw(bag, [])}
                 if bagio.mcap_files(bag) else False, 300.0, "the recorder's first chunks")
        proc.send_signal(signal.SIGKILL)
        proc.communicate(timeout=30)
        assert sim.set_parameters([Parameter("rate", value=0.0)])[0].successful  # flow control again
        # the suite does not depend on the recorder
        wait_for(lambda: sim.all_acknowledged and certifier.idle, 120.0, "the rest of the run")
        wait_for(lambda: len(listener.states) >= sim.total, 60.0, "every CableState")
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    assert [s.sequence for s in listener.states] == list(range(sim.total))
    files = bagio.mcap_files(bag)
    assert files and not bagio.is_complete(files[-1])
    errors: list[str] = []
    raws = list(bagio.iter_raw(bag, errors))
    topics = {r.topic for r in raws}
    assert {"/winch_state", "/cable_state"} <= topics, topics
    rec = analysis.read_bag(bag)
    assert rec.reader == "mcap" and rec.truncated
    winch = [w.sequence for w in rec.winch]
    states = [s.sequence for s in rec.states]
    print(f"\n[test_faults] recorder killed: {len(raws)} messages readable ({len(winch)} winch_state, "
          f"{len(states)} cable_state of {sim.total})")
    assert winch == list(range(len(winch))) and 0 < len(winch) < sim.total
    assert states == list(range(len(states))) and len(states) > 0
    # what was recorded is what the live listener got
    for s in rec.states:
        live = listener.states[s.sequence]
        assert (s.status, s.configuration) == (live.status, live.configuration)
    out = subprocess.run([str(venv_dir / "bin" / "cdpr-monitor"), "analyze", str(bag)], capture_output=True,
                         text=True, timeout=120, env=dict(os.environ))
    assert out.returncode == 0, out.stderr
    assert "TRUNCATED" in out.stdout and "cut short" in out.stdout, out.stdout[:2000]


# --------------------------------------------------------------------------- 3. bad winch data


class Feeder(Node):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__("test_fault_feeder", **kwargs)
        self.pub = self.create_publisher(WinchState, common.TOPIC_WINCH_STATE, common.stream_qos())


def test_bad_winch_data_is_never_certified(suite: Suite, offline: runner.RunResult) -> None:
    listener = suite.add(Listener)
    certifier = suite.add(Certifier, parameter_overrides=[Parameter("diagnostics_period", value=0.1)])
    feeder = suite.add(Feeder)
    suite.start()
    wait_for(lambda: feeder.pub.get_subscription_count() >= 1, 60.0, "matching")
    setup = runner.build(params.load_case())
    per = setup.controller.inner_per_outer
    msgs = [common.winch_state_msg(s, per) for s in setup.controller.segments(0.045)]

    def bad(k: int, change: Callable[[WinchState], None]) -> WinchState:
        m = common.winch_state_msg(common.segment_from_msg(msgs[k]), per)
        change(m)
        return m

    def setitem(field: str, i: int, value: float) -> Callable[[WinchState], None]:
        def f(m: WinchState) -> None:
            arr = list(getattr(m, field))
            arr[i] = value
            setattr(m, field, arr)
        return f

    # (sequence, corruption, words the alarm must contain); 3 good segments after each
    faults: list[tuple[int, Callable[[WinchState], None], str]] = [
        (3, setitem("actuator_velocity", 2, math.nan), "actuator_velocity of cable(s) [3] is not finite"),
        (7, setitem("commanded_velocity", 0, math.inf), "commanded_velocity of cable(s) [1] is not finite"),
        (11, lambda m: setattr(m, "segment_duration", -0.001), "segment_duration -0.001 s"),
        (15, lambda m: setattr(m, "segment_duration", 0.0), "segment_duration 0.0 s"),
        (19, lambda m: setattr(m, "segment_start", math.nan), "segment_start is nan"),
        (23, setitem("length", 4, 0.0), "length of cable(s) [5] is not positive"),
        (27, lambda m: setattr(m, "commanded_velocity", list(m.commanded_velocity) + [0.0]), "9 values"),
    ]
    bad_seqs = {k for k, _, _ in faults}
    stream: list[WinchState] = []
    k = 0
    for seq, change, _ in faults:
        stream += msgs[k:seq]
        stream.append(bad(seq, change))
        k = seq + 1
    stream += msgs[k:31]
    stream.append(bad(31, lambda m: setattr(m, "segment_start", m.segment_start + 1e-6)))  # time discontinuity
    stream += msgs[32:34]
    stream.append(bad(33, setitem("length", 0, msgs[33].length[0] + 0.01)))  # duplicate, other content
    stream += msgs[34:36]
    stream.append(msgs[2])  # very old segment re-sent
    stream += msgs[36:39] + msgs[40:45]  # 39 missing
    for m in stream:
        feeder.pub.publish(m)
    wait_for(lambda: certifier.received >= len(stream) and certifier.idle, 240.0, "the certifier")
    wait_for(lambda: len(listener.states) >= 45, 60.0, "the states")  # one per sequence 0..44
    settle(lambda: (len(listener.states), len(listener.alarms)), what="the states and alarms")

    by_seq: dict[int, list[CableState]] = {}
    for s in listener.states:
        by_seq.setdefault(s.sequence, []).append(s)
    assert set(by_seq) == set(range(45)) and len(listener.states) == 45
    # nothing certified from bad data
    for seq in bad_seqs | {39}:
        assert [s.status for s in by_seq[seq]] == [CableState.GAP], (seq, [s.reason for s in by_seq[seq]])
    # every state's interval is ordered, the GAP of the negative-duration segment 11 too (issue 19 item 7)
    assert all(s.t_start <= s.t_end for s in listener.states), [(s.sequence, s.t_start, s.t_end)
                                                                for s in listener.states if not s.t_start <= s.t_end]
    # the discontinuous segment: a GAP, not certified (32 re-acquires); the altered duplicate and the
    # old re-sent segment are ignored (their sequence numbers keep their one state)
    assert [s.status for s in by_seq[31]] == [CableState.GAP] and "starts at" in by_seq[31][0].reason
    for seq in (2, 33):
        assert [s.status for s in by_seq[seq]] == [CableState.FEASIBLE], seq
    # every FEASIBLE state carries the genuine segment's times and the offline configuration
    for s in listener.states:
        if s.status == CableState.FEASIBLE:
            start = msgs[s.sequence].segment_start
            assert (s.t_start, s.t_end) == (start, start + msgs[s.sequence].segment_duration), s.sequence
            assert s.configuration == params.configuration_label(offline.reports[s.sequence].taut)
    # re-acquired after every fault
    for seq in sorted(bad_seqs | {31, 39}):
        nxt = by_seq[seq + 1][-1]
        assert nxt.status == CableState.FEASIBLE, (seq + 1, nxt.reason)
    # (the stall alarm may come too: the feeder publishes everything at once, then stops)
    alarms = [a for a in listener.alarms if a.kind == SlackAlarm.DATA_FAULT and "stall" not in a.message
              and "resumed" not in a.message]
    text = " | ".join(a.message for a in alarms)
    for seq, _, words in faults:
        assert any(f"segment {seq}" in a.message and words in a.message for a in alarms), (seq, words, text)
    assert "segments 39..39 missing" in text and "duplicate or out of order" in text and "starts at" in text
    assert all(a.severity == SlackAlarm.ERROR for a in alarms)
    assert certifier.faults >= len(faults) + 4 and certifier.gaps >= len(faults) + 1
    wait_for(lambda: any(int(v) == certifier.faults for v in _diag(listener, "faults")), 60.0, "diagnostics")
    assert any(v for v in _diag(listener, "last_fault"))
    assert certifier._worker.is_alive()
    assert listener.states[-1].status == CableState.FEASIBLE and listener.states[-1].sequence == 44


# --------------------------------------------------------------------------- 4. node parameters

NODES: dict[str, type[Node]] = {"certifier": Certifier, "winch_sim": WinchSim, "recorder": Recorder}

# node, parameter, bad value, text the error must contain (beside the parameter's name)
START_CASES: list[tuple[str, str, Any, str]] = [
    ("certifier", "time_tolerance", -1.0, "out of range"),
    ("certifier", "time_tolerance", 2.0, "out of range"),
    ("certifier", "diagnostics_period", 0.0, "out of range"),
    ("certifier", "diagnostics_period", "fast", "type"),
    ("certifier", "lag_warning", -1.0, "out of range"),
    ("certifier", "markers_every", 0, "out of range"),
    ("certifier", "pose_every", 0, "out of range"),
    ("certifier", "change_history", 0, "out of range"),
    ("certifier", "max_gap_states", 0, "out of range"),
    ("certifier", "initial_configuration", "19", "cable 9 does not exist"),
    ("certifier", "case_file", "/nonexistent/case.yaml", "cannot read file"),
    ("certifier", "robot_file", str(BAD / "robot_negative_mass.yaml"), "platform_mass"),
    ("certifier", "tracker_file", str(BAD / "tracker_epsilon_zero.yaml"), "epsilon"),
    ("winch_sim", "start_delay", 100.0, "out of range"),
    ("winch_sim", "wait_for_subscribers", -1, "out of range"),
    ("winch_sim", "duration", -1.0, "out of range"),
    ("winch_sim", "gain", -1.0, "out of range"),
    ("winch_sim", "actuator_time_constant", 11.0, "out of range"),
    ("winch_sim", "rate", 2000.0, "out of range"),
    ("winch_sim", "outer_period", 0.001, "integer multiple"),
    ("winch_sim", "controller_file", str(BAD / "controller_not_multiple.yaml"), "outer_period"),
    ("winch_sim", "trajectory_file", str(BAD / "trajectory_nan_radius.yaml"), "radius"),
    ("winch_sim", "publish_clock", 1, "type"),
    ("recorder", "compression", "gzip", "unsupported value 'gzip' (supported: zstd, lz4, none)"),
    ("recorder", "chunk_size", 10, "out of range"),
    ("recorder", "max_bag_size", -1, "out of range"),
    ("recorder", "max_bag_duration", -1.0, "out of range"),
]


def _start_error(ctx: Any, node: str, overrides: list[Parameter], cli: list[str] | None = None) -> str:
    """The error message of creating the node (AssertionError if it starts)."""
    try:
        n = NODES[node](context=ctx, parameter_overrides=overrides, cli_args=cli or [])
    except Exception as err:
        return f"{type(err).__name__}: {err}"
    n.destroy_node()
    raise AssertionError(f"{node} started with {[(p.name, p.value) for p in overrides]} {cli or ''}")


def _undestroyed(cls: type[Node]) -> list[Node]:
    """The instances of ``cls`` in memory whose rcl node is not destroyed."""
    out = []
    for obj in gc.get_objects():
        if isinstance(obj, cls):
            try:
                with obj.handle:
                    out.append(obj)
            except Exception:  # destroyed: rclpy's InvalidHandle
                pass
    return out


@pytest.mark.parametrize(("node", "name", "value"), [
    ("certifier", "time_tolerance", -1.0),  # refused while reading the parameters
    ("certifier", "case_file", "/nonexistent/case.yaml"),  # refused while configuring (autostart)
    ("winch_sim", "duration", -1.0),
    ("recorder", "compression", "gzip"),
])
def test_a_node_refused_at_start_is_destroyed_at_once(ctx: Any, tmp_path: Path, node: str, name: str,
                                                      value: Any) -> None:
    """A constructor that raises leaves no live rcl node for the garbage collector to finalize
    later (rclpy doing so from the collector once hung Fast DDS's participant destruction in this
    suite): the half-built node was destroyed before the error reached the caller."""
    before = {id(n) for n in _undestroyed(NODES[node])}
    _start_error(ctx, node, [Parameter(name, value=value), *_recorder_output(node, tmp_path, name)])
    assert [n for n in _undestroyed(NODES[node]) if id(n) not in before] == []


@pytest.fixture
def ctx(rclpy_context: Any, tmp_path: Path) -> Any:
    return rclpy_context


def _recorder_output(node: str, tmp_path: Path, name: str) -> list[Parameter]:
    return [Parameter("output", value=str(tmp_path / f"bag_{name}"))] if node == "recorder" else []


@pytest.mark.parametrize(("node", "name", "value", "text"), START_CASES,
                         ids=[f"{n}-{p}-{v!r}" for n, p, v, _ in START_CASES])
def test_bad_node_parameter_refused_at_start(ctx: Any, tmp_path: Path, node: str, name: str, value: Any,
                                             text: str) -> None:
    err = _start_error(ctx, node, [Parameter(name, value=value), *_recorder_output(node, tmp_path, name)])
    assert text in err, err
    assert name in err or name.replace("_file", "") in err or Path(str(value)).name in err, err


@pytest.mark.parametrize("value", [0.0, -1.0])
def test_recorder_discovery_period_refused_with_its_name(ctx: Any, tmp_path: Path, value: float) -> None:
    err = _start_error(ctx, "recorder", [Parameter("discovery_period", value=value),
                                         Parameter("output", value=str(tmp_path / "bag"))])
    assert "discovery_period" in err, err


def test_recorder_refuses_a_non_empty_output(ctx: Any, tmp_path: Path) -> None:
    out = tmp_path / "full"
    out.mkdir()
    (out / "something").write_text("x")
    err = _start_error(ctx, "recorder", [Parameter("output", value=str(out))])
    assert "not empty" in err and str(out) in err, err


# node, parameter, value, text of SetParametersResult.reason (refused at run time)
LIVE_CASES: list[tuple[str, str, Any, str]] = [
    ("certifier", "lag_warning", -1.0, "out of range"),
    ("certifier", "markers_every", 0, "out of range"),
    ("certifier", "markers_every", "x", "type"),
    ("certifier", "pose_every", -2, "out of range"),
    ("certifier", "time_tolerance", 0.1, "read-only"),
    ("certifier", "initial_configuration", "345678", "read-only"),
    ("certifier", "case_file", "params/paper_case.yaml", "read-only"),
    ("winch_sim", "rate", 2000.0, "out of range"),
    ("winch_sim", "rate", -0.5, "out of range"),
    ("winch_sim", "max_in_flight", -1, "out of range"),
    ("winch_sim", "max_in_flight", 0, "max_in_flight"),  # rate 0 (flow control) needs a window
    ("winch_sim", "start_delay", 1.0, "read-only"),
    ("winch_sim", "duration", 1.0, "read-only"),
    ("recorder", "compression", "lz4", "read-only"),
    ("recorder", "chunk_size", 4096, "read-only"),
    ("recorder", "output", "/tmp/elsewhere", "read-only"),
]


@pytest.fixture
def live_nodes(ctx: Any, tmp_path: Path) -> dict[str, Node]:
    nodes = {"certifier": Certifier(context=ctx), "winch_sim": WinchSim(context=ctx),
             "recorder": Recorder(context=ctx, parameter_overrides=[Parameter("output", value=str(tmp_path / "b"))])}
    yield nodes
    for n in nodes.values():
        n.destroy_node()


def test_bad_node_parameters_refused_at_run_time(live_nodes: dict[str, Node]) -> None:
    for node, name, value, text in LIVE_CASES:
        n = live_nodes[node]
        before = n.get_parameter(name).value
        (r,) = n.set_parameters([Parameter(name, value=value)])
        assert not r.successful, (node, name, value)
        assert text in r.reason, (node, name, value, r.reason)
        assert n.get_parameter(name).value == before, (node, name)
    cert, sim = live_nodes["certifier"], live_nodes["winch_sim"]
    # good live values are applied
    assert cert.set_parameters([Parameter("lag_warning", value=0.25)])[0].successful and cert.params.lag_warning == 0.25
    assert cert.set_parameters([Parameter("markers_every", value=5)])[0].successful and cert.params.markers_every == 5
    assert cert.set_parameters([Parameter("pose_every", value=3)])[0].successful and cert.params.pose_every == 3
    # the cross-check goes both ways: with an unlimited window, rate 0 is refused
    assert sim.set_parameters([Parameter("rate", value=1.0)])[0].successful
    assert sim.set_parameters([Parameter("max_in_flight", value=0)])[0].successful
    (r,) = sim.set_parameters([Parameter("rate", value=0.0)])
    assert not r.successful and "max_in_flight" in r.reason and sim.params.rate == 1.0


def _params_file(tmp_path: Path, node: str, key: str, value: Any) -> Path:
    """params/nodes/<node>.yaml with one entry changed (or added)."""
    data = yaml.safe_load((REPO / "params" / "nodes" / f"{node}.yaml").read_text())
    data[f"/**/{node}"]["ros__parameters"][key] = value
    if node == "recorder":
        data[f"/**/{node}"]["ros__parameters"]["output"] = str(tmp_path / f"bag_{key}")
    path = tmp_path / f"{node}_{key}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


# one mistake per copy of the shipped node parameter file
FILE_CASES: list[tuple[str, str, Any, str]] = [
    ("certifier", "diagnostics_period", 0.0, "out of range"),
    ("certifier", "markers_every", 2.5, "type"),
    ("certifier", "initial_configuration", "3456789", "cable 9 does not exist"),
    ("certifier", "time_tolerance", -1.0e-9, "out of range"),
    ("winch_sim", "max_in_flight", -3, "out of range"),
    ("winch_sim", "inner_period", 0.003, "integer multiple"),
    ("winch_sim", "rate", "fast", "type"),
    ("recorder", "compression", "bz2", "unsupported value"),
    ("recorder", "chunk_size", 100, "out of range"),
]


@pytest.mark.parametrize(("node", "key", "value", "text"), FILE_CASES,
                         ids=[f"{n}-{k}-{v!r}" for n, k, v, _ in FILE_CASES])
def test_bad_node_parameter_file_refused(ctx: Any, tmp_path: Path, node: str, key: str, value: Any,
                                         text: str) -> None:
    path = _params_file(tmp_path, node, key, value)
    err = _start_error(ctx, node, [], ["--ros-args", "--params-file", str(path)])
    assert text in err, err


def test_shipped_node_parameter_files_start(ctx: Any, tmp_path: Path) -> None:
    for node in NODES:
        path = _params_file(tmp_path, node, "output", str(tmp_path / "bag_ok")) if node == "recorder" else (
            REPO / "params" / "nodes" / f"{node}.yaml")
        n = NODES[node](context=ctx, cli_args=["--ros-args", "--params-file", str(path)])
        n.destroy_node()


@pytest.mark.parametrize("node", ["certifier", "winch_sim", "recorder"])
def test_misspelt_key_in_node_parameter_file_refused(ctx: Any, tmp_path: Path, node: str) -> None:
    key = {"certifier": "lag_warnin", "winch_sim": "max_in_flght", "recorder": "chunk_sise"}[node]
    path = _params_file(tmp_path, node, key, 1)
    err = _start_error(ctx, node, [], ["--ros-args", "--params-file", str(path)])
    assert key in err, err
