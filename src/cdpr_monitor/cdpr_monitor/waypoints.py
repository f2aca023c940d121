"""Trajectories through timed waypoints: quintic Hermite segments in position, and an
orientation interpolation with continuous angular velocity.

Between two consecutive waypoints ``i`` and ``i + 1`` (times ``t_i < t_{i+1}``, s):

* **position** (m, world frame): each coordinate is the quintic polynomial with the waypoints'
  positions, velocities (m/s) and accelerations (m/s^2) at both ends (zero where not given), so
  position, velocity and acceleration are continuous across waypoints; a segment whose two
  waypoints have zero velocities and accelerations is a straight line, with a smooth
  start-stop time law (``s(u) = 10 u^3 - 15 u^4 + 6 u^5``);
* **orientation** (rotation matrix, platform to world): ``R(t) = R_i exp([phi(t)]x)`` with
  ``phi`` (rad, platform frame of ``R_i``) the quintic with ``phi(t_i) = 0``,
  ``phi(t_{i+1}) = log(R_i^T R_{i+1})`` (the shorter way round), ``phi'(t_i) = w_i`` and
  ``phi'(t_{i+1}) = J_r(phi_end)^-1 w_{i+1}`` (``w``: the waypoints' body angular velocities,
  rad/s, zero where not given; ``J_r`` the right Jacobian of SO(3)), ``phi'' = 0`` at both ends.
  The body angular velocity ``J_r(phi) phi'`` is then ``w_i`` and ``w_{i+1}`` at the ends:
  continuous across waypoints.

A hold (the platform still for some time) is two consecutive waypoints with the same pose and
zero derivatives.  Before the first waypoint and after the last the pose stays there.

This is the desired trajectory the controller follows (:class:`~cdpr_monitor.trajectory.Trajectory`);
nothing here is certified: the certifier proves the configuration of the winch segments that
result, whatever trajectory produced them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "PiecewiseQuintic",
    "WaypointTrajectory",
    "WaypointsError",
    "rotation_exp",
    "rotation_from_quaternion",
    "rotation_log",
    "rotation_log_many",
]

UNIT_QUATERNION_TOLERANCE = 1e-6  # |norm - 1| accepted in a waypoint's quaternion


class WaypointsError(ValueError):
    """Waypoints that do not define a trajectory (the message names the waypoint and the field)."""


def rotation_from_quaternion(q: np.ndarray, what: str = "quaternion") -> np.ndarray:
    """Rotation matrix (platform to world) of a unit quaternion ``(x, y, z, w)`` (the order of
    ``geometry_msgs/Quaternion``); :class:`WaypointsError` if its norm is not 1 within
    :data:`UNIT_QUATERNION_TOLERANCE` (it is then normalised)."""
    x, y, z, w = (float(v) for v in q)
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if not math.isfinite(n) or abs(n - 1.0) > UNIT_QUATERNION_TOLERANCE:
        raise WaypointsError(f"{what} ({x:g}, {y:g}, {z:g}, {w:g}) is not of unit norm (norm {n:.9g})")
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)],
        [2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)],
        [2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y)],
    ])


def _hat(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def rotation_exp(phi: np.ndarray) -> np.ndarray:
    """``exp([phi]x)``: the rotation of angle ``|phi|`` (rad) about ``phi``."""
    a = float(np.linalg.norm(phi))
    k = _hat(np.asarray(phi, dtype=np.float64))
    out: np.ndarray
    if a < 1e-8:
        out = np.eye(3) + k + 0.5 * (k @ k)
    else:
        out = np.eye(3) + (math.sin(a) / a) * k + ((1.0 - math.cos(a)) / (a * a)) * (k @ k)
    return out


def rotation_log(rot: np.ndarray) -> np.ndarray:
    """The rotation vector ``phi`` (rad, ``|phi| <= pi``) with ``exp([phi]x) = rot``."""
    r = np.asarray(rot, dtype=np.float64)
    c = max(-1.0, min(1.0, 0.5 * (float(np.trace(r)) - 1.0)))
    a = math.acos(c)
    v = 0.5 * np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    if a < 1e-8:
        return v
    if math.pi - a < 1e-6:  # near a half turn: the axis from the symmetric part
        b = 0.5 * (r + r.T) - c * np.eye(3)
        j = int(np.argmax(np.diag(b)))
        axis = b[:, j] / math.sqrt(max(b[j, j], 1e-300))
        if float(axis @ v) < 0.0:
            axis = -axis
        return a * axis / float(np.linalg.norm(axis))
    return (a / math.sin(a)) * v


def _right_jacobian(phi: np.ndarray) -> np.ndarray:
    """``J_r(phi)``: body angular velocity = ``J_r(phi) phi'`` for ``R exp([phi]x)``."""
    a = float(np.linalg.norm(phi))
    k = _hat(phi)
    out: np.ndarray
    if a < 1e-6:
        out = np.eye(3) - 0.5 * k + (k @ k) / 6.0
    else:
        out = np.eye(3) - ((1.0 - math.cos(a)) / (a * a)) * k + ((a - math.sin(a)) / (a ** 3)) * (k @ k)
    return out


def _quintic_coefficients(h: np.ndarray, y0: np.ndarray, v0: np.ndarray, a0: np.ndarray, y1: np.ndarray,
                          v1: np.ndarray, a1: np.ndarray) -> np.ndarray:
    """Coefficients (K, 6, d) of the K quintics of lengths ``h`` (K,), s, from (value, first,
    second derivative) ``(y0, v0, a0)`` to ``(y1, v1, a1)`` (each (K, d)), all at once."""
    h = np.asarray(h, dtype=np.float64)[:, None]
    c = np.empty((len(h), 6, y0.shape[1]))
    c[:, 0], c[:, 1], c[:, 2] = y0, v0, 0.5 * a0
    c[:, 3] = (20 * (y1 - y0) - (8 * v1 + 12 * v0) * h - (3 * a0 - a1) * h * h) / (2 * h ** 3)
    c[:, 4] = (30 * (y0 - y1) + (14 * v1 + 16 * v0) * h + (3 * a0 - 2 * a1) * h * h) / (2 * h ** 4)
    c[:, 5] = (12 * (y1 - y0) - 6 * (v1 + v0) * h - (a0 - a1) * h * h) / (2 * h ** 5)
    return c


def rotation_log_many(rots: np.ndarray) -> np.ndarray:
    """:func:`rotation_log` of each of the rotations (N, 3, 3): the rotation vectors (N, 3), rad,
    computed at once (near a half turn, one by one)."""
    r = np.asarray(rots, dtype=np.float64)
    c = np.clip(0.5 * (np.trace(r, axis1=1, axis2=2) - 1.0), -1.0, 1.0)
    a = np.arccos(c)
    v = 0.5 * np.stack([r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0], r[:, 1, 0] - r[:, 0, 1]], axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where((a < 1e-8)[:, None], v, (a / np.sin(a))[:, None] * v)
    for i in np.flatnonzero(math.pi - a < 1e-6):
        out[i] = rotation_log(r[i])
    return out


def _right_jacobian_many(phi: np.ndarray) -> np.ndarray:
    """:func:`_right_jacobian` of each rotation vector of ``phi`` (N, 3): (N, 3, 3)."""
    a = np.linalg.norm(phi, axis=1)
    k = np.zeros((len(phi), 3, 3))
    k[:, 0, 1], k[:, 0, 2], k[:, 1, 2] = -phi[:, 2], phi[:, 1], -phi[:, 0]
    k[:, 1, 0], k[:, 2, 0], k[:, 2, 1] = phi[:, 2], -phi[:, 1], phi[:, 0]
    kk = k @ k
    small = a < 1e-6
    safe = np.where(small, 1.0, a)
    f1 = np.where(small, 0.5, (1.0 - np.cos(safe)) / (safe * safe))
    f2 = np.where(small, 1.0 / 6.0, (safe - np.sin(safe)) / safe ** 3)
    out: np.ndarray = np.eye(3)[None] - f1[:, None, None] * k + f2[:, None, None] * kk
    return out


@dataclass(frozen=True)
class PiecewiseQuintic:
    """Quintic Hermite interpolation of values (N, d) at increasing times (N,), s, with the
    first and second derivatives (N, d) at each time; constant outside ``[times[0], times[-1]]``."""

    times: np.ndarray
    coefficients: np.ndarray  # (N - 1, 6, d): value = sum_j c_j u^j, u = t - t_i

    @classmethod
    def through(cls, times: np.ndarray, values: np.ndarray, first: np.ndarray, second: np.ndarray
                ) -> PiecewiseQuintic:
        """The interpolation of ``values`` (N, d) at ``times`` (N,) with first and second
        derivatives ``first`` and ``second`` (N, d); :class:`WaypointsError` if the times do not
        increase or the shapes differ."""
        t = np.asarray(times, dtype=np.float64)
        y, dy, ddy = (np.asarray(a, dtype=np.float64) for a in (values, first, second))
        if t.ndim != 1 or len(t) < 2:
            raise WaypointsError(f"fewer than two waypoints ({t.size})")
        if y.shape != (len(t), y.shape[1]) or dy.shape != y.shape or ddy.shape != y.shape:
            raise WaypointsError(f"values {y.shape}, derivatives {dy.shape} / {ddy.shape} for {len(t)} times")
        if not np.all(np.diff(t) > 0.0):
            i = int(np.argmax(np.diff(t) <= 0.0))
            raise WaypointsError(f"times not increasing: waypoint {i + 1} at {t[i + 1]:g} s "
                                 f"after waypoint {i} at {t[i]:g} s")
        return cls(times=t, coefficients=_quintic_coefficients(np.diff(t), y[:-1], dy[:-1], ddy[:-1], y[1:], dy[1:],
                                                               ddy[1:]))

    def _segment(self, t: float) -> tuple[int, float]:
        if t <= self.times[0]:
            return 0, 0.0
        if t >= self.times[-1]:
            i = len(self.times) - 2
            return i, float(self.times[-1] - self.times[i])
        i = int(np.searchsorted(self.times, t, side="right")) - 1
        return i, t - float(self.times[i])

    def value(self, t: float, derivative: int = 0) -> np.ndarray:
        """The interpolated value (d,) at time ``t`` (s), or its ``derivative``-th time
        derivative (0, 1 or 2; zero outside the time range for derivatives)."""
        if derivative and (t < self.times[0] or t > self.times[-1]):
            return np.zeros(self.coefficients.shape[2])
        i, u = self._segment(t)
        c = self.coefficients[i]
        out: np.ndarray
        if derivative == 0:
            out = c[0] + u * (c[1] + u * (c[2] + u * (c[3] + u * (c[4] + u * c[5]))))
        elif derivative == 1:
            out = c[1] + u * (2 * c[2] + u * (3 * c[3] + u * (4 * c[4] + u * 5 * c[5])))
        else:
            out = 2 * c[2] + u * (6 * c[3] + u * (12 * c[4] + u * 20 * c[5]))
        return out


@dataclass(frozen=True)
class WaypointTrajectory:
    """A desired trajectory through timed waypoints (see the module docstring).

    ``times`` (N,), s from the trajectory's start; ``positions`` (N, 3), m, world frame;
    ``rotations`` (N, 3, 3), platform to world; ``velocities`` / ``accelerations`` (N, 3), m/s and
    m/s^2; ``angular_velocities`` (N, 3), rad/s, platform frame (zeros where not given).
    """

    times: np.ndarray
    positions: np.ndarray
    rotations: np.ndarray
    position_spline: PiecewiseQuintic
    orientation_splines: tuple[PiecewiseQuintic, ...]  # one per segment, phi over [t_i, t_{i+1}]

    @classmethod
    def through(
        cls,
        times: np.ndarray,
        positions: np.ndarray,
        rotations: np.ndarray,
        velocities: np.ndarray | None = None,
        accelerations: np.ndarray | None = None,
        angular_velocities: np.ndarray | None = None,
    ) -> WaypointTrajectory:
        """The trajectory through the waypoints; :class:`WaypointsError` names what is wrong."""
        t = np.asarray(times, dtype=np.float64)
        n = len(t)
        p = np.asarray(positions, dtype=np.float64)
        r = np.asarray(rotations, dtype=np.float64)
        if p.shape != (n, 3) or r.shape != (n, 3, 3):
            raise WaypointsError(f"{n} times but positions {p.shape} and rotations {r.shape}")

        def given(a: np.ndarray | None, name: str) -> np.ndarray:
            if a is None:
                return np.zeros((n, 3))
            out = np.asarray(a, dtype=np.float64)
            if out.shape != (n, 3):
                raise WaypointsError(f"{name}: expected ({n}, 3), got {out.shape}")
            return out

        v, a, w = (given(x, k) for x, k in ((velocities, "velocities"), (accelerations, "accelerations"),
                                             (angular_velocities, "angular_velocities")))
        for name, arr in (("times", t), ("positions", p), ("rotations", r), ("velocities", v),
                          ("accelerations", a), ("angular_velocities", w)):
            if not np.all(np.isfinite(arr)):
                raise WaypointsError(f"{name}: not finite")
        spline = PiecewiseQuintic.through(t, p, v, a)
        # the orientation segments, all at once (a 10 000-point table in tens of ms)
        ends = rotation_log_many(np.transpose(r[:-1], (0, 2, 1)) @ r[1:])
        d_end = np.linalg.solve(_right_jacobian_many(ends), w[1:, :, None])[:, :, 0]
        zero = np.zeros((n - 1, 3))
        coefficients = _quintic_coefficients(np.diff(t), zero, w[:-1], zero, ends, d_end, zero)
        segments = [PiecewiseQuintic(times=t[i : i + 2], coefficients=coefficients[i : i + 1]) for i in range(n - 1)]
        for arr in (t, p, r):
            arr.setflags(write=False)
        return cls(times=t, positions=p, rotations=r, position_spline=spline, orientation_splines=tuple(segments))

    @property
    def duration(self) -> float:
        """Time of the last waypoint, s."""
        return float(self.times[-1])

    def pose(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Desired (position (3,), m, world frame; rotation (3, 3), platform to world) at ``t`` (s)."""
        position = self.position_spline.value(t)
        if t <= self.times[0]:
            return position, self.rotations[0]
        if t >= self.times[-1]:
            return position, self.rotations[-1]
        i = int(np.searchsorted(self.times, t, side="right")) - 1
        phi = self.orientation_splines[i].value(t)
        return position, self.rotations[i] @ rotation_exp(phi)

    def velocity(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(linear velocity (3,), m/s, world frame; angular velocity (3,), rad/s, platform
        frame) at ``t`` (s)."""
        lin = self.position_spline.value(t, 1)
        if t < self.times[0] or t > self.times[-1]:
            return lin, np.zeros(3)
        i = min(int(np.searchsorted(self.times, t, side="right")) - 1, len(self.times) - 2)
        seg = self.orientation_splines[i]
        return lin, _right_jacobian(seg.value(t)) @ seg.value(t, 1)
