"""The standard ROS 2 input path end to end: winch_sim (output standard: JointState with encoder
positions, Float64MultiArray commands) -> joint_input -> certifier -> recorder, each a process of
its own as a user starts them; and joint_input's handling of bad input (in one process).

The truth is the library's run of the paper case (the controller's exact segments and the
tracker's certified changes), never the nodes' own output.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from cdpr_monitor import joint_input as ji
from cdpr_monitor import params, runner
from cdpr_monitor.certify import Status
from cdpr_monitor.nodes import common

pytestmark = pytest.mark.ros

N = 100  # segments (0.1 s simulated: both configuration changes of the paper case's start)


class Library:
    """The paper case's first N exact segments and what the library certifies of them."""

    def __init__(self) -> None:
        setup = runner.build(params.load_case(None))
        self.segments, self.events, self.labels = [], [], []
        for seg in setup.controller.segments(N * setup.controller.inner_period):
            rep = setup.tracker.process(seg)
            self.segments.append(seg)
            self.events.extend(rep.events)
            # the configuration over the whole segment ('' where it changes inside it)
            self.labels.append("" if rep.events else params.configuration_label(rep.taut))
        assert len(self.events) == 2 and all(e.certified for e in self.events)


@pytest.fixture(scope="module")
def library() -> Library:
    """The truth (exact segments, certified changes) of the runs below."""
    return Library()


def _run_suite(tmp_path: Path, venv_dir: Path, joint_args: list[str], sim_args: list[str]) -> dict[str, list]:
    from helpers.procs import Proc, stop_in_order
    from helpers.procs import bag_checks as _bag_checks

    bag = tmp_path / "bag"
    procs = {
        "certifier": Proc(venv_dir, tmp_path / "certifier.log", "certifier"),
        "recorder": Proc(venv_dir, tmp_path / "recorder.log", "recorder", "-o", str(bag)),
        "joint_input": Proc(venv_dir, tmp_path / "joint_input.log", "joint_input", "--ros-args", *joint_args),
    }
    try:  # the winch starts while the others are still starting: it waits for them (their ready announcements)
        sim = procs["winch_sim"] = Proc(
            venv_dir, tmp_path / "winch_sim.log", "winch_sim", "--exit-when-done", "--ros-args",
            "-p", "output:=standard", "-p", f"duration:={N / 1000}", "-p", "wait_for_recorder:=true", *sim_args)
        assert sim.wait(240.0) == 0, sim.text()
        stop_in_order(procs, ("joint_input", "certifier", "recorder"))
    finally:
        for p in procs.values():
            p.kill()
    for p in procs.values():
        assert "Traceback" not in p.text(), p.text()
    assert "joint_input /joint_input is ready" in procs["winch_sim"].text()
    by_topic = _bag_checks(bag)
    # every input and every segment accounted for, in the bag
    assert len(by_topic["/joint_states"]) == N + 1  # the end sample completes the last segment
    assert len(by_topic["/velocity_controller/commands"]) == N // 10  # one per outer-loop update
    assert [m.sequence for m in by_topic["/winch_state"]] == list(range(N))
    assert [m.sequence for m in by_topic["/cable_state"]] == list(range(N))
    return by_topic


@pytest.mark.slow
@pytest.mark.parametrize("rate", [0.0, 1.0], ids=["flow", "realtime"])
def test_exact_inputs_give_the_library_run(tmp_path: Path, venv_dir: Path, library: Library, rate: float) -> None:
    """Unquantised encoders, bounds off (exact pass-through): every segment is the controller's,
    bit for bit (a power-of-two drum radius converts exactly; each command is attributed to
    the segment it drove), and the certificates are the library's; with flow control and in
    real time (1 kHz, the segments published as they are due)."""
    segs, events = library.segments, library.events
    by_topic = _run_suite(tmp_path, venv_dir, ["-p", "bounds:=false", "-p", "counts_per_revolution:=[0.0]"],
                          ["-p", "counts_per_revolution:=[0.0]", "-p", f"rate:={rate}",
                           "-p", f"max_in_flight:={8 if rate == 0 else 0}"])
    for m, seg in zip(by_topic["/winch_state"], segs, strict=True):
        assert np.array_equal(np.asarray(m.length), seg.length), m.sequence
        assert np.array_equal(np.asarray(m.actuator_velocity), seg.velocity), m.sequence
        assert np.array_equal(np.asarray(m.commanded_velocity), seg.commanded), m.sequence
        assert abs(m.segment_start - seg.start) < 1e-15 and m.actuator_time_constant == seg.time_constant
        assert len(m.length_error) == 0 and m.actuator_time_constant_max == 0.0
        assert m.outer_update == (m.sequence % 10 == 0)
    assert all(m.status == Status.FEASIBLE for m in by_topic["/cable_state"])
    changes = by_topic["/configuration_change"]
    assert len(changes) == len(events) == 2
    for c, e in zip(changes, events, strict=True):
        assert c.certified and (c.t_lower, c.t_upper) == (e.t_lower, e.t_upper)


def _bounded_case(by_topic: dict[str, list], library: Library, fine: bool) -> None:
    """Nothing wrong is claimed: no GAP (every bounded segment was taken), every certified
    configuration is the truth's, every certified change brackets the same change of the truth
    (both enclosures hold the true event time); with a fine encoder the run is certified but for
    a few segments at the changes and ends in the truth's configuration."""
    states = by_topic["/cable_state"]
    honest = {Status.FEASIBLE, Status.NEAR_TAUT, Status.UNCERTAIN, Status.OVERCONSTRAINED, Status.FAILED}
    assert {m.status for m in states} <= honest, [(m.sequence, m.status, m.reason) for m in states
                                                  if m.status not in honest][:5]
    for m in by_topic["/winch_state"]:
        assert len(m.length_error) == 8 and min(m.length_error) > 0.0
        assert (m.actuator_time_constant_min, m.actuator_time_constant_max) == (0.0045, 0.0055)
    for m in states:
        whole = (m.bounds_t_start, m.bounds_t_end) == (m.t_start, m.t_end)
        if m.status == Status.FEASIBLE and whole and library.labels[m.sequence]:
            assert m.configuration == library.labels[m.sequence], (m.sequence, m.configuration)
    changes = by_topic.get("/configuration_change", [])
    certified = [c for c in changes if c.certified and c.cause != c.REACQUIRED]
    for c in certified:
        truth = [e for e in library.events if c.t_lower <= e.t_upper and e.t_lower <= c.t_upper]
        assert len(truth) == 1, (c.t_lower, c.t_upper, c.configuration_after)
        assert c.configuration_after == params.configuration_label(truth[0].after)
    for e in library.events:  # no change of the truth is missed silently
        m = states[int(e.t_lower * 1000)]
        assert m.t_start <= e.t_lower <= m.t_end
        seen = [c for c in changes if c.t_lower <= m.t_end and m.t_start <= c.t_upper]
        assert seen or m.status != Status.FEASIBLE, (m.sequence, m.status)
    if fine:  # certified but for a few segments at the pair of changes, and the truth's configuration after
        assert sum(m.status == Status.FEASIBLE for m in states) >= N - 5
        assert states[-1].status == Status.FEASIBLE and states[-1].configuration == library.labels[-1] == "125678"


@pytest.mark.slow
@pytest.mark.parametrize("cpr", [2.0**24, 4096.0], ids=["24bit", "12bit"])
def test_quantised_encoders_bounded_segments(tmp_path: Path, venv_dir: Path, library: Library, cpr: float) -> None:
    """Quantised encoders and a 10 % time-constant range: bounded segments. A 24-bit encoder
    (23 nm of cable per count) certifies the run but for the paper case's pair of changes 80 us
    apart (found, not certified: the certificates under bounds decide whether they are) and
    ends in the truth's configuration; a 12-bit one (96 um per count) leaves it UNCERTAIN,
    never wrong."""
    by_topic = _run_suite(tmp_path, venv_dir, [
        "-p", f"counts_per_revolution:=[{cpr}]", "-p", "time_constant_min:=0.0045",
        "-p", "time_constant_max:=0.0055"], ["-p", f"counts_per_revolution:=[{cpr}]"])
    _bounded_case(by_topic, library, fine=cpr > 2**20)
    if cpr < 2**16:
        assert sum(m.status == Status.UNCERTAIN for m in by_topic["/cable_state"]) > N // 2


# --------------------------------------------------------------------------- bad input, one process


def test_bad_input_is_reported_and_the_node_keeps_running(suite, library: Library) -> None:
    """A missing joint, a NaN position, a repeated stamp and a command of the wrong size: each is
    logged and counted by joint_input, the segments that need the bad sample are missing for
    the certifier (GAP states), and everything else is certified."""
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    from cdpr_monitor.nodes.certifier import Certifier
    from cdpr_monitor.nodes.joint_input import JointInput
    from helpers.ros import Listener
    from helpers.waiting import settle, wait_for

    segs = library.segments
    cert = suite.add(Certifier)
    node = suite.add(JointInput, parameter_overrides=[Parameter("bounds", value=False),
                                                      Parameter("counts_per_revolution", value=[0.0])])
    listener = suite.add(Listener)
    src = suite.add(Node, node_name="fake_robot")
    qos = common.stream_qos()
    js_pub = src.create_publisher(JointState, common.TOPIC_JOINT_STATES, qos)
    cmd_pub = src.create_publisher(Float64MultiArray, common.TOPIC_COMMANDS, qos)
    suite.start()
    wait_for(lambda: node.started, 60.0, "joint_input to start (a ready certifier)")
    # every path matched both ways (not a fixed wait): fake robot -> joint_input -> certifier -> listener
    wait_for(lambda: js_pub.get_subscription_count() >= 1 and cmd_pub.get_subscription_count() >= 1
             and node.joint_sub.get_publisher_count() >= 1 and node.command_sub.get_publisher_count() >= 1
             and node.winch_pub.get_subscription_count() >= 1
             and all(sub.get_publisher_count() >= 1 for sub in listener.subscriptions)
             and cert.state_pub.get_subscription_count() >= 1, 120.0, "matched topics")
    settings = node.settings
    n = 60
    for k, seg in enumerate(segs[:n + 1]):
        enc = ji.encode(settings, seg.length, seg.velocity, seg.commanded)
        if k % 10 == 0:
            cmd_pub.publish(Float64MultiArray(data=enc.command.tolist()))
        if k == 35:
            cmd_pub.publish(Float64MultiArray(data=[0.0] * 3))  # refused: the previous one stays
        names, pos = list(settings.joints), enc.position.tolist()
        if k == 20:
            names, pos = names[1:], pos[1:]  # winch_1 missing
        if k == 40:
            pos[4] = math.nan
        msg = JointState(name=names, position=pos, velocity=enc.velocity.tolist()[:len(names)])
        msg.header.stamp = common.stamp(seg.start)
        js_pub.publish(msg)
        if k == 30:
            js_pub.publish(msg)  # the same sample again (a repeated stamp): ignored
        time.sleep(0.003)  # the scenario, not a wait: a sample stream at about the paper's 1 kHz, a little slower
    wait_for(lambda: {m.sequence for m in listener.states} >= set(range(n)), 120.0, "a cable state for every segment")
    settle(lambda: len(listener.states), quiet=1.0, timeout=60.0, what="cable states")
    assert node.faults == {ji.SAMPLE: 2, ji.STAMP: 1, ji.COMMAND: 1}
    assert node.segments_published == n - 4  # 19, 20, 39, 40 need a refused sample
    states = {m.sequence: m for m in listener.states}
    assert sorted(states) == list(range(n))  # the missing ones as GAP states
    gaps = sorted(k for k, m in states.items() if m.status == Status.GAP)
    assert gaps == [19, 20, 39, 40], [(k, states[k].reason) for k in gaps]
    for k, m in states.items():  # 21 and 41 re-acquire the configuration (a REACQUIRED change)
        if k not in gaps:
            assert m.status == Status.FEASIBLE, (k, m.status, m.reason)
    assert any(a.kind == a.DATA_FAULT and "19..20" in a.message for a in listener.alarms), \
        [a.message for a in listener.alarms]
    diag = node.diagnostics().status[0]
    values = {kv.key: kv.value for kv in diag.values}
    assert values["faults_sample"] == "2" and values["faults_command"] == "1" and values["faults_stamp"] == "1"
    assert "sample 40 refused: position of winch_5 not finite" in node.last_fault
    assert cert.received == n - 4


def test_bringup_output_standard(venv_dir: Path) -> None:
    """bringup runs joint_input in its process with --output standard and accounts for it."""
    import subprocess

    out = subprocess.run([str(venv_dir / "bin" / "cdpr-run"), "bringup", "--output", "standard", "--no-record",
                          "--no-table", "--duration", "0.05", "--ros-args", "-p", "bounds:=false",
                          "-p", "counts_per_revolution:=[0.0]"],
                         capture_output=True, text=True, timeout=300, env=dict(os.environ))
    assert out.returncode == 0, out.stdout + out.stderr
    assert "50 segments published, 50 certified" in out.stdout, out.stdout
    assert "50 of 50 accounted for" in out.stdout, out.stdout
    assert "joint_input: 51 JointStates, 5 commands received, 50 segments published; faults: none" in out.stdout


def test_waits_for_a_ready_certifier_then_says_ready(rclpy_context: object) -> None:
    """Samples before a certifier is ready are dropped and counted (the certifier would miss
    them); then joint_input starts at the next sample and says ready (role joint_input) with
    its matched publisher counts, which winch_sim with output standard waits for."""
    from diagnostic_msgs.msg import DiagnosticStatus
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from sensor_msgs.msg import JointState

    from cdpr_monitor.nodes.joint_input import JointInput
    from helpers.procs import FakeNode
    from helpers.waiting import wait_for

    node = JointInput(context=rclpy_context)
    probe = Node("probe", context=rclpy_context)  # type: ignore[arg-type]
    ready: list[DiagnosticStatus] = []
    probe.create_subscription(DiagnosticStatus, common.TOPIC_READY, ready.append, common.ready_qos())
    pub = probe.create_publisher(JointState, common.TOPIC_JOINT_STATES, common.stream_qos())
    executor = SingleThreadedExecutor(context=rclpy_context)  # type: ignore[arg-type]
    executor.add_node(node)
    executor.add_node(probe)
    fake = None

    def spin_until(cond: Callable[[], object], what: str) -> None:
        def step() -> bool:
            executor.spin_once(timeout_sec=0.02)
            return bool(cond())
        wait_for(step, 60.0, what)

    try:
        spin_until(lambda: node.joint_sub.get_publisher_count() > 0, "the probe's publisher matched")
        pub.publish(JointState(name=["winch_1"], position=[0.0]))
        spin_until(lambda: node.samples_before_start == 1, "the sample dropped before the start")
        diag = node.diagnostics().status[0]
        assert diag.level == DiagnosticStatus.WARN and "1 ready certifier(s) (have 0)" in diag.message
        assert not node.started and not [m for m in ready if m.name == "/joint_input"]
        fake = FakeNode(rclpy_context, "fake_certifier", common.ROLE_CERTIFIER, {"winch_state": 1}, False)
        spin_until(lambda: node.started, "the start")
        spin_until(lambda: any(m.name == "/joint_input" for m in ready), "joint_input's ready message")
        values = {kv.key: kv.value for kv in next(m for m in ready if m.name == "/joint_input").values}
        assert values["role"] == common.ROLE_JOINT_INPUT and int(values["joint_states_publishers"]) >= 1
        assert values["commands_publishers"] == "0"  # nobody publishes commands here
        assert node.converter.samples == 0  # the dropped sample is not sample 0
    finally:
        if fake is not None:
            fake.node.destroy_node()
        probe.destroy_node()
        node.destroy_node()
