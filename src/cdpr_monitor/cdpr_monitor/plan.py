"""Plans that replace one another at stated times: the desired trajectory of a controller that
follows a planner (winch_sim with ``trajectory_source: topic``).

A :class:`PlanSequence` starts as a hold (the platform still at a given pose) and takes plans:
each is a trajectory (``pose(tau)`` for ``tau`` s from the plan's start, e.g. a
:class:`~cdpr_monitor.waypoints.WaypointTrajectory`) and a start time ``T`` (s, the
controller's simulated time).  ``pose(t)`` is the pose of the last plan that started at or
before ``t``, at ``t - T``; a plan that has ended holds its last pose (the waypoint
trajectory's), and before the first plan the hold's pose is the desired one.

:meth:`PlanSequence.replace` accepts a plan only if

* it starts no earlier than ``now`` (the simulated time up to which the desired trajectory has
  already been used: a plan cannot change what the controller has already commanded);
* it starts before the run's end, when the run has one;
* the desired pose is continuous at its start: its pose at ``tau = 0`` is within
  ``position_tolerance`` (m, Euclidean distance) and ``orientation_tolerance`` (rad, the angle of
  the relative rotation) of the pose the sequence had at ``T`` (so a jump is refused).

Plans that had not started at ``T`` and would start at or after it are superseded (dropped).
A refused plan changes nothing: :class:`PlanError` says why.  Only the pose is checked for
continuity, not its derivatives: a plan that starts moving at once from a hold has a kink in
the desired velocity, which the controller follows as any step of its set point.

:func:`check_cable_lengths` samples a plan's inverse-kinematics cable lengths against the
robot's plausible range and cable speed (a plausibility check of the plan, not a certificate:
the certifier proves what the winch segments that follow do).

Nothing here is ROS: the conversion of a ``trajectory_msgs/MultiDOFJointTrajectory`` is
``cdpr_monitor.nodes.plan_msgs``.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numpy as np

from .kinematics import inverse_kinematics
from .model import Model
from .waypoints import rotation_log

__all__ = [
    "Acceptance",
    "Hold",
    "Plan",
    "PlanError",
    "PlanSequence",
    "PlanTrajectory",
    "check_cable_lengths",
    "pose_distance",
]

#: s: a start this close before ``now`` is taken as ``now`` (a stamp has nanosecond resolution)
TIME_TOLERANCE = 1e-9


class PlanError(ValueError):
    """A plan refused: ``reason`` says why (the field, the time, the jump) and ``plan`` names
    the plan ('' where the check does not know it); the message is ``"{plan}: {reason}"``, or
    the reason alone."""

    def __init__(self, reason: str, plan: str = "") -> None:
        super().__init__(f"{plan}: {reason}" if plan else reason)
        self.reason = reason
        self.plan = plan


class PlanTrajectory(Protocol):
    """What a plan's trajectory provides: ``pose(tau)`` (position (3,), m, world frame;
    rotation (3, 3), platform to world) at ``tau`` s from the plan's start, and ``duration``
    (s: the plan's pose is constant after it)."""

    def pose(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The pose at ``t`` s from the plan's start."""
        ...

    @property
    def duration(self) -> float:
        """The time of its last pose, s from the plan's start."""
        ...


@dataclass(frozen=True)
class Hold:
    """The platform still at ``position`` (3,), m, world frame, and ``rotation`` (3, 3),
    platform to world: a trajectory of duration 0."""

    position: np.ndarray
    rotation: np.ndarray

    @property
    def duration(self) -> float:
        """0 s: a hold is its pose at every time."""
        return 0.0

    def pose(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The held pose, whatever ``t`` (s)."""
        del t  # the same pose at every time
        return self.position, self.rotation


@dataclass(frozen=True)
class Plan:
    """A trajectory started at ``start`` (s, simulated time); ``name`` names it in messages
    (e.g. ``plan 3``)."""

    start: float
    trajectory: PlanTrajectory
    name: str = "plan"

    @property
    def end(self) -> float:
        """Simulated time (s) of the plan's last pose."""
        return self.start + float(self.trajectory.duration)

    def pose(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The desired pose at simulated time ``t`` (s): the trajectory's at ``t - start`` (the
        initial hold's, start -inf: its pose), as :meth:`PlanSequence.pose` evaluates it (a
        forecast that continues winch_sim's controller uses the same arithmetic)."""
        return self.trajectory.pose(t - self.start if self.start > -math.inf else 0.0)


class Acceptance(NamedTuple):
    """What :meth:`PlanSequence.replace` did with an accepted plan."""

    start: float  # s, simulated time at which it takes over
    end: float  # s, simulated time of its last pose
    position_jump: float  # m, distance between its first pose and the sequence's pose at its start
    orientation_jump: float  # rad, angle between the two orientations
    replaced: str  # the plan it takes over from at its start (the hold: "hold")
    superseded: tuple[str, ...]  # plans not started yet that it dropped
    cut: bool  # the run ends before the plan does


def pose_distance(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]) -> tuple[float, float]:
    """(distance, m, between the positions; angle, rad, of the rotation from ``a``'s
    orientation to ``b``'s) of two poses (position (3,), rotation (3, 3))."""
    dp = float(np.linalg.norm(np.asarray(b[0], dtype=np.float64) - np.asarray(a[0], dtype=np.float64)))
    rel = np.asarray(a[1], dtype=np.float64).T @ np.asarray(b[1], dtype=np.float64)
    return dp, float(np.linalg.norm(rotation_log(rel)))


def _g(x: float) -> str:
    """A jump for messages: 6 significant digits, below 1e-12 (rounding) shown as 0."""
    return f"{x if abs(x) >= 1e-12 else 0.0:.6g}"


class PlanSequence:
    """The desired trajectory of a controller that takes plans (see the module docstring).

    ``position`` (3,), m, world frame, and ``rotation`` (3, 3), platform to world: the pose held
    before the first plan; ``position_tolerance`` (m) and ``orientation_tolerance`` (rad): the
    largest jump of the desired pose accepted at a plan's start; ``run_end`` (s, simulated time,
    or None for a run without a set end): no plan may start at or after it."""

    def __init__(
        self,
        position: np.ndarray,
        rotation: np.ndarray,
        position_tolerance: float,
        orientation_tolerance: float,
        run_end: float | None = None,
    ) -> None:
        if not (position_tolerance >= 0.0 and orientation_tolerance >= 0.0):
            raise ValueError(f"tolerances {position_tolerance} m, {orientation_tolerance} rad: must be >= 0")
        hold = Hold(np.array(position, dtype=np.float64), np.array(rotation, dtype=np.float64))
        self.position_tolerance = float(position_tolerance)
        self.orientation_tolerance = float(orientation_tolerance)
        self.run_end = run_end
        self._plans: list[Plan] = [Plan(-math.inf, hold, "hold")]
        self._starts: list[float] = [-math.inf]

    @property
    def plans(self) -> tuple[Plan, ...]:
        """The plans in force or to come, by start time (the first is the initial hold, or the
        plan in force when older ones were pruned)."""
        return tuple(self._plans)

    def plan_at(self, t: float) -> Plan:
        """The plan in force at ``t`` (s): the last one started at or before it."""
        return self._plans[bisect.bisect_right(self._starts, t) - 1]

    def pose(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Desired (position (3,), m, world frame; rotation (3, 3), platform to world) at ``t``
        (s, simulated time)."""
        return self.plan_at(t).pose(t)

    def schedule(self, t: float) -> str:
        """The plans in force at ``t`` (s) and after, for messages: ``plan 1 continues, then
        plan 2 from 0.3 s``."""
        i = bisect.bisect_right(self._starts, t) - 1
        later = [f"{p.name} from {p.start:.9g} s" for p in self._plans[i + 1:]]
        return f"{self._plans[i].name} continues" + (f", then {', '.join(later)}" if later else "")

    def replace(self, plan: Plan, now: float) -> Acceptance:
        """Let ``plan`` take over at ``plan.start``; ``now`` (s): the simulated time up to which
        the desired trajectory has been used.  :class:`PlanError` (nothing changed) if it starts
        in the past, at or after the run's end, or with a jump of the desired pose."""
        start = float(plan.start)
        if not math.isfinite(start):
            raise PlanError(f"start time {start} s is not finite", plan.name)
        if start < now - TIME_TOLERANCE:
            raise PlanError(f"starts at {start:.9g} s, in the past of the simulation (now {now:.9g} s: "
                            "the desired trajectory up to then is already commanded)", plan.name)
        if self.run_end is not None and start >= self.run_end:
            raise PlanError(f"starts at {start:.9g} s, at or after the run's end ({self.run_end:.9g} s)", plan.name)
        keep = bisect.bisect_left(self._starts, start)  # plans starting at or after `start` are superseded
        if keep == 0:
            raise PlanError(f"starts at {start:.9g} s, before every plan still known "
                            f"(from {self._starts[0]:.9g} s)", plan.name)
        before = self._plans[keep - 1]
        running = before.trajectory.pose(start - before.start if before.start > -math.inf else 0.0)
        dp, da = pose_distance(running, plan.trajectory.pose(0.0))
        if not (dp <= self.position_tolerance and da <= self.orientation_tolerance):
            raise PlanError(
                f"its first pose jumps {_g(dp)} m and {_g(da)} rad from the desired pose of "
                f"{before.name} at its start {start:.9g} s (tolerances {self.position_tolerance:g} m, "
                f"{self.orientation_tolerance:g} rad)", plan.name)
        superseded = tuple(p.name for p in self._plans[keep:])
        del self._plans[keep:], self._starts[keep:]
        self._plans.append(plan)
        self._starts.append(start)
        return Acceptance(start, plan.end, dp, da, before.name, superseded,
                          self.run_end is not None and plan.end > self.run_end)

    def prune(self, t: float) -> None:
        """Forget the plans that no time at or after ``t`` (s) uses any more."""
        i = bisect.bisect_right(self._starts, t) - 1
        if i > 0:
            del self._plans[:i], self._starts[:i]


def check_cable_lengths(
    model: Model,
    trajectory: PlanTrajectory,
    length_range: tuple[float, float],
    max_speed: float,
    step: float,
    max_samples: int = 2_000,
) -> None:
    """:class:`PlanError` if the inverse-kinematics cable lengths of ``trajectory`` (sampled every
    ``step`` s, or coarser so that there are at most ``max_samples`` + 1 samples (about 0.1-0.3
    ms each: the check of a 2000-sample plan takes 0.2-0.6 s), from 0 to its
    duration, both included) leave the robot's plausible range
    ``length_range`` (m, min exclusive, max inclusive, as the certifier's plausibility check), or
    if their speed between two samples exceeds ``max_speed`` (m/s).  A sampled check of the plan's
    plausibility: it is not a bound between samples."""
    if not step > 0.0:
        raise ValueError(f"step {step} s: must be > 0")
    duration = float(trajectory.duration)
    n = max(1, min(max_samples, math.ceil(duration / step)))
    step = max(step, duration / n)
    times = [min(duration, i * step) for i in range(n + 1)]
    lo, hi = length_range
    last: np.ndarray | None = None
    for i, tau in enumerate(times):
        lengths = inverse_kinematics(model, *trajectory.pose(tau))
        bad = np.flatnonzero(~((lengths > lo) & (lengths <= hi)))
        if bad.size:
            k = int(bad[0])
            raise PlanError(f"at {tau:.6g} s of the plan, cable {k + 1}'s length {lengths[k]:.6g} m is outside the "
                            f"robot's cable_length_range ({lo:g}, {hi:g}] m")
        if last is not None and tau > times[i - 1]:
            speed = np.abs(lengths - last) / (tau - times[i - 1])
            k = int(np.argmax(speed))
            if speed[k] > max_speed:
                raise PlanError(f"between {times[i - 1]:.6g} s and {tau:.6g} s of the plan, cable {k + 1} moves at "
                                f"{speed[k]:.6g} m/s, above the robot's max_cable_speed {max_speed:g} m/s")
        last = lengths
