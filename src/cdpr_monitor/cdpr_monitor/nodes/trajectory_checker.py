"""trajectory_checker: the ``check_trajectory`` action (``cdpr_msgs/action/CheckTrajectory``).

A goal is a plan (a ``trajectory_msgs/MultiDOFJointTrajectory`` of one joint, the platform, or
the name of a trajectory file) and where to start from; the node forecasts it with
:func:`cdpr_monitor.forecast.check_trajectory` (ROS-free) in a worker thread, publishes the plan
time checked as feedback, and returns the certified configuration history as the result
(printable by ``ros2 action send_goal --feedback``).  Cancel stops the forecast at the next
segment (the result then holds what was checked, outcome CANCELLED).

A plan that cannot be checked (a message that is not one joint with at least two timed points, a
quaternion not of unit norm, times not increasing, a file that does not load, a live start with
no certified state heard yet) is aborted at once with outcome REFUSED and the reason in the
result (the action protocol's goal response carries no reason); the node logs it and keeps
serving.

Start ``START_LIVE``: the node subscribes to ``winch_state`` and ``cable_state``; the live state
is the end of the last segment the certifier certified (``cable_state`` FEASIBLE, with its
``WinchState`` heard): lengths and actuator velocities at that segment's end (the winch model of
the segment), its configuration (declared to the forecast's tracker, so proved or refused at
t = 0 as any declared start) and its certified mid pose (the pose search's start).  Plan time 0
is that segment's end.
"""

from __future__ import annotations

import argparse
import sys
import threading
from collections import OrderedDict
from collections.abc import Sequence
from typing import Any

import numpy as np
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node

from cdpr_msgs.action import CheckTrajectory
from cdpr_msgs.msg import CableState, ShortStretch, WinchState

from .. import forecast
from ..model import Model
from ..node_params import TrajectoryCheckerParams
from ..params import ParamsError, default_params_dir
from ..tracker import TrackerSettings
from ..verdict import Status
from ..waypoints import WaypointsError, rotation_from_quaternion
from . import common
from .parameters import parameters_of, read_parameters
from .plan_forecast import PlanForecaster
from .plan_msgs import PlanMessageError, trajectory_from_msg

#: the case files, then the parameters declared in :data:`cdpr_monitor.settings.TRAJECTORY_CHECKER`
#: (:class:`~cdpr_monitor.node_params.TrajectoryCheckerParams`)
PARAMETERS: common.ParameterTable = parameters_of(TrajectoryCheckerParams.SETTINGS)

LIVE_HISTORY = 2000  # WinchStates kept by sequence to pair with a later CableState


def _nan(x: float | None) -> float:
    return float("nan") if x is None else float(x)


def result_msg(f: forecast.Forecast, n_cables: int) -> CheckTrajectory.Result:
    """The action result of a forecast (cables one-based)."""
    r = CheckTrajectory.Result()
    v = f.verdict
    r.outcome = int(v.outcome)
    r.outcome_name = v.outcome.name
    r.reason = v.reason
    r.first_uncertified_sequence = -1 if v.sequence is None else int(v.sequence)
    r.first_uncertified_t_start = float(v.t_start)
    r.first_uncertified_t_end = float(v.t_end)
    r.first_uncertified_status = int(v.status)
    r.uncertified_segments = int(v.uncertified_segments)
    r.duration = float(f.duration)
    r.checked = float(f.checked)
    r.segments = int(f.segments)
    r.initial_configuration = common.label(f.initial, n_cables) if f.initial else ""
    r.final_configuration = common.label(f.final, n_cables) if f.final else ""
    r.declared_start = f.declared_start.reason if f.declared_start is not None else ""
    r.changes = [common.change_msg(c.event, n_cables) for c in f.changes]
    stretches = []
    for s in f.short_stretches:
        m = ShortStretch()
        m.configuration = common.label(s.configuration, n_cables)
        m.taut_cables = common.one_based(s.configuration)
        m.start_lower, m.start_upper, m.end_lower, m.end_upper = s.start_lower, s.start_upper, s.end_lower, s.end_upper
        m.certified = s.certified
        stretches.append(m)
    r.short_stretches = stretches
    r.has_quasi_static_end = f.quasi_static_end is not None
    if f.quasi_static_end is not None:
        r.quasi_static_end = common.change_msg(f.quasi_static_end.event, n_cables)
    r.tension_lower = [_nan(e.tension_lower) for e in f.cables]
    r.tension_time_lower = [_nan(e.tension_time[0] if e.tension_time else None) for e in f.cables]
    r.tension_time_upper = [_nan(e.tension_time[1] if e.tension_time else None) for e in f.cables]
    r.slack_margin_lower = [_nan(e.margin_lower) for e in f.cables]
    r.slack_margin_time_lower = [_nan(e.margin_time[0] if e.margin_time else None) for e in f.cables]
    r.slack_margin_time_upper = [_nan(e.margin_time[1] if e.margin_time else None) for e in f.cables]
    return r


def refused_result(reason: str) -> CheckTrajectory.Result:
    """The result of a goal that could not be checked (outcome REFUSED)."""
    r = CheckTrajectory.Result()
    r.outcome = CheckTrajectory.Result.REFUSED
    r.outcome_name = "REFUSED"
    r.reason = reason
    r.first_uncertified_sequence = -1
    return r


class LiveSource:
    """The last certified segment heard (thread-safe): WinchStates and FEASIBLE CableStates kept
    by sequence (the last :data:`LIVE_HISTORY` of each, whichever of the two topics delivers
    first), paired by sequence; the live state is that of the highest sequence paired."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._winch: OrderedDict[int, WinchState] = OrderedDict()
        self._cable: OrderedDict[int, CableState] = OrderedDict()
        self._live: forecast.LiveState | None = None
        self._sequence = -1
        self._at: float = 0.0

    def on_winch_state(self, msg: WinchState) -> None:
        """Keep a WinchState; pair it with its CableState if that came first."""
        k = int(msg.sequence)
        with self._lock:
            _keep(self._winch, k, msg)
            cable = self._cable.pop(k, None)
        if cable is not None:
            self._pair(msg, cable)

    def on_cable_state(self, msg: CableState) -> None:
        """Keep a FEASIBLE CableState; pair it with its WinchState if that came first."""
        if msg.status != CableState.FEASIBLE or not msg.taut_cables:
            return
        k = int(msg.sequence)
        with self._lock:
            winch = self._winch.get(k)
            if winch is None:
                _keep(self._cable, k, msg)
        if winch is not None:
            self._pair(winch, msg)

    def _pair(self, winch: WinchState, cable: CableState) -> None:
        """The live state at the end of the segment of ``winch``, certified by ``cable``."""
        seg = common.segment_from_msg(winch)
        o = cable.pose.orientation
        try:
            rot = rotation_from_quaternion(np.array([o.x, o.y, o.z, o.w]), "cable_state pose")
        except WaypointsError:
            return
        p = cable.pose.position
        live = forecast.LiveState(
            lengths=seg.length_at(seg.duration), velocities=seg.velocity_at(seg.duration),
            configuration=tuple(int(c) - 1 for c in cable.taut_cables),
            position=np.array([p.x, p.y, p.z]), rotation=rot)
        with self._lock:
            if seg.sequence > self._sequence or seg.sequence == 0:  # a new run restarts at 0
                self._live, self._sequence, self._at = live, seg.sequence, seg.end

    def state(self) -> tuple[forecast.LiveState, float] | None:
        """The live start and its time (s, the segment's end), or None before one was heard."""
        with self._lock:
            return None if self._live is None else (self._live, self._at)


def _keep(store: OrderedDict[int, Any], key: int, msg: Any) -> None:
    store[key] = msg
    while len(store) > LIVE_HISTORY:
        store.popitem(last=False)


@common.released_if_construction_fails
class TrajectoryChecker(Node):
    """Serves ``check_trajectory``: forecasts of plans, one worker thread per goal."""

    def __init__(self, **kwargs: object) -> None:
        super().__init__("trajectory_checker", **kwargs)  # type: ignore[arg-type]
        self.params = p = read_parameters(self, TrajectoryCheckerParams)
        case = common.load_case(p.case_file, p.robot_file, p.controller_file, p.trajectory_file, p.tracker_file)
        self.case = case
        self.model = Model.from_params(case.robot)
        self.settings = TrackerSettings.from_params(case.tracker, p.backend)
        self.live = LiveSource()
        self._busy_lock = threading.Lock()
        self._busy = False  # a goal accepted and not finished
        group = ReentrantCallbackGroup()
        self.create_subscription(WinchState, common.TOPIC_WINCH_STATE, self.live.on_winch_state,
                                 common.stream_qos(), callback_group=group)
        self.create_subscription(CableState, common.TOPIC_CABLE_STATE, self.live.on_cable_state,
                                 common.latched_qos(common.STREAM_DEPTH), callback_group=group)
        self.callback_group = group
        self.plans = PlanForecaster(self, self.model, case, self.settings, p.plan_joint, p.plan_start_tolerance,
                                    p.plan_start_angle_tolerance, p.live_enclosure_width) \
            if p.forecast_plans else None
        self.action_name = self.resolve_topic_name(p.action_name)
        self.server = ActionServer(
            self, CheckTrajectory, p.action_name, execute_callback=self.execute,
            goal_callback=self.on_goal, cancel_callback=self.on_cancel, callback_group=group)
        self.get_logger().info(
            f"serving the CheckTrajectory action {self.action_name} for robot {case.robot.name} "
            f"({self.model.n_cables} cables), "
            f"controller {case.controller.path}, tracker {case.tracker.path}"
            + (f"; forecasting the plans on {self.plans.plan_sub.topic_name} on {self.plans.pub.topic_name}"
               if self.plans is not None else ""))

    def destroy_node(self) -> None:
        """Stop serving (the action server first), then the node."""
        self.server.destroy()
        if self.plans is not None:
            self.plans.stop()
        super().destroy_node()

    def on_goal(self, goal: CheckTrajectory.Goal) -> GoalResponse:  # noqa: ARG002 (rclpy's signature)
        """A goal is accepted unless one is running (one at a time: its execution holds one of
        the executor's two threads, the other serves cancel requests and the live topics); one
        that cannot be checked is then aborted with its reason (REFUSED), which the goal
        response could not carry."""
        with self._busy_lock:
            if self._busy:
                self.get_logger().warning("goal rejected: a forecast is running (one goal at a time)")
                return GoalResponse.REJECT
            self._busy = True
        return GoalResponse.ACCEPT

    def on_cancel(self, goal_handle: Any) -> CancelResponse:  # noqa: ARG002 (rclpy's signature)
        """Cancel is always accepted: the forecast stops at its next segment."""
        return CancelResponse.ACCEPT

    def _plan(self, goal: CheckTrajectory.Goal) -> tuple[Any, forecast.AtRest | forecast.LiveState, float]:
        """(trajectory, start, duration) of a goal; ValueError with the reason for a bad one."""
        n = self.model.n_cables
        state = None
        if goal.trajectory.points:
            trajectory: Any = trajectory_from_msg(goal.trajectory)
        elif goal.trajectory_file:
            path = goal.trajectory_file
            if not path.startswith("/"):
                path = str(default_params_dir() / path)
            trajectory, state = forecast.load_plan(path, n)
        else:
            raise PlanMessageError("no plan: trajectory has no points and trajectory_file is empty")
        duration = float(goal.duration) or forecast.plan_duration(trajectory)
        longest = self.params.max_duration
        if not 0.0 < duration <= longest:
            raise PlanMessageError(f"duration {duration:g} s: expected in (0, max_duration {longest:g}] s")
        if goal.start == CheckTrajectory.Goal.START_LIVE:
            heard = self.live.state()
            if heard is None:
                raise PlanMessageError("start START_LIVE: no certified state heard yet on cable_state/winch_state")
            return trajectory, heard[0], duration
        if goal.start != CheckTrajectory.Goal.START_AT_REST:
            raise PlanMessageError(f"start: {goal.start} is neither START_AT_REST (0) nor START_LIVE (1)")
        configuration: tuple[int, ...] | None = None
        extra = None
        if state is not None:
            configuration, extra = state.configuration, state.extra_length
        if len(goal.configuration):
            cables = [int(c) for c in goal.configuration]
            if not all(1 <= c <= n for c in cables):
                raise PlanMessageError(f"configuration: cables are 1..{n}, got {cables}")
            configuration = tuple(sorted(c - 1 for c in cables))
        return trajectory, forecast.AtRest(configuration, extra), duration

    def execute(self, goal_handle: Any) -> CheckTrajectory.Result:
        """Run one goal: the forecast in a worker thread, feedback from it, the result."""
        try:
            return self._execute(goal_handle)
        finally:
            with self._busy_lock:
                self._busy = False

    def _execute(self, goal_handle: Any) -> CheckTrajectory.Result:
        log = self.get_logger()
        try:
            trajectory, start, duration = self._plan(goal_handle.request)
        except (ValueError, WaypointsError, ParamsError) as err:
            reason = common.one_line(err)
            log.warning(f"goal refused: {reason}")
            goal_handle.abort()
            return refused_result(reason)
        out: dict[str, Any] = {}

        def progress(t: float) -> None:
            fb = CheckTrajectory.Feedback()
            fb.checked, fb.duration = float(t), duration
            goal_handle.publish_feedback(fb)

        def work() -> None:
            try:
                out["forecast"] = forecast.check_trajectory(
                    self.model, self.case.controller, self.settings, trajectory, start, duration,
                    progress=progress, progress_period=self.params.feedback_period,
                    cancel=lambda: bool(goal_handle.is_cancel_requested))
            except Exception as err:  # reported as the goal's refusal, the node keeps serving
                out["error"] = err

        worker = threading.Thread(target=work, name="forecast", daemon=True)
        worker.start()
        worker.join()
        if "error" in out:
            reason = common.one_line(out["error"])
            log.warning(f"goal refused: {reason}")
            goal_handle.abort()
            return refused_result(reason)
        f: forecast.Forecast = out["forecast"]
        result = result_msg(f, self.model.n_cables)
        if f.verdict.outcome == forecast.Outcome.CANCELLED:
            goal_handle.canceled()
        else:
            goal_handle.succeed()
        log.info(f"forecast of {f.checked:.6g} s: {f.verdict.outcome.name}, {len(f.changes)} changes"
                 + (f" ({Status(f.verdict.status).name}: {f.verdict.reason})" if f.verdict.reason else ""))
        return result


def main(args: Sequence[str] | None = None) -> int:
    """``ros2 run cdpr_monitor trajectory_checker``; returns the exit code (2 for a bad parameter)."""
    parser = argparse.ArgumentParser(prog="trajectory_checker", description=__doc__.split("\n\n")[0])
    common.add_executor_argument(parser, default="multi")
    common.add_case_arguments_help(parser)
    opts, ros_args = parser.parse_known_args(list(sys.argv[1:] if args is None else args))
    return common.run_main("trajectory_checker", ros_args, TrajectoryChecker, opts.executor)


if __name__ == "__main__":
    sys.exit(main())
