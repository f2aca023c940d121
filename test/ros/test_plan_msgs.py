"""cdpr_monitor.nodes.plan_msgs: a trajectory_msgs/MultiDOFJointTrajectory as the platform's
desired trajectory, and the refusal of every message that is not one (field named)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from geometry_msgs.msg import Transform, Twist
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from cdpr_monitor.nodes.plan_msgs import PlanMessageError, plan_from_msg, trajectory_from_msg
from cdpr_monitor.waypoints import rotation_from_quaternion


def _point(t: float, xyz: tuple[float, float, float], q: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0),
           velocity: tuple[tuple[float, ...], tuple[float, ...]] | None = None,
           acceleration: tuple[tuple[float, ...], tuple[float, ...]] | None = None) -> MultiDOFJointTrajectoryPoint:
    p = MultiDOFJointTrajectoryPoint()
    tf = Transform()
    tf.translation.x, tf.translation.y, tf.translation.z = xyz
    tf.rotation.x, tf.rotation.y, tf.rotation.z, tf.rotation.w = q
    p.transforms = [tf]
    for given, field in ((velocity, "velocities"), (acceleration, "accelerations")):
        if given is not None:
            tw = Twist()
            tw.linear.x, tw.linear.y, tw.linear.z = given[0]
            tw.angular.x, tw.angular.y, tw.angular.z = given[1]
            setattr(p, field, [tw])
    p.time_from_start.sec = int(t)
    p.time_from_start.nanosec = round((t - int(t)) * 1e9)
    return p


def _msg(points: list[MultiDOFJointTrajectoryPoint], joint: str = "platform", stamp: float = 0.0
         ) -> MultiDOFJointTrajectory:
    m = MultiDOFJointTrajectory()
    m.header.frame_id = "world"
    m.header.stamp.sec = int(stamp)
    m.header.stamp.nanosec = round((stamp - int(stamp)) * 1e9)
    m.joint_names = [joint]
    m.points = points
    return m


QZ90 = (0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4))


def test_two_points_give_the_waypoint_trajectory() -> None:
    msg = _msg([_point(0.0, (1.0, 0.0, 2.0)), _point(2.5, (1.0, 0.5, 2.0), QZ90)], stamp=3.25)
    plan = plan_from_msg(msg)
    traj = plan.trajectory
    assert plan.start == 3.25 and plan.notes == ()
    assert traj.duration == 2.5
    p0, r0 = traj.pose(0.0)
    p1, r1 = traj.pose(2.5)
    assert np.array_equal(p0, [1.0, 0.0, 2.0]) and np.allclose(r0, np.eye(3))
    assert np.allclose(p1, [1.0, 0.5, 2.0], atol=1e-15)
    assert np.allclose(r1, [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], atol=1e-15)
    # zero velocities and accelerations at both ends: a straight line with the start-stop law
    assert np.allclose(traj.pose(1.25)[0], [1.0, 0.25, 2.0], atol=1e-15)
    assert plan_from_msg(_msg(msg.points)).start is None  # stamp zero: as soon as possible
    assert trajectory_from_msg(msg).duration == 2.5


def test_velocities_linear_and_angular_in_the_world_frame() -> None:
    """The angular velocity is given in the world frame and reaches the trajectory (whose
    angular velocities are in the platform frame) as R^T w."""
    w_world = (0.0, 0.3, 0.0)  # about world y; the platform at the middle point is turned 90 deg about z
    msg = _msg([_point(0.0, (1.0, 0.0, 2.0)),
                _point(1.0, (1.0, 0.1, 2.0), QZ90, velocity=((0.0, 0.2, 0.0), w_world)),
                _point(2.0, (1.0, 0.2, 2.0), QZ90)])
    with pytest.raises(PlanMessageError, match=r"points\[0\]\.velocities: 0 given, expected 1 .* on every point or "
                       r"on none \(1 of 3 points have one\)"):
        plan_from_msg(msg)
    for p in (msg.points[0], msg.points[2]):
        p.velocities = [Twist()]
    traj = trajectory_from_msg(msg)
    lin, ang = traj.velocity(1.0)
    assert np.allclose(lin, [0.0, 0.2, 0.0], atol=1e-15)
    r = rotation_from_quaternion(np.array(QZ90))
    assert np.allclose(ang, r.T @ np.array(w_world), atol=1e-12)
    assert np.allclose(ang, [0.3, 0.0, 0.0], atol=1e-12)  # world y is the turned platform's x


def test_angular_accelerations_are_not_used_and_say_so() -> None:
    msg = _msg([_point(0.0, (1.0, 0.0, 2.0), acceleration=((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))),
                _point(1.0, (1.0, 0.1, 2.0), acceleration=((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)))])
    plan = plan_from_msg(msg)
    assert plan.notes == ("angular accelerations of 1 point(s) not used (from points[1]): the orientation "
                          "interpolation sets them",)


@pytest.mark.parametrize(("change", "error"), [
    (lambda m: setattr(m, "points", []), r"points: 0 given, at least 2 needed"),
    (lambda m: setattr(m, "points", m.points[:1]), r"points: 1 given, at least 2 needed"),
    (lambda m: setattr(m, "joint_names", ["base"]), r"joint_names \['base'\]: expected the one joint 'platform'"),
    (lambda m: setattr(m, "joint_names", ["platform", "gripper"]), r"joint_names \['platform', 'gripper'\]"),
    (lambda m: setattr(m, "joint_names", []), r"joint_names \[\]"),
    (lambda m: setattr(m.header, "frame_id", "map"), r"header\.frame_id 'map': expected 'world'"),
    (lambda m: setattr(m.points[1].transforms[0].translation, "y", math.nan),
     r"points\[1\]\.transforms\[0\]\.translation \(1, nan, 2\) is not finite"),
    (lambda m: setattr(m.points[1].transforms[0].translation, "z", math.inf), r"translation .* is not finite"),
    (lambda m: setattr(m.points[0].transforms[0].rotation, "w", 0.9),
     r"points\[0\]\.transforms\[0\]\.rotation \(0, 0, 0, 0\.9\) is not of unit norm \(norm 0\.9\)"),
    (lambda m: setattr(m.points[0].transforms[0].rotation, "x", math.nan), r"rotation .* is not of unit norm"),
    (lambda m: setattr(m.points[1], "time_from_start", m.points[0].time_from_start),
     r"points\[1\]\.time_from_start 0 s is not after points\[0\]'s 0 s \(times must increase\)"),
    (lambda m: setattr(m.points[0].time_from_start, "sec", -1), r"points\[0\]\.time_from_start -1 s is negative"),
    (lambda m: setattr(m.points[1], "transforms", []), r"points\[1\]\.transforms: 0 given, expected 1"),
    (lambda m: setattr(m.points[1], "transforms", m.points[1].transforms * 2), r"points\[1\]\.transforms: 2 given"),
    (lambda m: [setattr(p, "velocities", [Twist(), Twist()]) for p in m.points], r"points\[0\]\.velocities: 2 given"),
    (lambda m: [setattr(p, "velocities", [Twist()]) for p in m.points]
     and setattr(m.points[1].velocities[0].angular, "x", math.nan),
     r"points\[1\]\.velocities\[0\]\.angular \(nan, 0, 0\) is not finite"),
    (lambda m: [setattr(p, "accelerations", [Twist()]) for p in m.points]
     and setattr(m.points[0].accelerations[0].linear, "x", math.inf),
     r"points\[0\]\.accelerations\[0\]\.linear \(inf, 0, 0\) is not finite"),
    (lambda m: setattr(m.header.stamp, "sec", -5), r"header\.stamp -5 s: not a time"),
])
def test_hostile_messages_are_refused_naming_the_field(change: object, error: str) -> None:
    msg = _msg([_point(0.0, (1.0, 0.0, 2.0)), _point(1.0, (1.0, 0.1, 2.0))])
    change(msg)  # type: ignore[operator]
    with pytest.raises(PlanMessageError, match=error):
        plan_from_msg(msg)


def test_another_joint_name_when_told() -> None:
    msg = _msg([_point(0.0, (1.0, 0.0, 2.0)), _point(1.0, (1.0, 0.1, 2.0))], joint="end_effector")
    assert trajectory_from_msg(msg, joint="end_effector").duration == 1.0
    with pytest.raises(PlanMessageError, match="expected the one joint 'platform'"):
        trajectory_from_msg(msg)
