"""Desired platform trajectories: the paper's test circle (section III) and the trajectories
of the trajectory files' other kinds (docs/trajectories.md).

A trajectory maps a time t (s) to the desired pose of the platform frame:
position (m, world frame) and rotation matrix (platform to world).
:func:`trajectory_from_params` builds the trajectory of a trajectory file's ``trajectory:``
section, whatever its kind; :func:`check_start` says how far a trajectory starts from a pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

from .kinematics import rotation_from_rpy
from .waypoints import rotation_log

if TYPE_CHECKING:
    from .params import RobotParams, TrajectoryParams

__all__ = [
    "DEFAULT_START_ANGLE_TOLERANCE",
    "CircleTrajectory",
    "PlannedTrajectory",
    "StartCheck",
    "StartError",
    "Trajectory",
    "check_start",
    "trajectory_from_params",
]


class Trajectory(Protocol):
    """What the controller needs of a desired trajectory (:class:`CircleTrajectory`, the
    sweep's random ``FourierTrajectory``)."""

    def pose(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Desired (position (3,), m, world frame; rotation (3, 3), platform to world) at
        time ``t`` (s)."""
        ...


class PlannedTrajectory(Trajectory, Protocol):
    """A trajectory with its end: what :func:`trajectory_from_params` returns
    (:class:`CircleTrajectory`, :class:`~cdpr_monitor.waypoints.WaypointTrajectory`, a CASPR
    trajectory); the pose stays at its end point after ``duration``."""

    @property
    def duration(self) -> float:
        """Time of the trajectory's end, s from its start."""
        ...


@dataclass(frozen=True)
class CircleTrajectory:
    """Constant-speed circle in a horizontal plane with constant orientation.

    ``position(t) = centre + radius (cos a(t), sin a(t), 0)`` with
    ``a(t) = start_angle + 2 pi min(t, duration) / duration``: one full turn in
    ``duration`` seconds, then the pose stays at the end point.
    """

    centre: np.ndarray
    radius: float
    duration: float
    start_angle: float
    rotation: np.ndarray

    @classmethod
    def from_params(cls, traj: TrajectoryParams) -> CircleTrajectory:
        """The circle of a trajectory file (``kind: circle``); ``ValueError`` for another kind."""
        if traj.kind != "circle":
            raise ValueError(f"unsupported trajectory kind {traj.kind!r}")
        return cls(
            centre=np.asarray(traj.centre, dtype=np.float64),
            radius=float(traj.radius),
            duration=float(traj.duration),
            start_angle=float(traj.start_angle),
            rotation=rotation_from_rpy(traj.orientation_rpy),
        )

    def pose(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Desired (position, rotation) at time t (s)."""
        tc = min(max(t, 0.0), self.duration)
        a = self.start_angle + 2.0 * math.pi * tc / self.duration
        p = self.centre + self.radius * np.array([math.cos(a), math.sin(a), 0.0])
        return p, self.rotation


def trajectory_from_params(traj: TrajectoryParams, robot: RobotParams | None = None) -> PlannedTrajectory:
    """The trajectory of a trajectory file's ``trajectory:`` section (any kind, see
    docs/trajectories.md): ``circle``: :class:`CircleTrajectory` (the certificates of the
    paper's case stay bit for bit those of the circle); ``waypoints`` and ``csv``: the
    :class:`~cdpr_monitor.waypoints.WaypointTrajectory` through the file's points
    (:meth:`~cdpr_monitor.posetable.PoseTable.trajectory`); ``caspr``: what
    ``cdpr_monitor.caspr.load_caspr_trajectory`` read when the file was loaded.

    With ``robot``, the poses are first checked against its cable length range
    (:func:`~cdpr_monitor.params.check_trajectory_range`: ``ParamsError`` naming the point and
    the cable).  ``ValueError`` for a kind this function does not know.
    """
    if robot is not None:
        from .params import check_trajectory_range

        check_trajectory_range(traj, robot)
    if traj.kind == "circle":
        return CircleTrajectory.from_params(traj)
    if traj.kind in ("waypoints", "csv") and traj.table is not None:
        return traj.table.trajectory(traj.derivatives or "given")
    if traj.kind == "caspr" and traj.loaded is not None:
        loaded: PlannedTrajectory = traj.loaded
        return loaded
    raise ValueError(f"{traj.path}: trajectory kind {traj.kind!r}: no trajectory to build "
                     "(load the file with cdpr_monitor.params.load_trajectory)")


#: Default rotation tolerance of :func:`check_start`, rad (0.57 deg).
DEFAULT_START_ANGLE_TOLERANCE = 0.01


class StartError(ValueError):
    """A trajectory that starts farther from the current pose than the tolerance (the message
    says how far and what is assumed)."""


@dataclass(frozen=True)
class StartCheck:
    """How far a trajectory's first pose (``pose(0)``) is from a current pose.

    ``distance``: |p(0) - p_current|, m; ``angle``: the rotation angle of
    ``R_current^T R(0)``, rad; ``within``: both within their tolerances (``tolerance`` m,
    ``angle_tolerance`` rad); ``message``: one line saying so and what is assumed."""

    distance: float
    angle: float
    tolerance: float
    angle_tolerance: float
    within: bool
    message: str

    def require(self) -> StartCheck:
        """This check if ``within``, else :class:`StartError` with ``message``."""
        if not self.within:
            raise StartError(self.message)
        return self


def check_start(
    trajectory: Trajectory,
    current_position: np.ndarray,
    current_rotation: np.ndarray,
    tolerance: float,
    angle_tolerance: float = DEFAULT_START_ANGLE_TOLERANCE,
) -> StartCheck:
    """How far ``trajectory`` starts from the current pose (position m, world frame; rotation
    platform to world), for a plan or a forecast that starts from the live state.

    Returns a :class:`StartCheck` (``.require()`` raises :class:`StartError` when the start is
    not within the tolerances).  What is assumed, and said in the message: a plan starts at
    its first pose ``pose(0)`` (the controller's first lengths are its inverse-kinematics
    lengths, as ``runner.build`` does), so within the tolerances the platform is taken to be
    there, the difference being left to the controller; beyond them it is not (a plan from
    there would first have to move the platform to its start).
    """
    if not (math.isfinite(tolerance) and tolerance >= 0.0 and math.isfinite(angle_tolerance)
            and angle_tolerance >= 0.0):
        raise ValueError(f"check_start: tolerances {tolerance!r} m and {angle_tolerance!r} rad: expected "
                         "finite numbers >= 0")
    p_now = np.asarray(current_position, dtype=np.float64)
    r_now = np.asarray(current_rotation, dtype=np.float64)
    if p_now.shape != (3,) or r_now.shape != (3, 3) or not (np.all(np.isfinite(p_now)) and np.all(np.isfinite(r_now))):
        raise ValueError(f"check_start: current pose: expected a finite position (3,) and rotation (3, 3), got "
                         f"shapes {p_now.shape} and {r_now.shape}")
    p0, r0 = trajectory.pose(0.0)
    p0 = np.asarray(p0, dtype=np.float64)
    distance = float(np.linalg.norm(p0 - p_now))
    angle = float(np.linalg.norm(rotation_log(r_now.T @ np.asarray(r0, dtype=np.float64))))
    within = distance <= tolerance and angle <= angle_tolerance
    where = (f"the trajectory starts at ({p0[0]:.6g}, {p0[1]:.6g}, {p0[2]:.6g}) m, {distance:.3g} m and "
             f"{math.degrees(angle):.3g} deg from the current pose ({p_now[0]:.6g}, {p_now[1]:.6g}, "
             f"{p_now[2]:.6g}) m (tolerance {tolerance:g} m, {math.degrees(angle_tolerance):.3g} deg)")
    if within:
        message = where + ": assumed to start from the current pose (the controller takes up the difference)"
    else:
        message = (where + ": too far; the plan assumes the platform at its first pose at t = 0 "
                   "(move it there first)")
    return StartCheck(distance, angle, float(tolerance), float(angle_tolerance), within, message)
