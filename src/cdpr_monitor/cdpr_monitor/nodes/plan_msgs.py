"""A planner's ``trajectory_msgs/MultiDOFJointTrajectory`` as a desired platform trajectory.

The message (one joint: the platform, named ``joint``, default ``platform``):

* ``header.stamp``: the plan's start, s, simulated time (the time of ``winch_sim``'s ``/clock``);
  zero = as soon as possible (:func:`plan_from_msg` returns ``start`` None);
  ``header.frame_id``: ``world`` or empty (taken as ``world``);
* ``joint_names``: exactly ``[joint]``;
* ``points[i].time_from_start``: s from the plan's start, >= 0 and increasing, at least two points;
  before the first point's time the plan's pose is the first point's;
* ``points[i].transforms[0]``: the platform frame's pose, world frame: ``translation`` (m) and
  ``rotation`` (unit quaternion x, y, z, w; norm 1 within
  :data:`~cdpr_monitor.waypoints.UNIT_QUATERNION_TOLERANCE`);
* ``points[i].velocities[0]`` (optional: on every point or on none; zero when absent):
  ``linear`` m/s, world frame; ``angular`` rad/s, **world frame** (the frame of the Twist, as its
  linear part), turned into the platform frame (``R_i^T w``) that
  :class:`~cdpr_monitor.waypoints.WaypointTrajectory` takes;
* ``points[i].accelerations[0]`` (optional, every point or none): ``linear`` m/s^2, world
  frame; ``angular`` is not used: the orientation interpolation sets the angular acceleration
  (zero at the waypoints), and :func:`plan_from_msg` says so in its notes when one is non-zero.

Between the points: :class:`~cdpr_monitor.waypoints.WaypointTrajectory` (quintic Hermite in
position, continuous body angular velocity in orientation).  :func:`trajectory_from_msg` is the
conversion alone (the CheckTrajectory action's goal can use it too); anything wrong raises
:class:`PlanMessageError` naming the field.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from ..waypoints import WaypointsError, WaypointTrajectory, rotation_from_quaternion

__all__ = ["DEFAULT_JOINT", "PlanMessage", "PlanMessageError", "plan_from_msg", "stamp_seconds",
           "trajectory_from_msg"]

DEFAULT_JOINT = "platform"
FRAMES = ("", "world")  # header.frame_id accepted ('' = world)


class PlanMessageError(ValueError):
    """A MultiDOFJointTrajectory that is no platform trajectory (the message names the field)."""


class PlanMessage(NamedTuple):
    """A converted plan: its trajectory (``tau`` s from its start), its start (s, simulated
    time; None = as soon as possible: a zero stamp) and notes on what was not used."""

    trajectory: WaypointTrajectory
    start: float | None
    notes: tuple[str, ...]


def stamp_seconds(stamp: Any) -> float:
    """A builtin_interfaces Time or Duration in s."""
    return int(stamp.sec) + int(stamp.nanosec) * 1e-9


def _vector(v: Any, what: str) -> np.ndarray:
    out = np.array([float(v.x), float(v.y), float(v.z)])
    if not np.all(np.isfinite(out)):
        raise PlanMessageError(f"{what} ({out[0]:g}, {out[1]:g}, {out[2]:g}) is not finite")
    return out


def _twists(points: Any, field: str) -> list[Any] | None:
    """The first twist of every point's ``field`` (velocities, accelerations), or None when no
    point has any; PlanMessageError for more than one, or for some points only."""
    counts = [len(getattr(p, field)) for p in points]
    if not any(counts):
        return None
    for i, c in enumerate(counts):
        if c != 1:
            raise PlanMessageError(f"points[{i}].{field}: {c} given, expected 1 (the platform), on every point "
                                   f"or on none ({sum(1 for x in counts if x)} of {len(counts)} points have one)")
    return [getattr(p, field)[0] for p in points]


def _convert(msg: Any, joint: str) -> tuple[WaypointTrajectory, list[str]]:
    names = list(msg.joint_names)
    if names != [joint]:
        raise PlanMessageError(f"joint_names {names}: expected the one joint {joint!r}, the platform's")
    frame = str(msg.header.frame_id)
    if frame not in FRAMES:
        raise PlanMessageError(f"header.frame_id {frame!r}: expected 'world' (or empty)")
    points = list(msg.points)
    if len(points) < 2:
        raise PlanMessageError(f"points: {len(points)} given, at least 2 needed")
    times = np.empty(len(points))
    positions = np.empty((len(points), 3))
    rotations = np.empty((len(points), 3, 3))
    for i, p in enumerate(points):
        times[i] = stamp_seconds(p.time_from_start)
        if times[i] < 0.0:
            raise PlanMessageError(f"points[{i}].time_from_start {times[i]:.9g} s is negative")
        if i and not times[i] > times[i - 1]:
            raise PlanMessageError(f"points[{i}].time_from_start {times[i]:.9g} s is not after points[{i - 1}]'s "
                                   f"{times[i - 1]:.9g} s (times must increase)")
        if len(p.transforms) != 1:
            raise PlanMessageError(f"points[{i}].transforms: {len(p.transforms)} given, expected 1 (the platform)")
        tf = p.transforms[0]
        positions[i] = _vector(tf.translation, f"points[{i}].transforms[0].translation")
        q = tf.rotation
        try:
            rotations[i] = rotation_from_quaternion(np.array([q.x, q.y, q.z, q.w]),
                                                    f"points[{i}].transforms[0].rotation")
        except WaypointsError as err:
            raise PlanMessageError(str(err)) from None
    notes: list[str] = []
    velocities = angular = accelerations = None
    twists = _twists(points, "velocities")
    if twists is not None:
        velocities = np.array([_vector(tw.linear, f"points[{i}].velocities[0].linear") for i, tw in enumerate(twists)])
        world = [_vector(tw.angular, f"points[{i}].velocities[0].angular") for i, tw in enumerate(twists)]
        angular = np.array([rotations[i].T @ w for i, w in enumerate(world)])  # world -> platform frame
    twists = _twists(points, "accelerations")
    if twists is not None:
        accelerations = np.array([_vector(tw.linear, f"points[{i}].accelerations[0].linear")
                                  for i, tw in enumerate(twists)])
        used = [i for i, tw in enumerate(twists)
                if np.any(_vector(tw.angular, f"points[{i}].accelerations[0].angular") != 0.0)]
        if used:
            notes.append(f"angular accelerations of {len(used)} point(s) not used (from points[{used[0]}]): the "
                         "orientation interpolation sets them")
    try:
        traj = WaypointTrajectory.through(times, positions, rotations, velocities=velocities,
                                          accelerations=accelerations, angular_velocities=angular)
    except WaypointsError as err:  # what the checks above did not catch (a singular Jacobian)
        raise PlanMessageError(f"points: {err}") from None
    return traj, notes


def trajectory_from_msg(msg: Any, joint: str = DEFAULT_JOINT) -> WaypointTrajectory:
    """The desired trajectory of a ``trajectory_msgs/MultiDOFJointTrajectory`` (time 0 = the
    plan's start; see the module docstring); :class:`PlanMessageError` naming the field if it is
    not one."""
    return _convert(msg, joint)[0]


def plan_from_msg(msg: Any, joint: str = DEFAULT_JOINT) -> PlanMessage:
    """:func:`trajectory_from_msg`, with the start (``header.stamp``, s; None when zero) and the
    notes on what is not used."""
    traj, notes = _convert(msg, joint)
    start = stamp_seconds(msg.header.stamp)
    if not math.isfinite(start) or start < 0.0:
        raise PlanMessageError(f"header.stamp {start:.9g} s: not a time")
    return PlanMessage(traj, start if start > 0.0 else None, tuple(notes))
