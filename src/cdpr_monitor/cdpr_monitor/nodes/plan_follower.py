"""winch_sim's plans from a planner (``trajectory_source: topic``): the subscription to
``planned_trajectory``, the replies on ``plan_status`` and ``/diagnostics``.

Each ``trajectory_msgs/MultiDOFJointTrajectory`` received is converted
(:func:`~cdpr_monitor.nodes.plan_msgs.plan_from_msg`), checked against the robot's cable length
range and speed (:func:`~cdpr_monitor.plan.check_cable_lengths`) and given to the
:class:`~cdpr_monitor.plan.PlanSequence` the winch controller follows, which accepts it only if
it starts in the simulation's future and continues the desired pose.  The outcome, accepted
or refused with the reason, is one ``diagnostic_msgs/DiagnosticStatus`` on ``plan_status``
(RELIABLE, TRANSIENT_LOCAL, KEEP_LAST(:data:`STATUS_DEPTH`)) and on ``/diagnostics``, and one
log line (INFO accepted, WARN accepted with a note, ERROR refused).  So are the start of the
hold (at construction), and each plan's start and end as the simulation passes them.
"""

from __future__ import annotations

import contextlib
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from trajectory_msgs.msg import MultiDOFJointTrajectory

from ..kinematics import quaternion_from_rotation
from ..plan import Plan, PlanError, PlanSequence, check_cable_lengths
from . import common
from .plan_msgs import PlanMessageError, plan_from_msg

__all__ = ["PLAN_QOS_DEPTH", "STATUS_DEPTH", "TOPIC_PLAN", "TOPIC_PLAN_STATUS", "PlanFollower", "plan_qos"]

TOPIC_PLAN = "planned_trajectory"
TOPIC_PLAN_STATUS = "plan_status"
PLAN_QOS_DEPTH = 10  # plans kept by winch_sim's reader until taken (a planner's burst is taken in order)
STATUS_DEPTH = 100  # plan_status messages a late subscriber gets

_LEVELS = {"OK": DiagnosticStatus.OK, "WARN": DiagnosticStatus.WARN, "ERROR": DiagnosticStatus.ERROR}


def plan_qos(depth: int = 1) -> QoSProfile:
    """A planner's latch: RELIABLE, KEEP_LAST(depth), TRANSIENT_LOCAL (what a planner should
    publish with, depth 1: a winch_sim started later still gets the last plan; winch_sim
    subscribes with the same policies, depth :data:`PLAN_QOS_DEPTH`)."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def _pose_text(position: np.ndarray, rotation: np.ndarray) -> str:
    x, y, z, w = quaternion_from_rotation(rotation)
    p = ", ".join(f"{v:.6g}" for v in position)
    return f"({p}) m, quaternion ({x:.6g}, {y:.6g}, {z:.6g}, {w:.6g})"


def _jump(x: float) -> str:
    return f"{x if abs(x) >= 1e-12 else 0.0:.3g}"


class PlanFollower:
    """The plans of ``node`` (winch_sim): ``controller`` (its WinchController) is given a
    :class:`PlanSequence` holding ``hold`` (position, rotation) until the first plan.

    ``generated()``: the number of winch segments generated so far (the simulated time up to
    which the desired trajectory is used follows from it); ``run_end``: simulated end of the run
    (s; None: no set end); ``robot``: the robot parameters (``cable_length_range``,
    ``max_cable_speed``); ``model``: its model (inverse kinematics)."""

    def __init__(self, node: Any, controller: Any, model: Any, robot: Any, hold: tuple[np.ndarray, np.ndarray],
                 generated: Any, run_end: float | None, joint: str, position_tolerance: float,
                 orientation_tolerance: float, lock: Any = None) -> None:
        from rclpy.event_handler import SubscriptionEventCallbacks

        self.node = node
        self.lock = contextlib.nullcontext() if lock is None else lock  # held while a plan is taken in
        self.controller = controller
        self.model = model
        self.length_range = tuple(float(v) for v in robot.cable_length_range)
        self.max_speed = float(robot.max_cable_speed)
        self.generated = generated
        self.joint = joint
        self.sequence = PlanSequence(hold[0], hold[1], position_tolerance, orientation_tolerance, run_end)
        controller.trajectory = self.sequence
        self.received = 0
        self.accepted = 0
        self.refused = 0
        self._announced: tuple[str, bool] = ("hold", True)  # (plan in force, its end announced)
        self.status_pub = node.create_publisher(DiagnosticStatus, TOPIC_PLAN_STATUS, common.latched_qos(STATUS_DEPTH))
        self.diagnostics_pub = node.create_publisher(DiagnosticArray, common.TOPIC_DIAGNOSTICS, common.stream_qos())
        self.sub = node.create_subscription(
            MultiDOFJointTrajectory, TOPIC_PLAN, self._on_plan, plan_qos(PLAN_QOS_DEPTH),
            event_callbacks=SubscriptionEventCallbacks(incompatible_qos=self._on_incompatible_qos))
        self._report("OK", "holding", f"holding {_pose_text(*hold)} until a plan arrives on "
                     f"{self.sub.topic_name} (joint {joint!r})", plan=0)

    # -- time -------------------------------------------------------------------------------
    def now(self) -> float:
        """Simulated time (s) up to which the desired trajectory is used: the next outer-loop
        update's (a plan may start there or later)."""
        n = int(self.controller.inner_per_outer)
        k = int(self.generated())
        return float(self.controller.segment_start(-(-k // n) * n))

    # -- callbacks ------------------------------------------------------------------------
    def _on_incompatible_qos(self, info: Any) -> None:
        self.node.get_logger().warning(
            f"a publisher on {self.sub.topic_name} offers QoS incompatible with RELIABLE, TRANSIENT_LOCAL "
            f"(policy {str(info.last_policy_kind).rsplit('POLICY_', 1)[-1].lower()}, {info.total_count} so far): "
            "its plans never arrive; publish "
            "them RELIABLE, TRANSIENT_LOCAL (ros2 topic pub --qos-reliability reliable --qos-durability "
            "transient_local)")

    def _on_plan(self, msg: MultiDOFJointTrajectory) -> None:
        """Convert, check and hand over a plan; refuse it with the reason (holding ``lock``: the
        node may generate segments in another thread)."""
        with self.lock:
            self._take_plan(msg)

    def _take_plan(self, msg: MultiDOFJointTrajectory) -> None:
        self.received += 1
        name = f"plan {self.received}"
        now = self.now()
        self.sequence.prune(now)
        try:
            converted = plan_from_msg(msg, self.joint)
            start = now if converted.start is None else converted.start
            plan = Plan(start, converted.trajectory, name)
            check_cable_lengths(self.model, converted.trajectory, self.length_range, self.max_speed,  # type: ignore[arg-type]
                                float(self.controller.outer_period))
            acc = self.sequence.replace(plan, now)
        except (PlanMessageError, PlanError) as err:
            self.refused += 1
            reason = err.reason if isinstance(err, PlanError) else str(err)
            self._report("ERROR", "refused", f"{name} refused: {reason}; {self.sequence.schedule(now)}",
                         plan=self.received, stamp_s=f"{common.seconds(msg.header.stamp):.9f}", reason=reason,
                         simulated_time_s=f"{now:.9f}")
            return
        self.accepted += 1
        notes = list(converted.notes)
        if acc.cut:
            notes.append(f"the run ends at {self.sequence.run_end:.9g} s, before the plan's end")
        if acc.superseded:
            notes.append(f"supersedes {', '.join(acc.superseded)} (not started)")
        points = len(converted.trajectory.times)
        self._report(
            "WARN" if converted.notes or acc.cut else "OK", "accepted",
            f"{name} accepted: {points} points, from {acc.start:.9g} s to {acc.end:.9g} s (simulated), takes over "
            f"from {acc.replaced} with a jump of {_jump(acc.position_jump)} m and {_jump(acc.orientation_jump)} rad"
            + "".join(f"; {n}" for n in notes),
            plan=self.received, stamp_s=f"{common.seconds(msg.header.stamp):.9f}", start_s=f"{acc.start:.9f}",
            end_s=f"{acc.end:.9f}", points=points, position_jump_m=f"{acc.position_jump:.9g}",
            orientation_jump_rad=f"{acc.orientation_jump:.9g}", replaces=acc.replaced,
            superseded=", ".join(acc.superseded), notes="; ".join(notes), simulated_time_s=f"{now:.9f}")

    def progress(self) -> None:
        """Announce the start and the end of the plan in force as the simulation passes them
        (call after publishing segments)."""
        t = self.controller.segment_start(int(self.generated()))
        plan = self.sequence.plan_at(t)
        if plan.name != self._announced[0]:
            self._announced = (plan.name, False)
            self._report("OK", "started", f"{plan.name} started at {plan.start:.9g} s (simulated)",
                         plan=plan.name.removeprefix("plan "), start_s=f"{plan.start:.9f}", end_s=f"{plan.end:.9f}")
        if not self._announced[1] and t >= plan.end:
            self._announced = (plan.name, True)
            position, rotation = plan.trajectory.pose(plan.trajectory.duration)
            self._report("OK", "ended", f"{plan.name} ended at {plan.end:.9g} s (simulated): holding its last pose "
                         f"{_pose_text(position, rotation)}", plan=plan.name.removeprefix("plan "),
                         end_s=f"{plan.end:.9f}")

    # -- replies ----------------------------------------------------------------------------
    def _report(self, level: str, event: str, message: str, **values: object) -> None:
        status = DiagnosticStatus(
            level=_LEVELS[level], name=f"{self.node.get_fully_qualified_name()}: plans", message=message,
            hardware_id="winch_sim",
            values=[KeyValue(key="event", value=event)]
            + [KeyValue(key=k, value=str(v)) for k, v in values.items()]
            + [KeyValue(key=k, value=str(v)) for k, v in (("plans_received", self.received),
                                                        ("plans_accepted", self.accepted),
                                                        ("plans_refused", self.refused))])
        self.status_pub.publish(status)
        self.diagnostics_pub.publish(common.diagnostic_array(self.node, status))
        log = self.node.get_logger()  # one call site per severity (rclpy refuses a site that changes it)
        if level == "ERROR":
            log.error(message)
        elif level == "WARN":
            log.warning(message)
        else:
            log.info(message)

