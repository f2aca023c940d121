"""trajectory_checker's live forecasts: every plan winch_sim accepts is forecast before it runs
and published on ``forecast`` (``cdpr_msgs/Forecast``, RELIABLE, KEEP_LAST(100),
TRANSIENT_LOCAL), where the certifier turns it into FORECAST slack alarms
(:mod:`.forecast_alarms`).

The node hears the plans on ``planned_trajectory`` (as winch_sim does) and winch_sim's replies on
``plan_status``; an "accepted" reply gives the plan's number and its start ``T`` (s, simulated
time: the stamp, or winch_sim's next outer-loop update for stamp 0), matched to the message by
its stamp and point count.  The forecast starts from the state at ``T``:

* ``T`` = 0 (the run's start: the plan was accepted before any segment was simulated):
  winch_sim's initial state, from the same case files (the trajectory file's start pose: lengths
  from its inverse kinematics plus ``initial_state.extra_length``, actuator velocities
  ``initial_state.actuator_velocity``, the configuration ``initial_state.configuration``
  declared); the node must be given winch_sim's case (``case_file`` and the file overrides);
* ``T`` > 0: the certified state at the end of the segment that ends at ``T`` (its WinchState
  lengths and actuator velocities at its end, the configuration of its CableState, FEASIBLE or
  NEAR_TAUT, declared, and its certified mid pose), heard on ``winch_state`` / ``cable_state``;
  the forecast waits for it (so it begins once the certifier has certified up to ``T``); a
  segment ending at ``T`` that is not certified, or none, gives a NOT_FORECAST message saying so.

From either state the forecast continues winch_sim's controller (:attr:`cdpr_monitor.forecast.LiveState.
sequence`: its segment numbers, its absolute-time arithmetic, its command in force at ``T``, the
plan's start as winch_sim holds it, the same float), so that its winch segments are winch_sim's
bit for bit and its times are simulated time.  Its tracker starts afresh at ``T`` where the
certifier's carries its boxes from before: both enclosures of a change hold the same event time,
but need not be nested; from a later start (``T`` > 0) the forecast's are published widened by
``live_enclosure_width`` each way (outward rounded: they then hold every live enclosure of the
change no wider than that; docs/forecast.md), at ``T`` = 0 as computed (the same computation as
the certifier's).  (At ``T`` = 0 without a declared configuration it starts at rest at the plan's
first pose and acquires it, as ``cdpr-monitor check`` does.)

The plan's first pose is compared with that state's pose by
:func:`cdpr_monitor.trajectory.check_start` (``plan_start_tolerance``): the text is in the
message's ``start``; the forecast is made either way (the controller starts from the live
lengths; the plan's pose only sets its commands).

A plan that takes over from an earlier one (the reply's ``replaces``) or supersedes later ones
withdraws their forecasts from its start: one WITHDRAWN message each (a running forecast of
theirs is cancelled and not published).  A refused plan is not forecast.  An accepted plan whose
message this node never heard (a planner latching one plan, depth 1, replaced it before this node
read it) gets a NOT_FORECAST message saying so once a later plan is matched.  Forecasts run one at a
time in a worker thread (a 20 s plan costs about a second of CPU), never in the certifier's
process.
"""

from __future__ import annotations

import queue
import threading
from collections import OrderedDict
from typing import Any, NamedTuple

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus
from trajectory_msgs.msg import MultiDOFJointTrajectory

from cdpr_msgs.msg import CableState, Forecast, WinchState

from .. import forecast
from ..forecast_warning import to_simulated_time, widen
from ..kinematics import inverse_kinematics
from ..tracker import change_width_bound
from ..trajectory import check_start
from ..waypoints import WaypointsError, rotation_from_quaternion
from . import messages
from .forecast_alarms import TOPIC_FORECAST, forecast_qos
from .plan_follower import PLAN_QOS_DEPTH, STATUS_DEPTH, TOPIC_PLAN, TOPIC_PLAN_STATUS, plan_qos
from .plan_msgs import PlanMessageError, plan_from_msg
from .topics import FRAME, STREAM_DEPTH, TOPIC_CABLE_STATE, TOPIC_WINCH_STATE, latched_qos, stream_qos

__all__ = ["START_TIME_TOLERANCE", "PlanForecaster", "update_time"]

START_TIME_TOLERANCE = 1e-9  # s: a segment end this close to a plan's start is the start
KEPT = 2000  # WinchStates / CableStates kept by sequence for pairing
RECEIVED = 50  # plan messages kept for matching with winch_sim's replies


class _Job(NamedTuple):
    plan: int
    start: float
    end: float
    trajectory: Any
    state: Any  # forecast.LiveState or None: wait for the certified state at `start`
    origin: str
    cancel: threading.Event
    exact_start: float = 0.0  # s: the plan's start as winch_sim's plan sequence holds it (the same float)


class PlanForecaster:
    """The live forecasts of ``node`` (trajectory_checker): ``model``, ``case`` (its controller
    and initial state) and tracker ``settings``; ``joint``: the plan joint (winch_sim's
    ``plan_joint``); ``start_tolerance`` (m) and ``angle_tolerance`` (rad): of check_start;
    ``widening`` (s): how much the change enclosures of a forecast from a later start are widened
    each way (0: :func:`~cdpr_monitor.tracker.change_width_bound`)."""

    def __init__(self, node: Any, model: Any, case: Any, settings: Any, joint: str, start_tolerance: float,
                 angle_tolerance: float, widening: float = 0.0) -> None:
        self.node = node
        self.model = model
        self.case = case
        self.settings = settings
        self.joint = joint
        self.start_tolerance = float(start_tolerance)
        self.angle_tolerance = float(angle_tolerance)
        self.widening = float(widening)
        self.n_cables = int(model.n_cables)
        self._lock = threading.Lock()
        self._received: list[MultiDOFJointTrajectory] = []
        self._unmatched: list[dict[str, str]] = []  # accepted replies whose message is not heard yet
        self._jobs: dict[int, _Job] = {}  # plan -> its job, until published or withdrawn
        self._withdrawn: set[int] = set()
        self._seen: set[int] = set()  # plans whose accepted reply was matched with their message
        self._winch: OrderedDict[int, WinchState] = OrderedDict()
        self._cable: OrderedDict[int, CableState] = OrderedDict()
        self._waiting: dict[int, _Job] = {}  # jobs waiting for the certified state at their start
        self._found: set[int] = set()  # waiting jobs whose CableState at the start was heard
        self._queue: queue.Queue[_Job | None] = queue.Queue()
        self.published = 0
        self.pub = node.create_publisher(Forecast, TOPIC_FORECAST, forecast_qos())
        group = getattr(node, "callback_group", None)
        self.plan_sub = node.create_subscription(MultiDOFJointTrajectory, TOPIC_PLAN, self.on_plan,
                                                 plan_qos(PLAN_QOS_DEPTH), callback_group=group)
        self.status_sub = node.create_subscription(DiagnosticStatus, TOPIC_PLAN_STATUS, self.on_status,
                                                   latched_qos(STATUS_DEPTH), callback_group=group)
        self.winch_sub = node.create_subscription(WinchState, TOPIC_WINCH_STATE, self.on_winch_state, stream_qos(),
                                                  callback_group=group)
        self.cable_sub = node.create_subscription(CableState, TOPIC_CABLE_STATE, self.on_cable_state,
                                                  latched_qos(STREAM_DEPTH), callback_group=group)
        self._worker = threading.Thread(target=self._work, name="plan-forecast", daemon=True)
        self._worker.start()

    def stop(self) -> None:
        """Stop the worker (a running forecast is cancelled)."""
        with self._lock:
            for job in self._jobs.values():
                job.cancel.set()
        self._queue.put(None)

    # -- plans and replies --------------------------------------------------------------------
    def on_plan(self, msg: MultiDOFJointTrajectory) -> None:
        """Keep a plan message for winch_sim's reply to it."""
        with self._lock:
            self._received.append(msg)
            del self._received[:-RECEIVED]
            unmatched, self._unmatched = self._unmatched, []
        for values in unmatched:
            self._accepted(values)

    def on_status(self, status: DiagnosticStatus) -> None:
        """winch_sim's reply: an accepted plan is forecast (and what it replaces withdrawn)."""
        values = {kv.key: kv.value for kv in status.values}
        if values.get("event") == "accepted":
            self._accepted(values)

    def _find(self, values: dict[str, str]) -> MultiDOFJointTrajectory | None:
        for msg in reversed(self._received):
            if (f"{messages.seconds(msg.header.stamp):.9f}" == values.get("stamp_s")
                    and str(len(msg.points)) == values.get("points")):
                return msg
        return None

    def _accepted(self, values: dict[str, str]) -> None:
        try:
            plan, start, end = int(values["plan"]), float(values["start_s"]), float(values["end_s"])
        except (KeyError, ValueError) as err:
            self.node.get_logger().warning(f"plan_status: an accepted reply without {err}: not forecast")
            return
        with self._lock:
            if plan in self._seen:
                return  # heard twice
            msg = self._find(values)
            if msg is None:
                self._unmatched.append(values)
                self.node.get_logger().info(f"plan {plan} accepted by winch_sim: its message not heard yet "
                                            f"(stamp {values.get('stamp_s')} s, {values.get('points')} points)")
                return
            self._seen.add(plan)
            lost = [v for v in self._unmatched if int(v["plan"]) < plan]
            self._unmatched = [v for v in self._unmatched if v not in lost]
        for values_lost in lost:  # a planner's latch (depth 1) kept only a later plan
            self._publish_not_forecast(int(values_lost["plan"]), float(values_lost["start_s"]),
                                       float(values_lost["end_s"]),
                                       f"its message was never heard here (stamp {values_lost.get('stamp_s')} s, "
                                       f"{values_lost.get('points')} points) and plan {plan} came after it: a planner "
                                       "that latches one plan (depth 1) replaced it before it was read")
        self.node.get_logger().info(f"plan {plan} accepted by winch_sim from {start:.9g} s: forecasting it")
        earlier = [values.get("replaces", "")] + [s.strip() for s in values.get("superseded", "").split(",")]
        for name in earlier:
            if name.startswith("plan "):
                self._withdraw(int(name.removeprefix("plan ")), start, f"replaced by plan {plan} from {start:.9g} s")
        try:
            converted = plan_from_msg(msg, self.joint)
        except PlanMessageError as err:  # winch_sim accepted it: a different joint name here
            self._publish_not_forecast(plan, start, end, f"the plan message does not convert here: {err}")
            return
        trajectory = converted.trajectory
        exact = converted.start
        if exact is None:  # stamp 0: winch_sim's next outer-loop update
            exact = update_time(start, float(self.case.controller.inner_period))
        state = self._initial_state(exact) if start <= START_TIME_TOLERANCE else None
        job = _Job(plan, start, end, trajectory, state[0] if state else None,
                   state[1] if state else "", threading.Event(), exact)
        with self._lock:
            self._jobs[plan] = job
            if job.state is None:
                self._waiting[plan] = job
        if job.state is not None:
            self._queue.put(job)
        else:
            self._try_waiting()

    def _initial_state(self, plan_start: float) -> tuple[Any, str]:
        """winch_sim's initial state (see the module docstring)."""
        from ..trajectory import trajectory_from_params

        traj = trajectory_from_params(self.case.trajectory)
        p, rot = traj.pose(0.0)
        init = self.case.initial_state
        lengths = inverse_kinematics(self.model, p, rot) + np.asarray(init.extra_length, dtype=np.float64)
        velocities = np.asarray(init.actuator_velocity, dtype=np.float64)
        if not init.configuration:
            return (forecast.AtRest(None, np.asarray(init.extra_length, dtype=np.float64)),
                    "winch_sim's initial state (at rest at the plan's first pose, the case's initial_state extra "
                    "lengths; configuration acquired)")
        # winch_sim's controller before its first segment: segment 0 next, no command yet
        return (forecast.LiveState(lengths, velocities, tuple(init.configuration), p, rot, 0, None, plan_start),
                "winch_sim's initial state (the case's trajectory start pose and initial_state)")

    def _withdraw(self, plan: int, t_from: float, reason: str) -> None:
        msg = Forecast()
        msg.header.stamp = messages.stamp(t_from)
        msg.header.frame_id = FRAME
        msg.kind = Forecast.WITHDRAWN
        msg.plan = plan
        msg.withdrawn_from = float(t_from)
        msg.reason = reason
        with self._lock:
            job = self._jobs.pop(plan, None)
            self._waiting.pop(plan, None)
            if job is not None:
                job.cancel.set()
                msg.plan_start, msg.plan_end = job.start, job.end
            self._withdrawn.add(plan)
            self.pub.publish(msg)
        self.node.get_logger().info(f"forecast of plan {plan} withdrawn from {t_from:.9g} s: {reason}")

    def _publish_not_forecast(self, plan: int, start: float, end: float, reason: str) -> None:
        msg = Forecast()
        msg.header.stamp = messages.stamp(start)
        msg.header.frame_id = FRAME
        msg.kind = Forecast.NOT_FORECAST
        msg.plan, msg.plan_start, msg.plan_end, msg.reason = plan, start, end, reason
        with self._lock:
            self._jobs.pop(plan, None)
            self.pub.publish(msg)
        self.node.get_logger().warning(f"plan {plan} not forecast: {reason}")

    # -- the live state at a plan's start ----------------------------------------------------
    def on_winch_state(self, msg: WinchState) -> None:
        """Keep a WinchState for its CableState."""
        seq = int(msg.sequence)
        with self._lock:
            _keep(self._winch, seq, msg)
            cable = self._cable.get(seq) if self._waiting else None
        if cable is not None:
            self._try_waiting([(seq, cable)])

    def on_cable_state(self, msg: CableState) -> None:
        """Keep a CableState for its WinchState."""
        seq = int(msg.sequence)
        with self._lock:
            _keep(self._cable, seq, msg)
            waiting = bool(self._waiting)
        if waiting:
            self._try_waiting([(seq, msg)])

    def _try_waiting(self, candidates: list[tuple[int, CableState]] | None = None) -> None:
        """Start the waiting jobs whose start state is among ``candidates`` (None: every state
        kept) with its WinchState heard; refuse those whose start passed without one."""
        ready: list[tuple[_Job, Any, str]] = []
        refused: list[tuple[_Job, str]] = []
        with self._lock:
            items = list(self._cable.items()) if candidates is None else candidates
            for plan, job in list(self._waiting.items()):
                for seq, cable in items:
                    t_end = float(cable.t_end)
                    if abs(t_end - job.start) > START_TIME_TOLERANCE:
                        if float(cable.t_start) >= job.start + START_TIME_TOLERANCE and plan not in self._found:
                            del self._waiting[plan]
                            refused.append((job, f"no state heard at its start {job.start:.9g} s (cable_state "
                                            f"went on at segment {seq} without the segment ending there)"))
                            break
                        continue
                    self._found.add(plan)
                    winch = self._winch.get(seq)
                    if winch is None:
                        break  # its WinchState comes later
                    del self._waiting[plan]
                    if cable.status not in (CableState.FEASIBLE, CableState.NEAR_TAUT) or not cable.taut_cables:
                        refused.append((job, f"segment {seq}, ending at its start {job.start:.9g} s, is not "
                                        f"certified (CableState status {int(cable.status)}: {cable.reason})"))
                        break
                    try:
                        ready.append((job, _live_state(winch, cable, job.exact_start),
                                      f"the certified state at the end of segment {seq} ({_label(cable)})"))
                    except WaypointsError as err:
                        refused.append((job, f"segment {seq}'s pose: {err}"))
                    break
        for job, reason in refused:
            self._publish_not_forecast(job.plan, job.start, job.end, reason)
        for job, state, origin in ready:
            self._queue.put(job._replace(state=state, origin=origin))

    # -- the forecasts ------------------------------------------------------------------------
    def _work(self) -> None:
        while True:
            job = self._queue.get()
            if job is None:
                return
            if job.cancel.is_set():
                continue
            try:
                self._forecast(job)
            except Exception as err:  # reported, the node keeps serving
                self._publish_not_forecast(job.plan, job.start, job.end, messages_one_line(err))

    def _forecast(self, job: _Job) -> None:
        state = job.state
        if isinstance(state, forecast.LiveState) and state.position is not None and state.rotation is not None:
            where = check_start(job.trajectory, state.position, state.rotation, self.start_tolerance,
                                self.angle_tolerance).message
        else:
            where = "at rest at the plan's first pose"
        duration = max(float(job.trajectory.duration), float(self.case.controller.inner_period))
        f = forecast.check_trajectory(self.model, self.case.controller, self.settings, job.trajectory, state,
                                      duration, cancel=job.cancel)
        if f.verdict.outcome == forecast.Outcome.CANCELLED:
            return
        msg = Forecast()
        msg.header.stamp = messages.stamp(job.start)
        msg.header.frame_id = FRAME
        msg.kind = Forecast.FORECAST
        msg.plan, msg.plan_start, msg.plan_end = job.plan, job.start, job.end
        msg.start = f"{job.origin}; {where}"
        # a forecast that continues winch_sim's controller is in its simulated time already
        shift = 0.0 if isinstance(state, forecast.LiveState) and state.sequence is not None else job.start
        # from a later start the certifier's tracker carries its boxes from before, the forecast's
        # starts afresh: the enclosures of a change need not be nested; widened by `widening` each
        # way, the forecast's holds every live one no wider than that (docs/forecast.md)
        widening = 0.0
        if job.start > START_TIME_TOLERANCE:
            widening = self.widening or change_width_bound(self.settings, float(self.case.controller.inner_period),
                                                           float(f.checked))
        msg.enclosure_widening = widening
        msg.checked_until = to_simulated_time(shift, 0.0, float(f.checked))[1]
        msg.outcome, msg.outcome_name, msg.reason = int(f.verdict.outcome), f.verdict.outcome.name, f.verdict.reason
        msg.initial_configuration = messages.label(f.initial, self.n_cables) if f.initial else ""
        msg.final_configuration = messages.label(f.final, self.n_cables) if f.final else ""
        changes = []
        for c in f.changes:
            m = messages.change_msg(c.event, self.n_cables)
            m.t_lower, m.t_upper = widen(*to_simulated_time(shift, m.t_lower, m.t_upper), widening)
            m.header.stamp = messages.stamp(max(0.0, m.t_lower))
            changes.append(m)
        msg.changes = changes
        with self._lock:
            if job.cancel.is_set() or job.plan in self._withdrawn:
                return
            self._jobs.pop(job.plan, None)
            self.pub.publish(msg)
            self.published += 1
        self.node.get_logger().info(
            f"forecast of plan {job.plan} from {job.start:.9g} s: {f.verdict.outcome.name}, {len(f.changes)} "
            f"changes, to {msg.checked_until:.9g} s" + (f" ({f.verdict.reason})" if f.verdict.reason else ""))


def update_time(start: float, inner_period: float) -> float:
    """winch_sim's start (s) of a plan with stamp 0, the same float, from its ``start_s`` reply
    (``start``, s, 9 decimals): its next outer-loop update ``segment_start(k) = k *
    inner_period`` (a plan with a stamp starts at the stamp as ``plan_msgs.plan_from_msg``
    converts it)."""
    return round(start / inner_period) * inner_period


def messages_one_line(err: BaseException) -> str:
    """An exception in one line."""
    from .runtime import one_line

    return one_line(err)


def _label(cable: CableState) -> str:
    return "".join(str(int(c)) for c in cable.taut_cables) + f", status {int(cable.status)}"


def _live_state(winch: WinchState, cable: CableState, plan_start: float) -> forecast.LiveState:
    """The state at the end of ``winch``'s segment, certified by ``cable``: winch_sim's controller
    there (its end state, its command, the next segment's number; the plan starting at
    ``plan_start``, s, winch_sim's float), continued by the forecast."""
    o, p = cable.pose.orientation, cable.pose.position
    rot = rotation_from_quaternion(np.array([o.x, o.y, o.z, o.w]), "cable_state pose")
    return forecast.LiveState.after(messages.segment_from_msg(winch), tuple(int(c) - 1 for c in cable.taut_cables),
                                    plan_start, np.array([p.x, p.y, p.z]), rot)


def _keep(store: OrderedDict[int, Any], key: int, msg: Any) -> None:
    store[key] = msg
    while len(store) > KEPT:
        store.popitem(last=False)
