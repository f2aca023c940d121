"""The waypoint interpolation (cdpr_monitor.waypoints): the quintic Hermite segments meet
their end conditions, a segment between two still waypoints is a straight line, and the body
angular velocity is continuous across waypoints (checked by finite differences, independently
of the module's own derivative formulas)."""

from __future__ import annotations

import numpy as np
import pytest

from cdpr_monitor.kinematics import rotation_from_rpy
from cdpr_monitor.waypoints import (
    PiecewiseQuintic,
    WaypointsError,
    WaypointTrajectory,
    rotation_exp,
    rotation_from_quaternion,
    rotation_log,
)


def _fd(f, t: float, h: float = 1e-6) -> np.ndarray:
    return (f(t + h) - f(t - h)) / (2 * h)


def test_quintic_meets_values_and_derivatives_at_both_ends() -> None:
    rng = np.random.default_rng(1)
    t = np.array([0.0, 0.7, 2.0])
    y, dy, ddy = rng.normal(size=(3, 3, 2))
    s = PiecewiseQuintic.through(t, y, dy, ddy)
    for i, ti in enumerate(t):
        for side in (-1e-12, 1e-12) if 0 < i < 2 else (0.0,):
            tt = ti + side
            np.testing.assert_allclose(s.value(tt), y[i], atol=1e-9)
        if 0 < i < 2:
            np.testing.assert_allclose(_fd(s.value, ti, 1e-7), dy[i], atol=1e-5)
            for side in (-1e-9, 1e-9):  # the second derivative formula is checked inside a segment below
                np.testing.assert_allclose(s.value(ti + side, 2), ddy[i], atol=1e-6)
    np.testing.assert_allclose(s.value(0.3, 1), _fd(s.value, 0.3), atol=1e-6)
    np.testing.assert_allclose(s.value(0.3, 2), _fd(lambda u: s.value(u, 1), 0.3), atol=1e-5)
    np.testing.assert_allclose(s.value(-1.0), y[0])
    np.testing.assert_allclose(s.value(5.0), y[-1])


def test_still_waypoints_give_a_straight_line_and_a_hold() -> None:
    rot = rotation_from_rpy(np.array([0.1, 0.0, 0.2]))
    p0, p1 = np.array([0.0, 0.0, 2.0]), np.array([1.0, -0.5, 2.5])
    traj = WaypointTrajectory.through(np.array([0.0, 2.0, 3.0]), np.stack([p0, p1, p1]), np.stack([rot] * 3))
    for t in np.linspace(0.0, 2.0, 17):
        p, r = traj.pose(float(t))
        d = p - p0
        assert np.linalg.norm(np.cross(d, p1 - p0)) < 1e-12
        np.testing.assert_allclose(r, rot, atol=1e-15)
    for t in (2.0, 2.5, 3.0, 10.0):
        np.testing.assert_allclose(traj.pose(t)[0], p1, atol=1e-12)
    assert traj.duration == 3.0


def test_angular_velocity_is_continuous_across_waypoints() -> None:
    rots = [rotation_from_rpy(np.array(a)) for a in ([0, 0, 0], [0.2, -0.1, 0.5], [0.0, 0.3, 1.2], [0, 0, 2.0])]
    w = np.array([[0, 0, 0], [0.1, 0.2, 0.3], [-0.2, 0.1, 0.4], [0, 0, 0]])
    traj = WaypointTrajectory.through(np.array([0.0, 1.0, 2.5, 4.0]), np.zeros((4, 3)), np.stack(rots),
                                      angular_velocities=w)

    def body_rate(t: float, h: float) -> np.ndarray:
        r0, r1 = traj.pose(t - h)[1], traj.pose(t + h)[1]
        return rotation_log(r0.T @ r1) / (2 * h)

    for i, t in enumerate((1.0, 2.5)):
        before = body_rate(t - 1e-4, 1e-6)
        after = body_rate(t + 1e-4, 1e-6)
        np.testing.assert_allclose(before, w[i + 1], atol=2e-3)
        np.testing.assert_allclose(after, w[i + 1], atol=2e-3)
        np.testing.assert_allclose(traj.pose(t)[1], rots[i + 1], atol=1e-12)
        np.testing.assert_allclose(traj.velocity(t + 1e-9)[1], w[i + 1], atol=1e-6)


def test_exp_and_log_are_inverse_up_to_half_turns() -> None:
    rng = np.random.default_rng(3)
    for _ in range(200):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        phi = axis * rng.uniform(0.0, np.pi - 1e-9)
        np.testing.assert_allclose(rotation_log(rotation_exp(phi)), phi, atol=1e-6)


def test_bad_waypoints_are_named() -> None:
    with pytest.raises(WaypointsError, match="not of unit norm"):
        rotation_from_quaternion(np.array([0.0, 0.0, 0.0, 1.1]), "waypoint 2's quaternion")
    with pytest.raises(WaypointsError, match="times not increasing: waypoint 2"):
        WaypointTrajectory.through(np.array([0.0, 1.0, 1.0]), np.zeros((3, 3)), np.stack([np.eye(3)] * 3))
    with pytest.raises(WaypointsError, match="fewer than two"):
        WaypointTrajectory.through(np.array([0.0]), np.zeros((1, 3)), np.stack([np.eye(3)]))
    np.testing.assert_allclose(rotation_from_quaternion(np.array([0.0, 0.0, np.sin(0.5), np.cos(0.5)])),
                               rotation_from_rpy(np.array([0.0, 0.0, 1.0])), atol=1e-15)
