"""The CheckTrajectory action (issue 21 item 4): trajectory_checker in its own process.

Goal -> feedback -> result equal to the offline forecast (cdpr_monitor.forecast, the same as
``cdpr-monitor check --json``) for a trajectory file and for a MultiDOFJointTrajectory message;
cancel stops a long forecast (result CANCELLED with what was checked); a bad plan is refused
with its reason and the node keeps serving.  Every wait is for a condition (server discovered,
goal accepted, result arrived), with timeouts that only bound a failure.
"""

from __future__ import annotations

import math
import threading
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from geometry_msgs.msg import Transform
from rclpy.action import ActionClient
from rclpy.node import Node
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from cdpr_monitor.forecast import AtRest, check_trajectory, load_plan
from cdpr_monitor.kinematics import rotation_from_rpy
from cdpr_monitor.model import Model
from cdpr_monitor.nodes.plan_msgs import trajectory_from_msg
from cdpr_monitor.params import configuration_label, load_case
from cdpr_monitor.tracker import TrackerSettings
from cdpr_msgs.action import CheckTrajectory
from helpers.procs import Proc
from helpers.ros import Suite
from helpers.waiting import wait_for

pytestmark = pytest.mark.ros

PARAMS = Path(__file__).resolve().parents[2] / "params"
TIMEOUT = 120.0  # s: bounds a failure only


def _quaternion(rot: np.ndarray) -> tuple[float, float, float, float]:
    w = math.sqrt(max(0.0, 1.0 + rot[0, 0] + rot[1, 1] + rot[2, 2])) / 2.0
    return ((rot[2, 1] - rot[1, 2]) / (4 * w), (rot[0, 2] - rot[2, 0]) / (4 * w), (rot[1, 0] - rot[0, 1]) / (4 * w), w)


def plan_msg(times, positions, yaws) -> MultiDOFJointTrajectory:
    msg = MultiDOFJointTrajectory()
    msg.joint_names = ["platform"]
    for t, p, yaw in zip(times, positions, yaws):
        pt = MultiDOFJointTrajectoryPoint()
        tr = Transform()
        tr.translation.x, tr.translation.y, tr.translation.z = (float(v) for v in p)
        q = _quaternion(rotation_from_rpy(np.array([0.0, 0.0, yaw])))
        tr.rotation.x, tr.rotation.y, tr.rotation.z, tr.rotation.w = q
        pt.transforms = [tr]
        pt.time_from_start.sec = int(t)
        pt.time_from_start.nanosec = round((t - int(t)) * 1e9)
        msg.points.append(pt)
    return msg


WAYPOINTS = plan_msg([0.0, 0.25, 0.35, 0.6], [[1.0, 0.0, 2.0], [0.8, 0.15, 2.15], [0.8, 0.15, 2.15],
                                              [0.6, 0.3, 2.05]], [0.0, 0.0, 0.0, 0.05])


class _LockedActionClient(ActionClient):
    """rclpy 7's ActionClient registers a request's future only after sending the request; a
    response that another executor thread handles in between is dropped ("Ignoring unexpected
    goal response", the future never done: seen once beside two CPU-bound processes). Sending
    and handling under one lock closes that window (``execute`` awaits nothing: the lock is never
    held across a suspension)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._window = threading.Lock()

    def send_goal_async(self, *args: Any, **kwargs: Any) -> Any:
        with self._window:
            return super().send_goal_async(*args, **kwargs)

    def _cancel_goal_async(self, *args: Any, **kwargs: Any) -> Any:
        with self._window:
            return super()._cancel_goal_async(*args, **kwargs)

    def _get_result_async(self, *args: Any, **kwargs: Any) -> Any:
        with self._window:
            return super()._get_result_async(*args, **kwargs)

    async def execute(self, taken_data: Any) -> None:
        with self._window:
            await super().execute(taken_data)


class Client(Node):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__("test_check_client", **kwargs)
        self.client = _LockedActionClient(self, CheckTrajectory, "check_trajectory")
        self.feedback: list[float] = []

    def on_feedback(self, fb: Any) -> None:
        self.feedback.append(fb.feedback.checked)

    def send(self, goal: CheckTrajectory.Goal) -> Any:
        future = self.client.send_goal_async(goal, feedback_callback=self.on_feedback)
        wait_for(future.done, TIMEOUT, "the goal response")
        return future.result()


def result_of(handle: Any) -> Any:
    future = handle.get_result_async()
    wait_for(future.done, 600.0, "the result")
    return future.result()


@pytest.fixture(scope="module")
def offline():
    case = load_case()
    model = Model.from_params(case.robot)
    settings = TrackerSettings.from_params(case.tracker)

    def run(trajectory, start, duration=None):
        return check_trajectory(model, case.controller, settings, trajectory, start, duration)

    return case, run


@pytest.fixture
def server(venv_dir: Path, tmp_path: Path):
    proc = Proc(venv_dir, tmp_path / "trajectory_checker.log", "trajectory_checker")
    try:
        proc.wait_for_text("serving the CheckTrajectory action", TIMEOUT)
        yield proc
    finally:
        proc.kill()


@pytest.fixture
def client(suite: Suite, server: Proc) -> Client:
    node = suite.add(Client)
    suite.start()
    assert node.client.wait_for_server(timeout_sec=TIMEOUT), server.text()
    return node


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == b


def assert_result_is(result: Any, f: Any) -> None:
    """The action result holds exactly the offline forecast's numbers (cables one-based)."""
    v = f.verdict
    assert result.outcome == int(v.outcome) and result.outcome_name == v.outcome.name
    assert result.reason == v.reason
    assert result.checked == f.checked and result.duration == f.duration and result.segments == f.segments
    assert result.initial_configuration == (configuration_label(f.initial) if f.initial else "")
    assert len(result.changes) == len(f.changes)
    for m, c in zip(result.changes, f.changes):
        e = c.event
        assert (m.t_lower, m.t_upper, m.certified, m.cause) == (e.t_lower, e.t_upper, e.certified, int(e.cause))
        assert list(m.cables_taut) == [x + 1 for x in c.became_taut]
        assert list(m.cables_slack) == [x + 1 for x in c.became_slack]
        assert list(m.taut_after) == [x + 1 for x in e.after]
    assert len(result.short_stretches) == len(f.short_stretches)
    for m, s in zip(result.short_stretches, f.short_stretches):
        assert (m.start_lower, m.start_upper, m.end_lower, m.end_upper, m.certified) == (
            s.start_lower, s.start_upper, s.end_lower, s.end_upper, s.certified)
    assert result.has_quasi_static_end == (f.quasi_static_end is not None)
    for k, e in enumerate(f.cables):
        nan = float("nan")
        assert _same(result.tension_lower[k], nan if e.tension_lower is None else e.tension_lower)
        assert _same(result.slack_margin_lower[k], nan if e.margin_lower is None else e.margin_lower)
        assert _same(result.tension_time_lower[k], nan if e.tension_time is None else e.tension_time[0])
        assert _same(result.slack_margin_time_upper[k], nan if e.margin_time is None else e.margin_time[1])


def test_file_goal_feedback_result_equal_offline(client: Client, offline) -> None:
    case, run = offline
    goal = CheckTrajectory.Goal()
    goal.trajectory_file = "trajectory_circle.yaml"
    goal.start = CheckTrajectory.Goal.START_AT_REST
    goal.duration = 0.3
    handle = client.send(goal)
    assert handle.accepted
    res = result_of(handle)
    assert res.status == 4, res  # GoalStatus.STATUS_SUCCEEDED
    traj, state = load_plan(PARAMS / "trajectory_circle.yaml", 8)
    f = run(traj, AtRest(state.configuration, state.extra_length), 0.3)
    assert_result_is(res.result, f)
    assert res.result.outcome_name == "CERTIFIED" and len(res.result.changes) >= 4
    wait_for(lambda: bool(client.feedback), TIMEOUT, "feedback")
    assert client.feedback == sorted(client.feedback) and client.feedback[-1] <= 0.3 + 1e-9


def test_message_goal_result_equal_offline(client: Client, offline) -> None:
    case, run = offline
    goal = CheckTrajectory.Goal()
    goal.trajectory = WAYPOINTS
    goal.configuration = [3, 4, 5, 6, 7, 8]
    handle = client.send(goal)
    assert handle.accepted
    res = result_of(handle)
    f = run(trajectory_from_msg(WAYPOINTS), AtRest((2, 3, 4, 5, 6, 7)))
    assert_result_is(res.result, f)
    assert res.result.changes, "the waypoint plan changes configuration"


def test_cancel(client: Client) -> None:
    goal = CheckTrajectory.Goal()
    goal.trajectory_file = "trajectory_circle.yaml"
    goal.duration = 20.0
    handle = client.send(goal)
    assert handle.accepted
    wait_for(lambda: bool(client.feedback), TIMEOUT, "the first feedback")
    cancel = handle.cancel_goal_async()
    wait_for(cancel.done, TIMEOUT, "the cancel response")
    res = result_of(handle)
    assert res.status == 5, res  # GoalStatus.STATUS_CANCELED
    assert res.result.outcome_name == "CANCELLED" and 0.0 < res.result.checked < 20.0
    assert res.result.duration == 20.0


def test_bad_plan_refused_with_reason(client: Client, server: Proc) -> None:
    goal = CheckTrajectory.Goal()
    goal.trajectory = plan_msg([0.0], [[1.0, 0.0, 2.0]], [0.0])
    res = result_of(client.send(goal))
    assert res.status == 6, res  # GoalStatus.STATUS_ABORTED
    assert res.result.outcome_name == "REFUSED" and "at least 2" in res.result.reason
    back = plan_msg([0.0, 0.5, 0.4], [[1.0, 0.0, 2.0]] * 3, [0.0] * 3)
    goal.trajectory = back
    res = result_of(client.send(goal))
    assert res.result.outcome_name == "REFUSED" and "times must increase" in res.result.reason
    goal = CheckTrajectory.Goal()
    goal.trajectory_file = "no_such_plan.yaml"
    res = result_of(client.send(goal))
    assert res.result.outcome_name == "REFUSED" and "no_such_plan.yaml" in res.result.reason
    goal = CheckTrajectory.Goal()
    goal.trajectory_file = "trajectory_circle.yaml"
    goal.start = CheckTrajectory.Goal.START_LIVE
    res = result_of(client.send(goal))
    assert res.result.outcome_name == "REFUSED" and "no certified state heard" in res.result.reason
    server.wait_for_text("goal refused", TIMEOUT)
    assert server.p.poll() is None


class Feeder(Node):
    """Publishes one certified segment as the certifier and the winch would (cable_state
    TRANSIENT_LOCAL as the certifier does)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("test_live_feeder", **kwargs)
        from cdpr_monitor.nodes import common
        from cdpr_msgs.msg import CableState, WinchState

        self.winch = self.create_publisher(WinchState, common.TOPIC_WINCH_STATE, common.stream_qos())
        self.cable = self.create_publisher(CableState, common.TOPIC_CABLE_STATE,
                                           common.latched_qos(common.STREAM_DEPTH))


def test_live_start_from_the_last_certified_segment(suite: Suite, server: Proc, offline) -> None:
    """START_LIVE: the end state of the last FEASIBLE cable_state's segment (its winch_state heard),
    its configuration declared and proved at the plan's t = 0: the result equals the offline
    forecast from that LiveState."""
    from cdpr_monitor import runner
    from cdpr_monitor.forecast import LiveState
    from cdpr_monitor.nodes import common
    from cdpr_monitor.waypoints import rotation_from_quaternion

    case, run = offline
    res_run = runner.run_case(case, 0.1, keep=True)
    seg, rep = res_run.segments[-1], res_run.reports[-1]
    model = Model.from_params(case.robot)
    winch_msg = common.winch_state_msg(seg, case.controller.inner_per_outer)
    cable_msg = common.cable_state_msg(rep, model)
    feeder = suite.add(Feeder)
    node = suite.add(Client)
    suite.start()
    assert node.client.wait_for_server(timeout_sec=TIMEOUT), server.text()
    wait_for(lambda: feeder.winch.get_subscription_count() >= 1 and feeder.cable.get_subscription_count() >= 1,
             TIMEOUT, "the checker's winch_state and cable_state subscriptions")
    feeder.cable.publish(cable_msg)  # the CableState first: the pairing waits for its WinchState
    feeder.winch.publish(winch_msg)
    goal = CheckTrajectory.Goal()
    goal.trajectory_file = "trajectory_circle.yaml"
    goal.start = CheckTrajectory.Goal.START_LIVE
    goal.duration = 0.05
    answers: list[Any] = []

    def paired() -> bool:  # the node has heard both (a refusal says "no certified state heard yet")
        answers.append(result_of(node.send(goal)))
        return "no certified state heard" not in answers[-1].result.reason

    wait_for(paired, TIMEOUT, "the checker to pair the WinchState with its CableState", interval=0.1)
    res = answers[-1]
    o = cable_msg.pose.orientation
    p = cable_msg.pose.position
    live = LiveState(seg.length_at(seg.duration), seg.velocity_at(seg.duration), tuple(rep.taut),
                     np.array([p.x, p.y, p.z]), rotation_from_quaternion(np.array([o.x, o.y, o.z, o.w])))
    traj, _ = load_plan(PARAMS / "trajectory_circle.yaml", 8)
    f = run(traj, live, 0.05)
    assert f.declared_start is not None and f.declared_start.proved, f.declared_start
    assert_result_is(res.result, f)
    assert res.result.initial_configuration == configuration_label(rep.taut)
