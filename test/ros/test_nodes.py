"""The node suite over real loopback DDS: nodes in-process, an executor spun in a thread.

conftest.py gives the session its own ROS_DOMAIN_ID and localhost-only discovery.
"""

from __future__ import annotations

import math
import os
import subprocess
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy
from rclpy.serialization import serialize_message
from visualization_msgs.msg import MarkerArray

from cdpr_monitor import params, runner
from cdpr_monitor.certify import Status
from cdpr_monitor.nodes import common
from cdpr_monitor.nodes.certifier import Certifier
from cdpr_monitor.nodes.winch_sim import WinchSim
from cdpr_msgs.msg import CableState, ConfigurationChange, SlackAlarm, WinchState
from helpers.ros import Listener, Suite
from helpers.waiting import settle, wait_for

pytestmark = pytest.mark.ros


DURATION = 0.1  # s simulated: two configuration changes (~0.0934 s)


def test_events_equal_offline_run(suite: Suite) -> None:
    listener = suite.add(Listener)
    certifier = suite.add(Certifier, parameter_overrides=[Parameter("diagnostics_period", value=0.2)])
    sim = suite.add(WinchSim, parameter_overrides=[
        Parameter("duration", value=DURATION), Parameter("wait_for_subscribers", value=1),
        Parameter("start_delay", value=0.3), Parameter("wait_for_recorder", value=False),
    ])
    suite.start()
    wait_for(lambda: sim.all_acknowledged and certifier.idle, 120.0, "the certifier to catch up")
    n = sim.total
    wait_for(lambda: len(listener.states) >= n, 60.0, "every CableState")
    offline = runner.run_case(params.load_case(), DURATION)
    assert len(offline.events) == 2
    wait_for(lambda: len(listener.changes) >= len(offline.events), 60.0, "the changes")

    got = [(c.t_lower, c.t_upper, tuple(c.taut_before), tuple(c.taut_after), c.cause, c.cable, c.certified)
           for c in listener.changes]
    want = [(e.t_lower, e.t_upper, tuple(i + 1 for i in e.before), tuple(i + 1 for i in e.after), int(e.cause),
             e.cable + 1, e.certified) for e in offline.events]
    assert got == want
    assert [c.configuration_after for c in listener.changes] == [params.configuration_label(e.after)
                                                                 for e in offline.events]
    assert [s.sequence for s in listener.states] == list(range(n))
    assert all(s.status == CableState.FEASIBLE for s in listener.states)
    assert listener.states[0].configuration == "345678"
    assert listener.states[-1].configuration == params.configuration_label(offline.final)
    last = listener.states[-1]
    assert len(last.tension_lower) == 8 and len(last.slack_margin_upper) == 8
    assert math.isclose(last.t_end, DURATION, rel_tol=1e-9)
    assert sim.counts[common.TOPIC_WINCH_STATE] == n
    wait_for(lambda: len(listener.diagnostics) > 0, 60.0, "diagnostics")
    values = {kv.key: kv.value for kv in listener.diagnostics[-1].status[0].values}
    assert {"configuration", "status", "segments_behind", "lag_wall_max_s", "gaps", "faults"} <= set(values)
    assert certifier.gaps == 0 and certifier.faults == 0
    assert not [a for a in listener.alarms if a.kind == SlackAlarm.DATA_FAULT]
    # configuration_change is TRANSIENT_LOCAL: a late subscriber still gets the history
    late = Listener(context=suite.context)
    suite.executor.add_node(late)
    suite.nodes.append(late)
    wait_for(lambda: len(late.changes) == len(offline.events), 60.0, "the history of changes")
    assert [c.t_lower for c in late.changes] == [e.t_lower for e in offline.events]


def test_real_time_rate_never_drops(suite: Suite) -> None:
    listener = suite.add(Listener)
    certifier = suite.add(Certifier)
    sim = suite.add(WinchSim, parameter_overrides=[
        Parameter("duration", value=0.02), Parameter("rate", value=0.5), Parameter("max_in_flight", value=0),
        Parameter("start_delay", value=0.3), Parameter("publish_clock", value=False),
        Parameter("wait_for_recorder", value=False),
    ])
    suite.start()
    wait_for(lambda: sim.finished, 60.0, "the simulation")
    # 0.02 s simulated at half real time: at least 0.04 s wall (the upper bound only catches a hang)
    assert 0.038 <= sim.wall_elapsed < 120.0
    wait_for(lambda: sim.all_acknowledged and certifier.idle, 60.0, "the certifier")
    wait_for(lambda: len(listener.states) >= 20, 60.0, "the states")
    assert [s.sequence for s in listener.states] == list(range(20))
    assert common.TOPIC_CLOCK not in sim.counts
    # joint_states at a display's rate (joint_states_every 10): segments 0 and 10, and the last
    assert sim.counts[common.TOPIC_JOINT_STATES] == 3 and sim.counts[common.TOPIC_WINCH_STATE] == 20


class Display(Node):
    """Keeps the certifier's display topics (cable_markers, platform_pose)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("test_display", **kwargs)
        self.markers: list[MarkerArray] = []
        self.poses: list[PoseStamped] = []
        qos = common.stream_qos()
        self.create_subscription(MarkerArray, common.TOPIC_MARKERS, self.markers.append, qos)
        self.create_subscription(PoseStamped, common.TOPIC_POSE, self.poses.append, qos)


def test_markers_and_pose_decimated_cable_state_every_segment(suite: Suite) -> None:
    listener = suite.add(Listener)
    display = suite.add(Display)
    certifier = suite.add(Certifier, parameter_overrides=[Parameter("markers_every", value=7),
                                                          Parameter("pose_every", value=3)])
    sim = suite.add(WinchSim, parameter_overrides=[
        Parameter("duration", value=0.03), Parameter("wait_for_subscribers", value=1),
        Parameter("start_delay", value=0.5), Parameter("wait_for_recorder", value=False),
    ])
    suite.start()
    wait_for(lambda: sim.all_acknowledged and certifier.idle, 120.0, "the run")
    wait_for(lambda: len(listener.states) >= 30 and len(display.markers) >= 5 and len(display.poses) >= 10,
             10.0, "the messages")
    settle(lambda: (len(listener.states), len(display.markers), len(display.poses)), what="the messages")
    states = {s.sequence: s for s in listener.states}
    assert [s.sequence for s in listener.states] == list(range(30))
    ends = {k: s.t_end for k, s in states.items()}
    # markers for segments 0, 7, 14, 21, 28 only, stamped with the segment's end, 8 cables + platform
    assert [common.seconds(m.markers[0].header.stamp) for m in display.markers] == pytest.approx(
        [ends[k] for k in range(0, 30, 7)], abs=1e-9)
    assert all(len(m.markers) == 9 for m in display.markers)
    last, rep = display.markers[-1], states[28]
    taut = {i - 1 for i in rep.taut_cables}
    assert [m.color.g > 0.7 for m in last.markers[:8]] == [i in taut for i in range(8)]
    # the cable lines end at different attachment points (the reused message was updated per cable)
    ends_xyz = {(m.points[1].x, m.points[1].y, m.points[1].z) for m in last.markers[:8]}
    assert len(ends_xyz) == 8 and all(len(m.points) == 2 for m in last.markers[:8])
    # platform_pose every 3rd segment, equal to the CableState's pose of that segment
    assert [round(common.seconds(p.header.stamp), 9) for p in display.poses] == [
        round(ends[k], 9) for k in range(0, 30, 3)]
    by_end = {round(t, 9): k for k, t in ends.items()}
    for p in display.poses:
        assert p.pose == states[by_end[round(common.seconds(p.header.stamp), 9)]].pose
    assert certifier.counts[common.TOPIC_MARKERS] == 5 and certifier.counts[common.TOPIC_POSE] == 10


def test_default_decimation() -> None:
    from cdpr_monitor.nodes.certifier import PARAMETERS

    assert PARAMETERS["markers_every"][0] == 20 and PARAMETERS["pose_every"][0] == 10


@pytest.mark.parametrize("frame_id", ["", "w", "world", "abcdefgh", "x" * 13])
def test_header_sequence_reads_serialized_messages(frame_id: str) -> None:
    setup = runner.build(params.load_case())
    seg = setup.controller.next_segment()
    rep = setup.tracker.process(seg)
    for seq in (0, 1, 255, 2**40 + 7):
        state = common.cable_state_msg(rep, setup.model)
        state.header.frame_id, state.sequence = frame_id, seq
        winch = common.winch_state_msg(seg, 10)
        winch.header.frame_id, winch.sequence = frame_id, seq
        assert common.header_sequence(bytes(serialize_message(state))) == seq
        assert common.header_sequence(bytes(serialize_message(winch))) == seq


class Feeder(Node):
    """Publishes hand-made WinchState messages (from the controller's true segments)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("test_feeder", **kwargs)
        self.pub = self.create_publisher(WinchState, common.TOPIC_WINCH_STATE, common.stream_qos())


def test_bad_inputs_and_gaps(suite: Suite) -> None:
    listener = suite.add(Listener)
    certifier = suite.add(Certifier, parameter_overrides=[Parameter("diagnostics_period", value=0.1)])
    feeder = suite.add(Feeder)
    suite.start()
    wait_for(lambda: feeder.pub.get_subscription_count() >= 1, 60.0, "matching")
    setup = runner.build(params.load_case())
    per = setup.controller.inner_per_outer
    msgs = [common.winch_state_msg(s, per) for s in setup.controller.segments(0.024)]

    def bad(k: int, change: Callable[[WinchState], None]) -> WinchState:
        m = common.winch_state_msg(common.segment_from_msg(msgs[k]), per)
        change(m)
        return m

    stream: list[WinchState] = msgs[0:3]
    stream.append(bad(3, lambda m: setattr(m, "length", [math.nan] + list(m.length[1:]))))  # NaN
    stream += msgs[4:6]
    stream.append(bad(6, lambda m: setattr(m, "length", [-1.0] + list(m.length[1:]))))  # negative length
    stream += msgs[7:9]
    stream.append(bad(9, lambda m: setattr(m, "length", list(m.length[:7]))))  # wrong cable count
    stream += msgs[10:12]
    stream += msgs[13:15]  # 12 missing
    stream.append(msgs[14])  # duplicate
    stream += [msgs[15], msgs[17], msgs[16]]  # reordered
    stream.append(bad(18, lambda m: setattr(m, "actuator_time_constant", 0.0)))  # non-positive t_a
    stream += msgs[19:24]
    for m in stream:
        feeder.pub.publish(m)
    wait_for(lambda: certifier.received >= len(stream) and certifier.idle, 240.0, "the certifier")
    wait_for(lambda: len(listener.states) >= len(stream), 60.0, "the states")
    settle(lambda: (len(listener.states), len(listener.alarms)), what="the states and alarms")

    gaps = {s.sequence for s in listener.states if s.status == CableState.GAP}
    assert gaps == {3, 6, 9, 12, 16, 18}  # the duplicate 14 and the late 16 are ignored (no second state)
    by_seq: dict[int, list[CableState]] = {}
    for s in listener.states:
        by_seq.setdefault(s.sequence, []).append(s)
    assert set(by_seq) == set(range(24)), "one CableState for every segment"
    assert all(len(v) == 1 for v in by_seq.values()), {k: len(v) for k, v in by_seq.items() if len(v) != 1}
    for k in (0, 1, 2):
        assert by_seq[k][0].status == CableState.FEASIBLE
    # after each gap the tracker re-acquires (every 6/5-cable configuration at the segment start)
    for k in (4, 7, 10, 13, 19, 23):
        assert by_seq[k][-1].status == CableState.FEASIBLE, (k, by_seq[k][-1].reason)
        assert by_seq[k][-1].configuration == "345678"
    faults = [a for a in listener.alarms if a.kind == SlackAlarm.DATA_FAULT]
    text = " | ".join(a.message for a in faults)
    for needle in ("length of cable(s) [1] is not finite", "length of cable(s) [1] is not positive",
                   "length has 7 values", "segments 12..12 missing", "segment 14: duplicate",
                   "time constant 0.0 s must be positive"):
        assert needle in text, needle
    assert certifier.faults >= 7 and certifier.gaps >= 5
    wait_for(lambda: any(int(kv.value) >= 7 for d in listener.diagnostics for kv in d.status[0].values
                         if kv.key == "faults"), 60.0, "diagnostics counting the faults")
    levels = {d.status[0].level for d in listener.diagnostics}
    assert levels & {DiagnosticStatus.ERROR, DiagnosticStatus.WARN} or certifier.faults > 0
    assert certifier._worker.is_alive()


def test_winch_sim_parameters(suite: Suite, repo_root: Path) -> None:
    sim = suite.add(WinchSim, cli_args=["--ros-args", "--params-file", str(repo_root / "params/nodes/winch_sim.yaml")])
    assert sim.get_parameter("rate").value == 0.0
    assert sim.get_parameter("max_in_flight").value >= 1
    r = sim.set_parameters([Parameter("max_in_flight", value=0)])[0]
    assert not r.successful and "max_in_flight" in r.reason
    r = sim.set_parameters([Parameter("rate", value=-1.0)])[0]
    assert not r.successful
    r = sim.set_parameters([Parameter("gain", value=3.0)])[0]
    assert not r.successful  # read-only once running
    r = sim.set_parameters([Parameter("rate", value=2.0)])[0]
    assert r.successful and sim.params.rate == 2.0
    # validated together, applied after: rate 1 with an unlimited window is fine, then rate 0 is not
    r = sim.set_parameters_atomically([Parameter("rate", value=1.0), Parameter("max_in_flight", value=0)])
    assert r.successful and (sim.params.rate, sim.params.max_in_flight) == (1.0, 0)
    r = sim.set_parameters([Parameter("rate", value=0.0)])[0]
    assert not r.successful and "flow control" in r.reason and sim.params.rate == 1.0
    desc = sim.describe_parameter("gain")
    assert desc.description and desc.floating_point_range
    with pytest.raises(Exception, match="integer multiple"):
        suite.add(WinchSim, parameter_overrides=[Parameter("inner_period", value=0.001),
                                                 Parameter("outer_period", value=0.0025)])
    certifier = suite.add(Certifier, cli_args=["--ros-args", "--params-file",
                                               str(repo_root / "params/nodes/certifier.yaml")])
    assert certifier.get_parameter("diagnostics_period").value > 0


def test_params_files_and_launch_installed(repo_root: Path, install_dir: Path) -> None:
    share = install_dir / "cdpr_monitor" / "share" / "cdpr_monitor"
    launch = share / "launch" / "cdpr_monitor.launch.py"
    assert launch.is_file()
    compile(launch.read_text(), str(launch), "exec")
    for name in ("winch_sim", "certifier", "recorder", "joint_input"):
        assert (share / "params" / "nodes" / f"{name}.yaml").is_file()
        import yaml

        data = yaml.safe_load((repo_root / "params" / "nodes" / f"{name}.yaml").read_text())
        assert "ros__parameters" in data[f"/**/{name}"]


@pytest.mark.parametrize("exe", ["winch_sim", "certifier", "recorder", "joint_input", "bringup", "trajectory_checker"])
def test_help(exe: str, venv_dir: Path) -> None:
    out = subprocess.run([str(venv_dir / "bin" / "cdpr-run"), exe, "--help"], capture_output=True, text=True,
                         timeout=120, env=dict(os.environ))
    assert out.returncode == 0, out.stderr
    assert "usage" in out.stdout.lower() and exe in out.stdout
    assert Status.GAP == CableState.GAP


def test_quasi_static_end_and_reacquisition_published(suite: Suite) -> None:
    """A report with a QUASI_STATIC_END change and one with a REACQUIRED change: both are
    published on configuration_change with their cause, the first with an ERROR
    QUASI_STATIC_LOST alarm naming the cables of the configuration it ended."""
    from cdpr_monitor.tracker import Cause, SegmentReport, Successor
    from cdpr_monitor.tracker import ConfigurationChange as Change

    listener = suite.add(Listener)
    certifier = suite.add(Certifier)
    suite.start()
    wait_for(lambda: certifier.change_pub.get_subscription_count() >= 1, 60.0, "matching")
    c6 = (0, 2, 3, 4, 5, 7)
    end = Change(0.2408, 0.2409, c6, (), Cause.QUASI_STATIC_END, 1, True, "no quasi-static successor near the pose",
                 Successor.NO_QUASI_STATIC)
    certifier._publish_report(SegmentReport(240, 0.240, 0.241, Status.UNCERTAIN, None, None, (end,), 3, end.reason))
    acq = Change(0.242, 0.242, (), (0, 3, 4, 5, 6, 7), Cause.REACQUIRED, -1, True, "re-acquired", Successor.UNIQUE)
    certifier._publish_report(SegmentReport(242, 0.242, 0.243, Status.UNCERTAIN, None, None, (acq,), 1, ""))
    wait_for(lambda: len(listener.changes) >= 2, 60.0, "the two changes")
    assert [c.cause for c in listener.changes] == [ConfigurationChange.QUASI_STATIC_END, ConfigurationChange.REACQUIRED]
    assert listener.changes[0].certified and listener.changes[0].configuration_after == ""
    assert listener.changes[1].configuration_after == "145678" and list(listener.changes[1].taut_before) == []
    wait_for(lambda: any(a.kind == SlackAlarm.QUASI_STATIC_LOST for a in listener.alarms), 60.0, "the alarm")
    alarm = next(a for a in listener.alarms if a.kind == SlackAlarm.QUASI_STATIC_LOST)
    assert alarm.severity == SlackAlarm.ERROR and list(alarm.cables) == [1, 3, 4, 5, 6, 8]
    assert "leaves the quasi-static regime" in alarm.message


def test_real_time_winch_subscribes_to_acknowledgements_only_near_the_end(suite: Suite) -> None:
    """rate > 0 without a window: no cable_state subscription (a 1 kHz one costs winch_sim a
    fifth of its CPU) until ACK_LEAD s of wall before the end; then, TRANSIENT_LOCAL (what the
    certifier offers), every segment acknowledged; the pacer thread published each segment no
    earlier than due."""
    from cdpr_monitor.nodes import winch_sim

    certifier = suite.add(Certifier)
    sim = suite.add(WinchSim, parameter_overrides=[
        Parameter("duration", value=4.0), Parameter("rate", value=1.0), Parameter("max_in_flight", value=0),
        Parameter("start_delay", value=0.2), Parameter("wait_for_recorder", value=False),
    ])
    assert sim.ack_sub is None
    suite.start()
    wait_for(lambda: sim.started_at is not None, 120.0, "the start")
    early = []
    while sim.published < 0.5 * sim.total:  # the first 2 s of 4 s: at least 2 s of wall before the end
        early.append(sim.ack_sub is None)
        time.sleep(0.05)
    assert early and all(early), "cable_state subscribed before the last second"
    wait_for(lambda: sim.all_acknowledged and certifier.idle, 120.0, "every segment acknowledged")
    assert sim.ack_sub is not None
    assert sim.ack_sub.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert sim.acked == sim.total - 1
    assert sim.wall_elapsed >= sim.controller.segment_start(sim.total - 1)  # not ahead of the schedule
    assert winch_sim.ACK_LEAD < 1.5


def test_a_live_window_subscribes_to_acknowledgements_at_once(suite: Suite) -> None:
    """A window set live (max_in_flight > 0) needs the acknowledgements from then on: the
    subscription is made in the parameter change, and the run ends acknowledged."""
    certifier = suite.add(Certifier)
    sim = suite.add(WinchSim, parameter_overrides=[
        Parameter("duration", value=3.0), Parameter("rate", value=1.0), Parameter("max_in_flight", value=0),
        Parameter("start_delay", value=0.2), Parameter("wait_for_recorder", value=False),
    ])
    suite.start()
    wait_for(lambda: sim.published > 100, 120.0, "the first segments")
    assert sim.ack_sub is None
    assert sim.set_parameters([Parameter("max_in_flight", value=50)])[0].successful
    assert sim.ack_sub is not None
    wait_for(lambda: sim.all_acknowledged and certifier.idle, 120.0, "every segment acknowledged")
