"""winch_sim following a planner (``trajectory_source topic``), as users run it: ``cdpr-run
winch_sim`` and ``cdpr-run certifier`` each in its own process, a planner node here that
publishes ``trajectory_msgs/MultiDOFJointTrajectory`` TRANSIENT_LOCAL on ``planned_trajectory``
and reads the replies on ``plan_status``.

Nothing depends on how fast a process starts or is discovered: the planner waits for each
reply before the next plan, and the plans of the certified run are all given before the
certifier is started (winch_sim starts its run only once a certifier is ready), so every
stated start time is in the simulation's future when winch_sim reads it.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from test_plan_msgs import _msg, _point
from trajectory_msgs.msg import MultiDOFJointTrajectory

from cdpr_monitor.kinematics import quaternion_from_rotation
from cdpr_monitor.nodes import common
from cdpr_monitor.nodes.plan_follower import TOPIC_PLAN, TOPIC_PLAN_STATUS, plan_qos
from cdpr_monitor.nodes.plan_msgs import trajectory_from_msg
from cdpr_msgs.msg import CableState
from helpers.ros import Listener, Suite
from helpers.waiting import wait_for

pytestmark = pytest.mark.ros

HOME = (1.0, 0.0, 2.0)  # the paper case's start pose (the circle's start): held until the first plan
OK, WARN, ERROR = 0, 1, 2  # DiagnosticStatus levels (the message constants are bytes)
TIMEOUT = 240.0  # s: bounds a failure only (a loaded machine starts processes slowly)
REPO = Path(__file__).resolve().parents[2]


class Planner(Node):
    """Publishes plans (RELIABLE, TRANSIENT_LOCAL, depth 1: a planner's latch) and keeps the
    replies on plan_status, winch_sim's /diagnostics statuses and the last /clock."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("test_planner", **kwargs)
        self.pub = self.create_publisher(MultiDOFJointTrajectory, TOPIC_PLAN, plan_qos())
        self.statuses: list[DiagnosticStatus] = []
        self.diagnostics: list[DiagnosticStatus] = []
        self.clock = -1.0
        self.create_subscription(DiagnosticStatus, TOPIC_PLAN_STATUS, self.statuses.append, common.latched_qos(100))
        self.create_subscription(DiagnosticArray, common.TOPIC_DIAGNOSTICS, self._on_diagnostics, common.stream_qos())
        self.create_subscription(Clock, common.TOPIC_CLOCK, self._on_clock, common.stream_qos())

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        self.diagnostics += [s for s in msg.status if s.name.endswith("winch_sim: plans")]

    def _on_clock(self, msg: Clock) -> None:
        self.clock = common.seconds(msg.clock)

    def values(self, status: DiagnosticStatus) -> dict[str, str]:
        return {kv.key: kv.value for kv in status.values}

    def events(self, event: str) -> list[DiagnosticStatus]:
        return [s for s in self.statuses if self.values(s)["event"] == event]

    def send(self, msg: MultiDOFJointTrajectory) -> DiagnosticStatus:
        """Publish a plan and return winch_sim's reply to it (accepted or refused)."""
        n = int(self.values(self.statuses[-1])["plans_received"]) + 1 if self.statuses else 1
        self.pub.publish(msg)

        def reply() -> DiagnosticStatus | None:
            return next((s for s in self.statuses if self.values(s).get("plan") == str(n)
                         and self.values(s)["event"] in ("accepted", "refused")), None)

        wait_for(lambda: reply() is not None, TIMEOUT, f"winch_sim's reply to plan {n}")
        out = reply()
        assert out is not None
        return out


def _level(status: DiagnosticStatus) -> int:
    return int.from_bytes(status.level, "little") if isinstance(status.level, bytes) else int(status.level)


def _quaternion(rotation: np.ndarray) -> tuple[float, float, float, float]:
    return tuple(float(v) for v in quaternion_from_rotation(rotation))  # type: ignore[return-value]


def _stamped(msg: MultiDOFJointTrajectory, t: float) -> MultiDOFJointTrajectory:
    msg.header.stamp = common.stamp(t)
    return msg


def _start_winch(venv_dir: Path, tmp_path: Path, *params: str) -> Any:
    from helpers.procs import Proc

    args = ["--ros-args", "-p", "trajectory_source:=topic", "-p", "wait_for_recorder:=false"]
    for p in params:
        args += ["-p", p]
    return Proc(venv_dir, tmp_path / "winch_sim.log", "winch_sim", *args)


@pytest.mark.slow
def test_a_plan_replaced_at_a_stated_time_is_followed_and_certified(suite: Suite, tmp_path: Path,
                                                                    venv_dir: Path) -> None:
    """Plan 1 (stamp 0: from the start) moves 5 cm along y and turns 0.02 rad about z; plan 2,
    stamped 0.3 s, continues plan 1's desired pose there and rises 5 cm; plan 3, stamped 0.6 s,
    jumps 2 cm and is refused.  The certifier, started once the three replies are in,
    certifies every segment of the 1 s run (no GAP, no FAILED), and the platform ends where
    plan 2 ends, not where plan 1 or plan 3 would have taken it."""
    from helpers.procs import Proc

    planner = suite.add(Planner)
    listener = suite.add(Listener)
    suite.start()
    sim = _start_winch(venv_dir, tmp_path, "duration:=1.0")
    cert = None
    try:
        wait_for(lambda: bool(planner.events("holding")), TIMEOUT, "winch_sim holding")
        assert "holding (1, 0, 2) m, quaternion (0, 0, 0, 1)" in planner.statuses[0].message
        yaw = (0.0, 0.0, float(np.sin(0.01)), float(np.cos(0.01)))  # 0.02 rad about z
        plan1 = _msg([_point(0.0, HOME), _point(0.6, (1.0, 0.05, 2.0), yaw)])
        reply = planner.send(plan1)
        assert reply.message.startswith("plan 1 accepted: 2 points, from 0 s to 0.6 s (simulated), takes over "
                                        "from hold with a jump of 0 m and 0 rad"), reply.message
        assert _level(reply) == OK

        p, r = trajectory_from_msg(plan1).pose(0.3)
        plan2 = _stamped(_msg([_point(0.0, tuple(p), _quaternion(r)),  # type: ignore[arg-type]
                               _point(0.5, (1.0, 0.05, 2.05), yaw)]), 0.3)
        reply = planner.send(plan2)
        assert reply.message.startswith("plan 2 accepted: 2 points, from 0.3 s to 0.8 s (simulated), takes over "
                                        "from plan 1"), reply.message
        assert float(planner.values(reply)["position_jump_m"]) < 1e-9

        q, rq = trajectory_from_msg(plan2).pose(0.3)  # plan 2's desired pose at 0.6 s
        jumped = (float(q[0]), float(q[1]) + 0.02, float(q[2]))
        plan3 = _stamped(_msg([_point(0.0, jumped, _quaternion(rq)), _point(0.3, (1.0, 0.1, 2.05), yaw)]), 0.6)
        reply = planner.send(plan3)
        assert _level(reply) == ERROR
        assert reply.message.startswith("plan 3 refused: its first pose jumps 0.02 m and 0 rad from the desired "
                                        "pose of plan 2 at its start 0.6 s (tolerances 0.001 m, 0.01 rad); "
                                        "plan 1 continues, then plan 2 from 0.3 s"), reply.message

        cert = Proc(venv_dir, tmp_path / "certifier.log", "certifier")
        assert sim.wait(TIMEOUT) == 0, sim.text()  # exit_when_done: every segment acknowledged
        wait_for(lambda: len(listener.states) >= 1000, TIMEOUT, "1000 CableStates")
        os.killpg(os.getpgid(cert.pid), signal.SIGINT)
        assert cert.wait(30.0) == 0, cert.text()
    finally:
        for p_ in (sim, cert):
            if p_ is not None:
                p_.kill()
    assert "Traceback" not in sim.text() + (cert.text() if cert else "")
    states = listener.states
    _states_ok(states, 1000)
    # the plans in force as the simulation passed them
    started = [(planner.values(s)["plan"], float(planner.values(s)["start_s"])) for s in planner.events("started")]
    assert started == [("1", 0.0), ("2", 0.3)]
    assert [planner.values(s)["plan"] for s in planner.events("ended")] == ["2"]
    # where the platform ends: plan 2's last pose (within the certified box and 1 mm of tracking), 5 cm from
    # plan 1's and plan 3's
    last = states[-1]
    mid = np.array([last.pose.position.x, last.pose.position.y, last.pose.position.z])
    half = np.array([last.position_half_width.x, last.position_half_width.y, last.position_half_width.z])
    assert np.all(np.abs(mid - np.array([1.0, 0.05, 2.05])) <= half + 1e-3), (mid, half)
    assert np.linalg.norm(mid - np.array([1.0, 0.05, 2.0])) > 0.04
    assert np.linalg.norm(mid - np.array([1.0, 0.1, 2.05])) > 0.04
    # the replies also went to /diagnostics
    wait_for(lambda: any("plan 3 refused" in s.message for s in planner.diagnostics), 30.0, "/diagnostics")


@pytest.mark.slow
def test_hostile_plans_are_refused_and_winch_sim_keeps_running(suite: Suite, tmp_path: Path, venv_dir: Path) -> None:
    """In a run without a set end (duration 0) at real time, every hostile plan gets a refusal
    naming what is wrong (plan_status ERROR, /diagnostics, an ERROR log line) and changes
    nothing; a good plan after them, stamped zero, starts at the next outer-loop update; Ctrl-C
    then stops winch_sim with exit code 0."""
    planner = suite.add(Planner)
    suite.start()
    sim = _start_winch(venv_dir, tmp_path, "duration:=0", "wait_for_certifiers:=0", "rate:=1.0",
                       "max_in_flight:=0")
    try:
        wait_for(lambda: bool(planner.events("holding")) and planner.clock > 0.05, TIMEOUT, "winch_sim running")

        def good(**kw: Any) -> MultiDOFJointTrajectory:
            return _msg([_point(0.0, HOME), _point(1.0, (1.0, 0.02, 2.0))], **kw)

        hostile: list[tuple[MultiDOFJointTrajectory, str]] = [
            (_msg([]), "points: 0 given, at least 2 needed"),
            (good(joint="base"), "joint_names ['base']: expected the one joint 'platform'"),
            (_msg([_point(0.0, HOME), _point(1.0, (1.0, float("nan"), 2.0))]),
             "points[1].transforms[0].translation (1, nan, 2) is not finite"),
            (_msg([_point(0.0, HOME, (0.0, 0.0, 0.1, 1.0)), _point(1.0, HOME)]),
             "points[0].transforms[0].rotation (0, 0, 0.1, 1) is not of unit norm"),
            (_msg([_point(0.5, HOME), _point(0.5, HOME)]), "points[1].time_from_start 0.5 s is not after"),
            (_stamped(good(), 1e-9), "in the past of the simulation"),
            (_msg([_point(0.0, (1.0, 0.0, 2.5)), _point(1.0, HOME)]), "its first pose jumps 0.5 m"),
            (_msg([_point(0.0, HOME), _point(0.05, (1.0, 0.0, 3.0))]), "above the robot's max_cable_speed 10 m/s"),
            (_msg([_point(0.0, HOME), _point(100.0, (1.0, 0.0, 200.0))]),
             "is outside the robot's cable_length_range"),
        ]
        two = good()
        two.joint_names = ["platform", "gripper"]
        hostile.append((two, "joint_names ['platform', 'gripper']"))
        framed = good()
        framed.header.frame_id = "map"
        hostile.append((framed, "header.frame_id 'map': expected 'world'"))
        for i, (msg, why) in enumerate(hostile, 1):
            reply = planner.send(msg)
            assert _level(reply) == ERROR, reply.message
            assert reply.message.startswith(f"plan {i} refused: ") and why in reply.message, (why, reply.message)
            assert reply.message.endswith("; hold continues"), reply.message
            assert why in planner.values(reply)["reason"]
        assert sim.p.poll() is None, sim.text()
        # the VOLATILE publisher lives on a node of its own that no executor spins: destroying a
        # publisher of a node being spun in another thread can pull its QoS event handler out
        # of the wait set mid-wait (InvalidHandle in the spin thread, and no reply heard again:
        # the CI failure of 9602f85)
        stranger = rclpy.create_node("test_volatile_planner", context=suite.context)
        stranger.create_publisher(MultiDOFJointTrajectory, TOPIC_PLAN, common.stream_qos(1))
        sim.wait_for_text("offers QoS incompatible with RELIABLE, TRANSIENT_LOCAL", TIMEOUT)
        stranger.destroy_node()
        reply = planner.send(good())
        assert _level(reply) == OK, reply.message
        values = planner.values(reply)
        start = float(values["start_s"])
        assert start >= float(values["simulated_time_s"]) and round(start / 0.01, 6) % 1 == 0  # an outer update
        wait_for(lambda: bool(planner.events("started")), TIMEOUT, "the good plan started")
        assert planner.values(planner.events("started")[0])["plan"] == str(len(hostile) + 1)
        wait_for(lambda: sum(_level(s) == ERROR for s in planner.diagnostics) >= len(hostile),
                 30.0, "the refusals on /diagnostics")
        os.killpg(os.getpgid(sim.pid), signal.SIGINT)
        assert sim.wait(30.0) == 0, sim.text()
    finally:
        sim.kill()
    text = sim.text()
    assert "Traceback" not in text, text
    assert text.count("[ERROR]") == len(hostile), text


def _docs_planner() -> str:
    """The Python block of docs/nodes.md under "Plans from a planner"."""
    section = (REPO / "docs" / "nodes.md").read_text().split("### Plans from a planner", 1)[1]
    m = re.search(r"```python\n(.*?)```", section, re.S)
    assert m is not None, "no python block under 'Plans from a planner' in docs/nodes.md"
    return m.group(1)


def _states_ok(states: list[CableState], n: int) -> None:
    assert [s.sequence for s in states] == list(range(n))
    bad = [(s.sequence, s.status, s.reason) for s in states
           if s.status not in (CableState.FEASIBLE, CableState.NEAR_TAUT)]
    assert bad == []


@pytest.mark.slow
def test_the_docs_planner_is_followed_and_certified(suite: Suite, tmp_path: Path, venv_dir: Path) -> None:
    """docs/nodes.md's planner, verbatim, in its own process beside winch_sim: its plan (stamp
    zero, read before the run starts) is accepted, started at 0 s and ended at 0.8 s; the
    certifier certifies every segment (FEASIBLE or NEAR_TAUT at rest) and the platform ends 5 cm
    along y; Ctrl-C stops the planner with exit code 0."""
    from helpers.procs import Proc

    listener = suite.add(Listener)
    suite.start()
    script = tmp_path / "planner.py"
    script.write_text(_docs_planner())
    log = tmp_path / "planner.log"
    sim = _start_winch(venv_dir, tmp_path, "duration:=1.0")
    cert = None
    with open(log, "w") as out:
        planner = subprocess.Popen([sys.executable, str(script)], stdout=out, stderr=subprocess.STDOUT,
                                   env=dict(os.environ))
        try:
            wait_for(lambda: "plan 1 accepted" in log.read_text(), TIMEOUT, "the plan accepted")
            cert = Proc(venv_dir, tmp_path / "certifier.log", "certifier")
            assert sim.wait(TIMEOUT) == 0, sim.text()
            wait_for(lambda: "plan 1 ended" in log.read_text(), TIMEOUT, "the planner told the plan ended")
            wait_for(lambda: len(listener.states) >= 1000, TIMEOUT, "1000 CableStates")
            planner.send_signal(signal.SIGINT)
            assert planner.wait(30.0) == 0, log.read_text()
            os.killpg(os.getpgid(cert.pid), signal.SIGINT)
            assert cert.wait(30.0) == 0, cert.text()
        finally:
            if planner.poll() is None:
                planner.kill()
                planner.wait()
            for p_ in (sim, cert):
                if p_ is not None:
                    p_.kill()
    text = log.read_text()
    assert "plan 1 accepted: 2 points, from 0 s to 0.8 s (simulated), takes over from hold with a jump of 0 m" in text
    assert "plan 1 started at 0 s (simulated)" in text and "plan 1 ended at 0.8 s (simulated)" in text, text
    assert "Traceback" not in text + sim.text()
    _states_ok(listener.states, 1000)
    last = listener.states[-1]
    mid = np.array([last.pose.position.x, last.pose.position.y, last.pose.position.z])
    half = np.array([last.position_half_width.x, last.position_half_width.y, last.position_half_width.z])
    assert np.all(np.abs(mid - np.array([1.0, 0.05, 2.0])) <= half + 1e-3), (mid, half)
