"""Soundness sweep: random smooth trajectories, every FEASIBLE certificate checked by floats.

For each of N random runs (robot, smooth trajectory, controller gains, initial slack):

1. a random trajectory inside a safe box around the robot's home pose, of one of the kinds
   :data:`TRAJECTORY_KINDS` (``--kinds``; run i takes kind i modulo their number):
   ``fourier``, a :class:`FourierTrajectory` (a few random sine terms in position and in a
   rotation vector); ``waypoints``, :func:`random_waypoints` (random timed waypoints with holds,
   quaternion orientations and some velocities given, the ``waypoints`` kind of the trajectory
   files); ``table``, :func:`random_table` (a Fourier path sampled as a table of timed poses,
   derivatives estimated, as the ``csv`` kind reads one), is followed by the library's
   :class:`~cdpr_monitor.controller.WinchController` with random gains;
2. the initial lengths are the inverse-kinematics lengths of the trajectory's first pose, plus
   extra slack on ``m - 6`` cables (8-cable robot: 2) or, optionally, on one cable of a 6-cable
   robot; the initial configuration is found by the float :class:`Reference` solver (energy
   minimisation), **not** by the certifier;
3. the library's :class:`~cdpr_monitor.tracker.Tracker` certifies every segment; for every
   FEASIBLE segment verdict, at a few times ``s`` of its certified sub-interval
   ``[s_lo, s_hi]`` (both ends and random interior points), the float reference (which shares
   no code with ``certify.py`` / ``kinematics.py`` / ``statics.py``: its own pose
   parametrisation, position ``p`` + rotation matrix ``R``) must find

   * the same taut set (quasi-static energy minimum under the unilateral constraints
     ``|A_i B_i| <= rho_i``, taut = active constraints with positive multiplier), and
   * the verdict's configuration solved by Newton (pose + tensions) with its reference
     attachment points inside ``verdict.box``, its tensions inside ``verdict.tensions`` and
     its slack margins inside ``verdict.margins``, each within the float solver's tolerance.

A sample where the float solver disagrees while the verdict's configuration is within the float
solver's resolution of a tangency (smallest slack margin < ``margin_tangency`` m or smallest
tension < ``tension_tangency`` N) is counted and listed as *undecidable by the float solver*,
not as a disagreement; a sample where the float solver fails to converge is counted as a
*solver failure*.  Everything else that does not agree is a **disagreement**.

Measured inputs (``--bounds``): the tracker is fed *measured* segments instead, whose values
are the simulated ones moved by random offsets inside the bounds (:class:`Bounds`), with those
bounds attached (:meth:`WinchSegment.with_bounds`); each sample is then checked for the
simulated history and for ``histories`` more histories drawn at corners of the bounds (per
cable: start length and velocity at either end, one time constant at either end).

Run ``python -m cdpr_tools.sweep --help`` (``scripts/sweep.sh`` runs the full sweep).
Frames: world z up (REP 103); platform points in the platform frame.  Units: m, kg, s, N, rad.
The reference solver is injectable (``run_sweep(..., reference=...)``): the test suite also
runs the sweep with the independent oracle of ``test/oracles/quasi_static.py``.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from itertools import combinations
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import minimize, nnls, root
from scipy.spatial.transform import Rotation

from cdpr_monitor import params
from cdpr_monitor.controller import WinchController
from cdpr_monitor.kinematics import inverse_kinematics, unknowns_from_pose
from cdpr_monitor.model import Model
from cdpr_monitor.posetable import PoseTable
from cdpr_monitor.tracker import Tracker, TrackerSettings, initial_tracker
from cdpr_monitor.trajectory import Trajectory
from cdpr_monitor.verdict import SegmentReport, Status, Verdict
from cdpr_monitor.waypoints import rotation_from_quaternion
from cdpr_monitor.winch import WinchSegment

__all__ = [
    "GAIN_RANGE",
    "INNER_PERIODS",
    "INNER_PER_OUTER",
    "TIME_CONSTANT_RANGE",
    "TRAJECTORY_KINDS",
    "Bounds",
    "FourierTrajectory",
    "Reference",
    "RunSpec",
    "Sample",
    "SweepResult",
    "main",
    "random_spec",
    "random_table",
    "random_waypoints",
    "run_one",
    "run_sweep",
    "start_run",
]

# Documented ranges of the random controller settings (the shipped controller.yaml:
# K = 35 1/s, t_a = 5 ms, dt_i = 1 ms, dt_h = 10 ms lies inside them).
GAIN_RANGE = (20.0, 50.0)
"""Outer-loop gain K, 1/s (uniform)."""
TIME_CONSTANT_RANGE = (0.002, 0.010)
"""Actuator time constant t_a, s (uniform)."""
INNER_PERIODS = (0.0005, 0.001, 0.002)
"""Inner-loop period dt_i, s (one of)."""
INNER_PER_OUTER = (5, 10, 20)
"""dt_h / dt_i (one of); dt_h = 2.5 .. 40 ms."""

ArrayF = np.ndarray
TRAJECTORY_KINDS = ("fourier", "waypoints", "table")
"""Kinds of the random trajectories (module docstring); the library's default is fourier alone
(the documented seeds' runs), ``scripts/sweep.sh`` draws all three."""


# --------------------------------------------------------------------------- measurement bounds


@dataclass(frozen=True)
class Bounds:
    """Measurement bounds of a sweep run: start lengths within +- ``length_error`` (m), start
    velocities within +- ``velocity_error`` (m/s), the time constant within
    ``t_a (1 -+ time_constant_spread)``; ``histories``: corner histories checked per sample
    besides the simulated one."""

    length_error: float
    velocity_error: float
    time_constant_spread: float
    histories: int = 2

    @classmethod
    def parse(cls, text: str, histories: int = 2) -> Bounds | None:
        """``"LE,VE,SPREAD"`` (m, m/s, relative) or ``"random"`` (None: drawn per run)."""
        if text == "random":
            return None
        parts = [float(x) for x in text.split(",")]
        if len(parts) != 3 or not all(math.isfinite(x) and x >= 0.0 for x in parts) or parts[2] >= 0.5:
            raise ValueError(f"--bounds {text!r}: expected LE,VE,SPREAD (m, m/s, relative < 0.5), each >= 0, or random")
        return cls(parts[0], parts[1], parts[2], histories)

    @classmethod
    def random(cls, rng: np.random.Generator, inner_period: float, histories: int = 2) -> Bounds:
        """Length error log-uniform in [1e-11, 1e-6] m, velocity error that of an encoder
        difference over one inner period (2 e / dt_i), or 0 with probability 1/4, spread
        uniform in [0, 0.05] (t_a within up to +-5 %)."""
        e = float(10.0 ** rng.uniform(-11.0, -6.0))
        ve = 0.0 if rng.random() < 0.25 else 2.0 * e / inner_period
        return cls(e, ve, float(rng.uniform(0.0, 0.05)), histories)

    def describe(self) -> str:
        """One phrase for the run's line."""
        return (f"bounds: length +-{self.length_error:.2g} m, velocity +-{self.velocity_error:.2g} m/s, "
                f"t_a +-{100 * self.time_constant_spread:.2g} %")

    def measure(self, seg: WinchSegment, rng: np.random.Generator) -> WinchSegment:
        """A measured segment whose bounds hold ``seg``'s values (the truth): each value moved
        by a random offset within its bound (checked exactly: the difference of two close
        floats is exact)."""
        m = seg.length.size
        le = np.full(m, self.length_error)
        ve = np.full(m, self.velocity_error)
        length = seg.length + rng.uniform(-1.0, 1.0, m) * le
        length = np.where(np.abs(length - seg.length) <= le, length, seg.length)
        velocity = seg.velocity + rng.uniform(-1.0, 1.0, m) * ve
        velocity = np.where(np.abs(velocity - seg.velocity) <= ve, velocity, seg.velocity)
        sp = self.time_constant_spread
        t_true = float(seg.time_constant)
        t_m = t_true * (1.0 + 0.5 * sp * float(rng.uniform(-1.0, 1.0))) if sp else t_true
        out = WinchSegment(seg.sequence, seg.start, seg.duration, t_m, length, velocity, seg.commanded)
        out = out.with_bounds(le, ve, sp)
        if not out.time_constant_min <= t_true <= out.time_constant_max:  # (not reached for sp < 0.5)
            out = WinchSegment(seg.sequence, seg.start, seg.duration, t_m, length, velocity, seg.commanded,
                               le, ve, (min(out.time_constant_min, t_true), max(out.time_constant_max, t_true)))
        return out

    def corners(self, measured: WinchSegment, rng: np.random.Generator) -> list[WinchSegment]:
        """``histories`` exact segments at random corners of ``measured``'s bounds."""
        m = measured.length.size
        le, ve = measured.errors()
        out = []
        for _ in range(self.histories):
            t_a = measured.time_constant_max if rng.random() < 0.5 else measured.time_constant_min
            out.append(WinchSegment(
                measured.sequence, measured.start, measured.duration, t_a,
                measured.length + rng.choice([-1.0, 1.0], m) * le,
                measured.velocity + rng.choice([-1.0, 1.0], m) * ve, measured.commanded,
            ))
        return out


# --------------------------------------------------------------------------- trajectories


@dataclass(frozen=True)
class FourierTrajectory:
    """Smooth random path: a few sine terms in position and in a world rotation vector.

    ``position(t) = start + sum_k a_k * (sin(2 pi f_k t + phi_k) - sin(phi_k))`` (m, world
    frame; ``a_k`` (3,) per term, phases per axis) and ``rotation(t) = exp([w(t)]x)`` with
    ``w(t) = sum_k c_k * (sin(2 pi f_k t + psi_k) - sin(psi_k))`` (rad, world frame), so the
    pose at t = 0 is ``(start, I)``.  Times outside ``[0, duration]`` are clamped.
    """

    start: ArrayF  # (3,) m
    amplitudes: ArrayF  # (K, 3) m
    frequencies: ArrayF  # (K,) Hz
    phases: ArrayF  # (K, 3) rad
    rot_amplitudes: ArrayF  # (K, 3) rad
    rot_phases: ArrayF  # (K, 3) rad
    duration: float  # s

    def pose(self, t: float) -> tuple[ArrayF, ArrayF]:
        """Desired (position (3,) m, rotation (3, 3) platform -> world) at time t (s)."""
        tc = min(max(float(t), 0.0), self.duration)
        arg = 2.0 * math.pi * self.frequencies[:, None] * tc
        p = self.start + np.sum(self.amplitudes * (np.sin(arg + self.phases) - np.sin(self.phases)), axis=0)
        w = np.sum(self.rot_amplitudes * (np.sin(arg + self.rot_phases) - np.sin(self.rot_phases)), axis=0)
        return p, Rotation.from_rotvec(w).as_matrix()

    @classmethod
    def random(
        cls,
        rng: np.random.Generator,
        centre: ArrayF,
        half_box: ArrayF,
        duration: float,
        *,
        terms: int = 3,
        max_speed: float = 0.5,
        max_angle: float = 0.08,
    ) -> FourierTrajectory:
        """Random path staying inside ``centre +- half_box`` (m, per axis) with speed at most
        about ``max_speed`` (m/s) and rotation angle at most ``max_angle`` (rad)."""
        half_box = np.asarray(half_box, dtype=float)
        start = np.asarray(centre, dtype=float) + rng.uniform(-0.5, 0.5, 3) * half_box
        freqs = rng.uniform(0.5, 3.0, terms)
        # each term moves at most 2 |a| and at speed 2 pi f |a|: share the budgets
        amp = rng.uniform(-1.0, 1.0, (terms, 3))
        amp *= np.minimum(0.25 * half_box / (2 * np.abs(amp).sum(axis=0) + 1e-12), 1.0)[None, :]
        speed = np.sqrt(((2 * math.pi * freqs[:, None] * np.abs(amp)).sum(axis=0) ** 2).sum())
        if speed > max_speed:
            amp *= max_speed / speed
        rot = rng.uniform(-1.0, 1.0, (terms, 3))
        rot *= max_angle / (2.0 * math.sqrt(3.0) * np.abs(rot).sum(axis=0).max())
        return cls(start, amp, freqs, rng.uniform(0, 2 * math.pi, (terms, 3)), rot,
                   rng.uniform(0, 2 * math.pi, (terms, 3)), float(duration))


def random_waypoints(rng: np.random.Generator, centre: ArrayF, half_box: ArrayF, duration: float, *,
                     max_speed: float = 0.5, max_angle: float = 0.08) -> Trajectory:
    """Random timed waypoints over ``[0, duration]`` (s) inside ``centre +- half_box / 2`` (m):
    2 to 5 entries after the first waypoint, each a hold (probability 0.3, not right after the
    first) or a waypoint, entry durations uniform in [0.5, 1.5] normalised to ``duration``;
    orientations random rotation vectors of angle at most ``max_angle`` (rad) given as unit
    quaternions; an interior waypoint gets, with probability 1/2, a random velocity (at most
    ``max_speed`` / 2 m/s) and angular velocity (at most ``max_angle`` rad/s); steps scaled so
    that the rest-to-rest peak speed (1.875 times the mean) stays about ``max_speed``.  The
    first pose is ``(start, R0)``; interpolated by :meth:`PoseTable.trajectory` ("given")."""
    centre, half_box = np.asarray(centre, dtype=float), np.asarray(half_box, dtype=float)
    n = int(rng.integers(2, 6))
    spans = rng.uniform(0.5, 1.5, n)
    spans *= duration / spans.sum()
    times = np.concatenate([[0.0], np.cumsum(spans)])
    times[-1] = duration
    positions = [centre + rng.uniform(-0.5, 0.5, 3) * half_box]
    rotations = [np.eye(3)]
    velocities, angular = [np.zeros(3)], [np.zeros(3)]
    holds = 0
    for i in range(1, n + 1):
        moving = bool(np.any(velocities[-1]) or np.any(angular[-1]))
        if i > 1 and not moving and rng.random() < 0.3:
            positions.append(positions[-1])
            rotations.append(rotations[-1])
            velocities.append(np.zeros(3))
            angular.append(np.zeros(3))
            holds += 1
            continue
        step = rng.uniform(-1.0, 1.0, 3) * 0.25 * half_box
        reach = max_speed / 1.875 * spans[i - 1]
        if np.linalg.norm(step) > reach:
            step *= reach / np.linalg.norm(step)
        target = np.clip(positions[-1] + step, centre - 0.5 * half_box, centre + 0.5 * half_box)
        w = rng.uniform(-1.0, 1.0, 3)
        w *= rng.uniform(0.0, max_angle) / max(float(np.linalg.norm(w)), 1e-12)
        q = Rotation.from_rotvec(w).as_quat()  # (x, y, z, w)
        positions.append(target)
        rotations.append(rotation_from_quaternion(q))
        if i < n and rng.random() < 0.5:
            v = rng.uniform(-1.0, 1.0, 3)
            velocities.append(v * 0.5 * max_speed / max(float(np.linalg.norm(v)), 1e-12) * rng.random())
            angular.append(rng.uniform(-1.0, 1.0, 3) * max_angle / math.sqrt(3.0))
        else:
            velocities.append(np.zeros(3))
            angular.append(np.zeros(3))
    rows = tuple(f"waypoint {i}" for i in range(len(times)))
    table = PoseTable.checked(times, np.array(positions), np.array(rotations), rows, "sweep.random_waypoints",
                              velocities=np.array(velocities), angular_velocities=np.array(angular))
    return table.trajectory("given")


def random_table(rng: np.random.Generator, centre: ArrayF, half_box: ArrayF, duration: float, *,
                 rows: int = 11, **fourier: Any) -> Trajectory:
    """A :meth:`FourierTrajectory.random` path sampled at ``rows`` equally spaced times of
    ``[0, duration]`` (positions and unit quaternions, as a planner's CSV table) and
    interpolated with its derivatives estimated (:meth:`PoseTable.trajectory`, "estimated")."""
    path = FourierTrajectory.random(rng, centre, half_box, duration, **fourier)
    times = np.linspace(0.0, duration, rows)
    poses = [path.pose(float(t)) for t in times]
    rots = np.array([rotation_from_quaternion(Rotation.from_matrix(r).as_quat()) for _, r in poses])
    table = PoseTable.checked(times, np.array([p for p, _ in poses]), rots,
                              tuple(f"row {i}" for i in range(rows)), "sweep.random_table")
    return table.trajectory("estimated")


# --------------------------------------------------------------------------- float reference


def robot_dict(robot: params.RobotParams) -> dict[str, Any]:
    """The raw geometry of a robot file as the float solvers use it: ``A`` (m, 3) exit
    points (world, m), ``b`` (m, 3) attachment points (platform, m), ``com`` (3,) (platform, m),
    ``mass`` (kg), ``gravity`` (3,) (m/s^2), ``m``, ``reference_points`` (4, 3) the certifier's
    reference points (platform, m: attachment points or virtual points)."""
    return {
        "A": np.array(robot.exit_points, dtype=float),
        "b": np.array(robot.attachment_points, dtype=float),
        "com": np.array(robot.centre_of_mass, dtype=float),
        "mass": float(robot.platform_mass),
        "gravity": np.array(robot.gravity, dtype=float),
        "m": robot.n_cables,
        "reference_points": np.array(robot.reference_points, dtype=float),
    }


def _rot(w: ArrayF) -> ArrayF:
    """Rotation matrix ``exp([w]x)`` of a rotation vector w (rad), Rodrigues' formula."""
    t = math.sqrt(float(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]))
    K = _skew(w)
    if t < 1e-8:
        small: ArrayF = np.eye(3) + K + 0.5 * (K @ K)
        return small
    out: ArrayF = np.eye(3) + (math.sin(t) / t) * K + ((1.0 - math.cos(t)) / (t * t)) * (K @ K)
    return out


def _cross(a: ArrayF, b: ArrayF) -> ArrayF:
    """Row-wise cross product of (n, 3) arrays (np.cross is slow on small arrays)."""
    return np.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
                     a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)


def _skew(a: ArrayF) -> ArrayF:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def _left_jacobian(w: ArrayF) -> ArrayF:
    """SO(3) left Jacobian: ``exp([w + dw]x) = exp([J(w) dw]x) exp([w]x) + O(dw^2)``."""
    t = float(np.linalg.norm(w))
    K = _skew(w)
    if t < 1e-6:
        small: ArrayF = np.eye(3) + 0.5 * K + K @ K / 6.0
        return small
    out: ArrayF = np.eye(3) + (1.0 - math.cos(t)) / t**2 * K + (t - math.sin(t)) / t**3 * (K @ K)
    return out


@dataclass(frozen=True)
class Solution:
    """A float quasi-static solution of one configuration: pose, tensions (m,) N (0 for slack
    cables), margins ``rho_i - |A_i B_i|`` (m,) m, and the residual of the square system."""

    taut: tuple[int, ...]
    p: ArrayF
    R: ArrayF
    tensions: ArrayF
    margins: ArrayF
    residual: float

    def reference_points(self, robot: Mapping[str, Any]) -> ArrayF:
        """World coordinates of the 4 reference points, stacked (12,) m: the certifier's
        unknowns."""
        x: ArrayF = (self.p + robot["reference_points"] @ self.R.T).reshape(12)
        return x

    def min_slack_margin(self) -> float:
        others = [i for i in range(len(self.margins)) if i not in self.taut]
        return float(min(self.margins[others])) if others else math.inf

    def min_tension(self) -> float:
        return float(min(self.tensions[list(self.taut)])) if self.taut else math.inf


@dataclass
class Reference:
    """Float (numpy/scipy) quasi-static solver, independent of the interval code.

    * :meth:`equilibrium`: local minimum of the potential energy ``-M g . C`` over the pose
      (p, R = exp([w]x) R0) under ``|A_i B_i| <= rho_i`` for all cables (SLSQP), started from
      a guess; taut set = constraints active within ``active_tol`` (m) whose NNLS tension on
      the active set exceeds ``tension_tol`` (N).
    * :meth:`solve`: Newton-like root finding (scipy ``root``, ``hybr``) of the square system
      of a configuration of n <= 6 cables: n length equations and 6 equilibrium equations in
      (p, w, tau), residuals scaled to m and to fractions of the weight.
    """

    robot: Mapping[str, Any]
    active_tol: float = 1e-7
    tension_tol: float = 1e-6
    residual_tol: float = 1e-9

    # -- helpers
    def _points(self, p: ArrayF, R: ArrayF) -> ArrayF:
        out: ArrayF = p + self.robot["b"] @ R.T
        return out

    def margins(self, rho: ArrayF, p: ArrayF, R: ArrayF) -> ArrayF:
        """``rho_i - |A_i B_i|`` (m,) m."""
        out: ArrayF = np.asarray(rho, dtype=float) - np.linalg.norm(self.robot["A"] - self._points(p, R), axis=1)
        return out

    def wrench_matrix(self, p: ArrayF, R: ArrayF, cables: Sequence[int]) -> tuple[ArrayF, ArrayF]:
        """Unit wrenches (6, n) ``[u_i; (B_i - C) x u_i]`` (moments about the centre of mass C)
        and the weight wrench (6,) ``[M g; 0]`` (N, N m)."""
        B = self._points(p, R)
        C = p + R @ self.robot["com"]
        cols = []
        for i in cables:
            d = self.robot["A"][i] - B[i]
            u = d / np.linalg.norm(d)
            cols.append(np.concatenate([u, np.cross(B[i] - C, u)]))
        H = np.array(cols).T if cols else np.zeros((6, 0))
        return H, np.concatenate([self.robot["mass"] * self.robot["gravity"], np.zeros(3)])

    def _solution(self, taut: tuple[int, ...], rho: ArrayF, p: ArrayF, R: ArrayF, tau: ArrayF,
                  residual: float) -> Solution:
        t = np.zeros(self.robot["m"])
        t[list(taut)] = tau
        marg = self.margins(rho, p, R)
        marg[list(taut)] = 0.0
        return Solution(taut, p, R, t, marg, residual)

    # -- the two solvers
    def equilibrium(self, rho: ArrayF, p0: ArrayF, R0: ArrayF, active_tol: float | None = None) -> Solution:
        """Energy minimum near (p0, R0) for lengths ``rho`` (m,) m; see the class doc."""
        A, b, c = self.robot["A"], self.robot["b"], self.robot["com"]
        gn = self.robot["gravity"] / np.linalg.norm(self.robot["gravity"])
        rho = np.asarray(rho, dtype=float)

        def unpack(x: ArrayF) -> tuple[ArrayF, ArrayF]:
            return p0 + x[:3], _rot(x[3:]) @ R0

        def fun(x: ArrayF) -> float:
            p, R = unpack(x)
            return float(-gn @ (p + R @ c))

        def cons(x: ArrayF) -> ArrayF:
            p, R = unpack(x)
            d = p + b @ R.T - A
            out: ArrayF = (rho**2 - np.einsum("ij,ij->i", d, d)) / (2 * rho)
            return out

        def cons_jac(x: ArrayF) -> ArrayF:
            p, R = unpack(x)
            r = b @ R.T
            d = p + r - A
            return np.hstack([-d / rho[:, None], -(_cross(r, d) @ _left_jacobian(x[3:])) / rho[:, None]])

        def jac(x: ArrayF) -> ArrayF:
            _p, R = unpack(x)
            return np.concatenate([-gn, -_left_jacobian(x[3:]).T @ np.cross(R @ c, gn)])

        res = minimize(fun, np.zeros(6), jac=jac, method="SLSQP",
                       constraints=[{"type": "ineq", "fun": cons, "jac": cons_jac}],
                       options={"ftol": 1e-16, "maxiter": 500})
        p, R = unpack(res.x)
        tol = self.active_tol if active_tol is None else active_tol
        marg = self.margins(rho, p, R)
        active = [i for i in range(len(rho)) if abs(marg[i]) < tol]
        if active:
            H, W = self.wrench_matrix(p, R, active)
            tau, resid = nnls(H, -W)
        else:
            tau, resid = np.zeros(0), float(np.linalg.norm(self.wrench_matrix(p, R, [])[1]))
        taut = tuple(i for i, t in zip(active, tau) if t > self.tension_tol)
        t = np.array([t for t in tau if t > self.tension_tol])
        return self._solution(taut, rho, p, R, t, float(resid) / (self.robot["mass"] * 9.81))

    def solve(self, taut: tuple[int, ...], rho: ArrayF, p0: ArrayF, R0: ArrayF) -> Solution | None:
        """The square system of configuration ``taut`` (n <= 6 cables) from (p0, R0); None if
        it does not converge to a residual below ``residual_tol``."""
        idx = list(taut)
        n = len(idx)
        if not 1 <= n <= 6:
            return None
        rho = np.asarray(rho, dtype=float)
        weight = self.robot["mass"] * float(np.linalg.norm(self.robot["gravity"]))
        A, b, c = self.robot["A"][idx], self.robot["b"][idx], self.robot["com"]
        mg = self.robot["mass"] * self.robot["gravity"]

        def unpack(x: ArrayF) -> tuple[ArrayF, ArrayF, ArrayF]:
            return p0 + x[:3], _rot(x[3:6]) @ R0, x[6:] * weight

        def fun(x: ArrayF) -> ArrayF:
            p, R, tau = unpack(x)
            B = p + b @ R.T
            d = A - B
            dist = np.linalg.norm(d, axis=1)
            u = d / dist[:, None]
            f = tau @ u + mg
            mom = _cross(B - (p + R @ c), u).T @ tau
            return np.concatenate([(dist**2 - rho[idx] ** 2) / (2 * rho[idx]), f / weight, mom / weight])

        H, W = self.wrench_matrix(p0, R0, idx)
        tau0 = np.linalg.lstsq(H, -W, rcond=None)[0]
        x0 = np.concatenate([np.zeros(6), tau0 / weight])
        try:
            res = root(fun, x0, method="hybr", options={"xtol": 1e-15})
        except (ValueError, np.linalg.LinAlgError):
            return None
        resid = float(np.max(np.abs(fun(res.x))))
        if not np.all(np.isfinite(res.x)) or resid > self.residual_tol:
            return None
        p, R, tau = unpack(res.x)
        return self._solution(tuple(idx), rho, p, R, tau, resid)

    def feasible_six_subsets(self, rho: ArrayF, p0: ArrayF, R0: ArrayF, margin_tol: float = 1e-9,
                             max_dist: float = 0.3) -> list[tuple[int, ...]]:
        """Every 6-subset whose square system converges within ``max_dist`` m of p0 with all
        tensions > 0 and every other margin > ``margin_tol`` m (brute force)."""
        out = []
        for sub in combinations(range(self.robot["m"]), 6):
            sol = self.solve(sub, rho, p0, R0)
            if sol is None or np.linalg.norm(sol.p - p0) > max_dist:
                continue
            if sol.min_tension() > 0 and sol.min_slack_margin() > margin_tol:
                out.append(sub)
        return out


ReferenceFactory = Callable[[Mapping[str, Any]], Any]
"""Builds a reference solver for a robot dict (default: :class:`Reference`)."""


# --------------------------------------------------------------------------- one run


@dataclass(frozen=True)
class RunSpec:
    """One random run: robot file, trajectory, controller settings, initial extra lengths."""

    index: int
    robot_file: Path
    trajectory: Trajectory  # FourierTrajectory, or a WaypointTrajectory (kinds waypoints, table)
    gain: float  # 1/s
    time_constant: float  # s
    inner_period: float  # s
    inner_per_outer: int
    extra_length: ArrayF  # (m,) m
    duration: float  # s simulated
    bounds: Bounds | None = None  # measured inputs (None: the exact segments)
    kind: str = "fourier"  # TRAJECTORY_KINDS

    def describe(self) -> str:
        """One line describing the run (robot, gains, initial slack)."""
        slack = ", ".join(f"cable {i + 1} +{1e3 * v:.2f} mm" for i, v in enumerate(self.extra_length) if v)
        p0 = self.trajectory.pose(0.0)[0]
        kind = "" if self.kind == "fourier" else f"{self.kind} "
        return (f"run {self.index}: {self.robot_file.name}, {kind}start ({p0[0]:.3f}, {p0[1]:.3f}, {p0[2]:.3f}) m, "
                f"K {self.gain:.1f} 1/s, t_a {1e3 * self.time_constant:.2f} ms, dt_i {1e3 * self.inner_period:g} ms, "
                f"dt_h {1e3 * self.inner_period * self.inner_per_outer:g} ms, slack [{slack or 'none'}], "
                f"{self.duration:g} s" + ("" if self.bounds is None else f", {self.bounds.describe()}"))


@dataclass(frozen=True)
class _Controller:
    """The attributes :class:`WinchController` reads from a controller file."""

    gain: float
    actuator_time_constant: float
    inner_period: float
    inner_per_outer: int


def random_spec(index: int, rng: np.random.Generator, robot_file: Path, duration: float,
                half_box: Sequence[float] = (0.6, 0.6, 0.3),
                slack_range: tuple[float, float] = (0.0005, 0.02), kind: str = "fourier") -> RunSpec:
    """A random run on ``robot_file``: a trajectory of ``kind`` (:data:`TRAJECTORY_KINDS`)
    inside ``home +- half_box`` (m), gains in
    the documented ranges, and extra length: on ``m - 6`` cables (robots with more than 6
    cables: uniform in ``slack_range``, m), chosen so that the other 6 cables hold the platform
    at the first pose with tensions >= 5 % of the weight / 6; on a 6-cable robot, with
    probability 1/2, 0.5-3 mm on one cable (which moves the platform's start pose off the
    trajectory: a 6-cable robot stays fully taut under such changes)."""
    robot = params.load_robot(robot_file)
    home = np.asarray(robot.home_position if robot.home_position is not None else (0.0, 0.0, 2.0))
    ref = Reference(robot_dict(robot))
    m = robot.n_cables
    weight = robot.platform_mass * 9.81
    if kind not in TRAJECTORY_KINDS:
        raise ValueError(f"trajectory kind {kind!r}: not one of {', '.join(TRAJECTORY_KINDS)}")
    draws: dict[str, Callable[[np.random.Generator, ArrayF, ArrayF, float], Trajectory]] = {
        "fourier": FourierTrajectory.random, "waypoints": random_waypoints, "table": random_table}
    draw = draws[kind]
    for _ in range(200):
        traj: Trajectory = draw(rng, home, np.asarray(half_box), duration)
        p, R = traj.pose(0.0)
        extra = np.zeros(m)
        if m > 6:
            subsets = list(combinations(range(m), 6))
            ok = []
            for sub in subsets:
                H, W = ref.wrench_matrix(p, R, sub)
                try:
                    tau = np.linalg.solve(H, -W)
                except np.linalg.LinAlgError:
                    continue
                if np.all(tau > 0.05 * weight / 6):
                    ok.append(sub)
            if not ok:
                continue
            sub = ok[int(rng.integers(len(ok)))]
            slack = [i for i in range(m) if i not in sub]
            extra[slack] = rng.uniform(*slack_range, len(slack))
        else:
            H, W = ref.wrench_matrix(p, R, range(m))
            tau = np.linalg.solve(H, -W)
            if not np.all(tau > 0.05 * weight / 6):
                continue
            if rng.random() < 0.5:
                extra[int(rng.integers(m))] = rng.uniform(0.0005, 0.003)
        return RunSpec(index, Path(robot_file), traj, float(rng.uniform(*GAIN_RANGE)),
                       float(rng.uniform(*TIME_CONSTANT_RANGE)), float(rng.choice(INNER_PERIODS)),
                       int(rng.choice(INNER_PER_OUTER)), extra, float(duration), kind=kind)
    raise RuntimeError(f"{robot_file}: no start pose with 6 cables under tension found")


@dataclass
class Sample:
    """One check of a FEASIBLE verdict at one time; ``outcome`` is 'agree', 'disagree',
    'undecidable' (float solver within its tolerance of a tangency) or 'solver_failed'."""

    run: int
    sequence: int
    t: float  # s, absolute simulated time
    verdict_taut: tuple[int, ...]
    reference_taut: tuple[int, ...] | None
    outcome: str
    detail: str


@dataclass
class SweepResult:
    """Counts of a sweep (or of one run) and the samples that did not agree."""

    runs: int = 0
    segments: int = 0
    checked_segments: int = 0
    samples: int = 0
    disagreements: list[Sample] = field(default_factory=list)
    undecidable: list[Sample] = field(default_factory=list)
    solver_failures: list[Sample] = field(default_factory=list)
    status_counts: dict[str, int] = field(default_factory=dict)
    events: int = 0
    certified_events: int = 0
    configurations: set[str] = field(default_factory=set)
    initial_not_certified: int = 0
    wall_tracker: float = 0.0  # s
    wall_reference: float = 0.0  # s
    lines: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)  # segments not certified / events not certified, why

    def merge(self, other: SweepResult) -> None:
        """Add the runs and counts of ``other`` to this result."""
        self.runs += other.runs
        self.segments += other.segments
        self.checked_segments += other.checked_segments
        self.samples += other.samples
        self.disagreements += other.disagreements
        self.undecidable += other.undecidable
        self.solver_failures += other.solver_failures
        for k, v in other.status_counts.items():
            self.status_counts[k] = self.status_counts.get(k, 0) + v
        self.events += other.events
        self.certified_events += other.certified_events
        self.configurations |= other.configurations
        self.initial_not_certified += other.initial_not_certified
        self.wall_tracker += other.wall_tracker
        self.wall_reference += other.wall_reference
        self.lines += other.lines
        self.notes += other.notes

    def summary(self) -> str:
        """The figures, one per line; the first line is
        ``checked N segments (M samples), disagreements D``."""
        out = [
            f"checked {self.checked_segments} segments ({self.samples} samples), "
            f"disagreements {len(self.disagreements)}",
            f"undecidable by the float solver: {len(self.undecidable)} samples (within its tolerance of a tangency)",
            f"float solver failures: {len(self.solver_failures)} samples",
            f"runs {self.runs}, segments {self.segments}, statuses "
            + ", ".join(f"{k} {v}" for k, v in sorted(self.status_counts.items())),
            f"configuration changes {self.events} ({self.certified_events} certified); configurations seen: "
            + " ".join(sorted(self.configurations)),
            f"wall: tracker {self.wall_tracker:.1f} s, float reference {self.wall_reference:.1f} s",
        ]
        for note in self.notes[:30]:
            out.append(f"  not certified: {note}")
        if len(self.notes) > 30:
            out.append(f"  ... {len(self.notes) - 30} more segments not certified")
        for title, items in (("DISAGREEMENT", self.disagreements), ("undecidable", self.undecidable),
                             ("solver failed", self.solver_failures)):
            for s in items[:50]:
                out.append(f"  {title}: run {s.run} segment {s.sequence} t = {s.t:.12f} s: certified "
                           f"{params.configuration_label(s.verdict_taut)}, float "
                           f"{params.configuration_label(s.reference_taut) if s.reference_taut is not None else '?'}"
                           f": {s.detail}")
            if len(items) > 50:
                out.append(f"  ... {len(items) - 50} more {title} samples")
        return "\n".join(out)


@dataclass(frozen=True)
class Tolerances:
    """Tolerances of the float comparison (m, N)."""

    position: float = 1e-8  # m, box containment of the reference points
    tension_rel: float = 1e-7  # relative, tension containment
    tension_abs: float = 1e-6  # N
    margin: float = 1e-9  # m, slack margin containment
    margin_tangency: float = 1e-7  # m: a smaller slack margin is below the float solver's resolution
    tension_tangency: float = 1e-2  # N: a smaller tension is below the float solver's resolution


def _near_tangency(sol: Solution, tol: Tolerances) -> bool:
    """The configuration's float solution is within the float solver's resolution of a change:
    smallest slack margin or smallest tension (in absolute value) below the tangency tolerances."""
    return abs(sol.min_slack_margin()) < tol.margin_tangency or abs(sol.min_tension()) < tol.tension_tangency


def _outside(lo: float, hi: float, x: float, tol: float) -> bool:
    return not (lo - tol <= x <= hi + tol)


def check_verdict(ref: Any, robot: Mapping[str, Any], v: Verdict, rho: ArrayF, p0: ArrayF, R0: ArrayF,
                  tol: Tolerances) -> tuple[str, str, tuple[int, ...] | None, Solution | None]:
    """Compare one FEASIBLE verdict at one time (lengths ``rho`` (m,) m) with the float reference
    warm-started at (p0, R0) (``ref``: ``solve``, ``equilibrium`` and ``active_tol``, m, the
    distance from a cable's length below which it counts as taut).  Returns ``(outcome, detail,
    reference taut set, solution of the verdict's configuration)``."""
    sol = ref.solve(v.taut, rho, p0, R0)
    start_p, start_R = (sol.p, sol.R) if sol is not None else (p0, R0)
    active_tol = tol.margin_tangency
    if sol is not None and sol.min_slack_margin() > 0:
        active_tol = min(active_tol, 0.1 * sol.min_slack_margin())
    eq = ref.equilibrium(rho, start_p, start_R, active_tol=active_tol)
    eq_taut = tuple(sorted(eq.taut))
    # SLSQP may stop outside the feasible set (a cable longer than its length by more than the
    # tolerance that defines "taut"): that is no quasi-static state, so its taut set is no
    # evidence either way (a solver failure); the verdict's own solution is still checked
    stretched = float(-np.min(eq.margins))
    eq_failed = stretched > ref.active_tol
    near = sol is not None and _near_tangency(sol, tol)
    problems: list[str] = []
    if sol is None:
        if eq_taut == v.taut:
            return "solver_failed", "energy minimum agrees, the configuration's square system did not converge", \
                eq_taut, None
        return "solver_failed", "the configuration's square system did not converge", eq_taut, None
    if sol.min_tension() <= 0:
        problems.append(f"float tension {sol.min_tension():.6g} N <= 0")
    if sol.min_slack_margin() <= 0:
        problems.append(f"float slack margin {sol.min_slack_margin():.6g} m <= 0")
    if eq_taut != v.taut and not eq_failed:
        problems.append(f"energy minimum has taut set {params.configuration_label(eq_taut)}")
    assert v.box is not None and v.tensions is not None and v.margins is not None
    x = sol.reference_points(robot)
    for i in range(12):
        if _outside(float(v.box.lo[i]), float(v.box.hi[i]), float(x[i]), tol.position):
            problems.append(f"reference coordinate {i} = {float(x[i])!r} m outside "
                            f"[{float(v.box.lo[i])!r}, {float(v.box.hi[i])!r}]")
    for c in range(len(rho)):
        if c in v.taut:
            t = float(sol.tensions[c])
            t_tol = tol.tension_abs + tol.tension_rel * abs(t)
            if _outside(float(v.tensions.lo[c]), float(v.tensions.hi[c]), t, t_tol):
                problems.append(f"tension of cable {c + 1} = {t!r} N outside "
                                f"[{float(v.tensions.lo[c])!r}, {float(v.tensions.hi[c])!r}]")
        else:
            g = float(sol.margins[c])
            if _outside(float(v.margins.lo[c]), float(v.margins.hi[c]), g, tol.margin):
                problems.append(f"margin of cable {c + 1} = {g!r} m outside "
                                f"[{float(v.margins.lo[c])!r}, {float(v.margins.hi[c])!r}]")
    if not problems and eq_failed:
        return ("solver_failed", f"energy minimum infeasible: a cable stretched by {stretched:.3g} m "
                f"(> active_tol {ref.active_tol:g} m); the configuration's solution agrees", eq_taut, sol)
    if not problems:
        return "agree", "", eq_taut, sol
    detail = "; ".join(problems) + (f" (smallest float slack margin {sol.min_slack_margin():.3g} m, "
                                    f"smallest tension {sol.min_tension():.3g} N)")
    return ("undecidable" if near else "disagree"), detail, eq_taut, sol


def start_run(spec: RunSpec, settings: TrackerSettings, reference: ReferenceFactory | None = None,
              ) -> tuple[Model, WinchController, Tracker, Solution]:
    """The model, winch controller and tracker of one run at t = 0, and the float solver's
    equilibrium at the first pose, whose taut set is the tracker's declared start (the tracker
    certifies it at the first segment or refuses it and acquires)."""
    robot_params = params.load_robot(spec.robot_file)
    ref = (reference or Reference)(robot_dict(robot_params))
    model = Model.from_params(robot_params)
    p, R = spec.trajectory.pose(0.0)
    rho0 = inverse_kinematics(model, p, R) + spec.extra_length
    eq0 = ref.equilibrium(rho0, p, R)
    ctl = WinchController(model, _Controller(spec.gain, spec.time_constant, spec.inner_period, spec.inner_per_outer),
                          spec.trajectory, rho0, np.zeros(model.n_cables))
    tracker = initial_tracker(model, settings, tuple(sorted(eq0.taut)), unknowns_from_pose(model, eq0.p, eq0.R))
    return model, ctl, tracker, eq0


def run_one(spec: RunSpec, *, samples_per_segment: int = 3, tolerances: Tolerances | None = None,
            reference: ReferenceFactory | None = None, tracker_file: Path | None = None,
            seed: int = 0, enumerate_every: int = 0) -> SweepResult:
    """Simulate, certify and check one run (see the module doc).  ``samples_per_segment``:
    times per FEASIBLE verdict (its two ends, then random interior points); ``enumerate_every``
    > 0 also checks every n-th sample by 6-subset enumeration (6-cable verdicts)."""
    tol = tolerances or Tolerances()
    robot_params = params.load_robot(spec.robot_file)
    robot = robot_dict(robot_params)
    ref = (reference or Reference)(robot)
    model = Model.from_params(robot_params)
    tracker_params = params.load_tracker(tracker_file or params.default_params_dir() / "tracker.yaml")
    settings = TrackerSettings.from_params(tracker_params)
    rng = np.random.default_rng(seed)
    res = SweepResult(runs=1)
    p, R = spec.trajectory.pose(0.0)
    rho0 = inverse_kinematics(model, p, R) + spec.extra_length
    eq0 = ref.equilibrium(rho0, p, R)
    taut0 = tuple(sorted(eq0.taut))
    label0 = params.configuration_label(taut0)
    res.lines.append(spec.describe() + f"; initial configuration (float solver) {label0}")
    ctl = WinchController(model, _Controller(spec.gain, spec.time_constant, spec.inner_period, spec.inner_per_outer),
                          spec.trajectory, rho0, np.zeros(model.n_cables))
    tracker = initial_tracker(model, settings, taut0, unknowns_from_pose(model, eq0.p, eq0.R))
    walk_p, walk_R = eq0.p, eq0.R
    n_seg = round(spec.duration / spec.inner_period)
    bounds = spec.bounds
    brng = np.random.default_rng(seed + 104729)
    for k in range(n_seg):
        true_seg: WinchSegment = ctl.next_segment()
        seg = true_seg if bounds is None else bounds.measure(true_seg, brng)
        t0 = time.perf_counter()
        rep = tracker.process(seg)
        res.wall_tracker += time.perf_counter() - t0
        _count_report(res, spec, k, seg, rep, tracker)
        v = rep.verdict
        if rep.status != Status.FEASIBLE or v is None or v.status != Status.FEASIBLE:
            continue
        res.checked_segments += 1
        inner = sorted(float(s) for s in rng.uniform(v.s_lo, v.s_hi, max(0, samples_per_segment - 2)))
        times = ([v.s_lo, v.s_hi] if samples_per_segment >= 2 else [v.s_hi]) + inner
        t1 = time.perf_counter()
        # the simulated history first (it carries the walk), then corners of the bounds
        others = [] if bounds is None else bounds.corners(seg, brng)
        for s, hist in [(s, h) for s in sorted(set(times)) for h in [true_seg, *others]]:
            walk_p, walk_R = _check_sample(res, spec, ref, robot, model, v, seg, s, hist, hist is true_seg,
                                           walk_p, walk_R, tol, enumerate_every)
        res.wall_reference += time.perf_counter() - t1
    res.lines.append(
        f"  run {spec.index}: {res.segments} segments, checked {res.checked_segments} ({res.samples} samples), "
        f"disagreements {len(res.disagreements)}, undecidable {len(res.undecidable)}, "
        f"solver failures {len(res.solver_failures)}, events {res.events}, final configuration "
        f"{params.configuration_label(tracker.taut) if tracker.taut is not None else 'none'}, "
        + ", ".join(f"{k} {v}" for k, v in sorted(res.status_counts.items()))
        + f" (tracker {res.wall_tracker:.1f} s, reference {res.wall_reference:.1f} s)"
    )
    return res


def _count_report(res: SweepResult, spec: RunSpec, k: int, seg: WinchSegment, rep: SegmentReport,
                  tracker: Tracker) -> None:
    """Count the tracker's report of the run's k-th segment in ``res`` (statuses, events,
    configurations, the notes on what is not certified)."""
    res.segments += 1
    name = Status(rep.status).name
    res.status_counts[name] = res.status_counts.get(name, 0) + 1
    res.events += len(rep.events)
    res.certified_events += sum(1 for e in rep.events if e.certified)
    if k == 0 and rep.status != Status.FEASIBLE and not rep.events:
        res.initial_not_certified += 1
    if k == 0 and tracker.declared_start is not None and not tracker.declared_start.proved:
        # the float solver's start refused by the certifier (it acquires instead)
        res.notes.append(f"run {spec.index}: {tracker.declared_start.reason}")
    if rep.taut is not None:
        res.configurations.add(params.configuration_label(rep.taut))
    if rep.status != Status.FEASIBLE or any(not e.certified for e in rep.events):
        res.notes.append(f"run {spec.index} segment {seg.sequence} [{seg.start:.6f}, {seg.end:.6f}] s "
                         f"{name}: {rep.reason or 'uncertified event: ' + '; '.join(e.reason for e in rep.events)}")


def _check_sample(res: SweepResult, spec: RunSpec, ref: Any, robot: Mapping[str, Any], model: Model, v: Verdict,
                  seg: WinchSegment, s: float, hist: WinchSegment, simulated: bool, walk_p: ArrayF,
                  walk_R: ArrayF, tol: Tolerances, enumerate_every: int) -> tuple[ArrayF, ArrayF]:
    """Check the FEASIBLE verdict ``v`` of ``seg`` at segment offset s against the float
    reference on the history ``hist`` (the ``simulated`` one, or a corner of the bounds), and
    every ``enumerate_every``-th agreeing sample by 6-subset enumeration; the sample is counted
    in ``res``.  Returns the float pose walked on (from the simulated history's solution)."""
    rho = hist.length_at(s)
    outcome, detail, eq_taut, sol = check_verdict(ref, robot, v, rho, walk_p, walk_R, tol)
    if not simulated:
        detail = (detail + "; " if detail else "") + "corner history of the bounds"
    elif sol is not None and outcome in ("agree", "undecidable"):
        walk_p, walk_R = sol.p, sol.R
    if (enumerate_every and outcome == "agree" and len(v.taut) == 6 and model.n_cables <= 8
            and res.samples % enumerate_every == 0):
        subsets = ref.feasible_six_subsets(rho, walk_p + 1e-3, walk_R)
        if v.taut not in subsets:
            near = sol is not None and _near_tangency(sol, tol)
            outcome = "undecidable" if near else "disagree"
            detail = ("6-subset enumeration finds " + str([params.configuration_label(x) for x in subsets])
                      + (f" (smallest float slack margin {sol.min_slack_margin():.3g} m, smallest tension "
                         f"{sol.min_tension():.3g} N)" if sol is not None else ""))
    res.samples += 1
    sample = Sample(spec.index, seg.sequence, seg.start + s, v.taut, eq_taut, outcome, detail)
    {"disagree": res.disagreements, "undecidable": res.undecidable,
     "solver_failed": res.solver_failures}.get(outcome, []).append(sample)
    return walk_p, walk_R


def sweep_specs(robot_files: Sequence[Path], n_trajectories: int, duration: float, *, seed: int = 1,
                slack_range: tuple[float, float] = (0.0005, 0.02), bounds: Bounds | str | None = None,
                kinds: Sequence[str] = ("fourier",)) -> list[RunSpec]:
    """The runs of :func:`run_sweep`, drawn in order from ``seed`` (the same whatever runs them)."""
    rng = np.random.default_rng(seed)
    brng = np.random.default_rng(seed + 7919)
    specs = []
    for i in range(n_trajectories):
        spec = random_spec(i, rng, Path(robot_files[i % len(robot_files)]), duration, slack_range=slack_range,
                           kind=kinds[i % len(kinds)])
        if bounds == "random":
            spec = dataclasses.replace(spec, bounds=Bounds.random(brng, spec.inner_period))
        elif isinstance(bounds, Bounds):
            spec = dataclasses.replace(spec, bounds=bounds)
        specs.append(spec)
    return specs


def batch_task(payload: tuple[RunSpec, dict[str, Any]]) -> dict[str, Any]:
    """One run of the sweep as a batch task (:mod:`cdpr_monitor.batch`): ``payload`` is the
    run and :func:`run_one`'s keyword arguments; the row's figures (verdict AGREE when no
    sample disagrees)."""
    spec, kwargs = payload
    r = run_one(spec, **kwargs)
    good = sum(n for k, n in r.status_counts.items() if k in ("FEASIBLE", "NEAR_TAUT"))
    bad = [f"segment {x.sequence} t = {x.t:.12f} s: certified {params.configuration_label(x.verdict_taut)}, float "
           f"{params.configuration_label(x.reference_taut) if x.reference_taut is not None else '?'}: {x.detail}"
           for x in r.disagreements]
    return {"verdict": "DISAGREE" if bad else "AGREE", "changes": r.events, "certified_changes": r.certified_events,
            "segments": r.segments, "certified_share": good / r.segments if r.segments else None,
            "detail": "; ".join(bad[:5]) or (r.notes[0] if r.notes else ""), "run": spec.describe(),
            "checked_segments": r.checked_segments, "samples": r.samples, "disagreements": len(r.disagreements),
            "undecidable": len(r.undecidable), "solver_failures": len(r.solver_failures),
            "status_counts": r.status_counts, "not_certified": len(r.notes)}


def _batch_sweep(a: argparse.Namespace, files: Sequence[Path], bounds: Bounds | str | None,
                 kinds: Sequence[str]) -> int:
    """The sweep's runs as tasks on dask.distributed (``--workers``/``--scheduler``/``--out``):
    one row per run, the totals printed; exit 1 on any disagreement, 2 on a failed run."""
    import json

    from cdpr_monitor.batch import BatchError, Task, file_fingerprint, run_batch, summary_line

    specs = sweep_specs(files, a.trajectories, a.duration, seed=a.seed, bounds=bounds, kinds=kinds)
    runner = f"{batch_task.__module__}:{batch_task.__name__}"
    common = {"seed": a.seed, "trajectories": a.trajectories, "duration": a.duration, "samples": a.samples,
              "enumerate_every": a.enumerate_every, "robots": [str(f) for f in files], "bounds": a.bounds,
              "histories": a.histories, "kinds": list(kinds)}
    tasks = []
    for i, spec in enumerate(specs):
        kwargs = {"samples_per_segment": a.samples, "seed": a.seed * 1000 + i, "enumerate_every": a.enumerate_every}
        fp = file_fingerprint({**common, "run": i, **{f"robot{j}": str(f) for j, f in enumerate(files)}})
        tasks.append(Task(i, f"run {i}", "sweep", runner, (spec, kwargs), fp))
    try:
        res = run_batch(tasks, None if a.out is None else Path(a.out), workers=a.workers, scheduler=a.scheduler,
                        restart=a.restart, progress=a.progress)
    except BatchError as err:
        print(f"cdpr-sweep: {err}", file=sys.stderr)
        return 2
    totals: dict[str, int] = {}
    for r in res.rows:
        for k, v in json.loads(r["figures"] or "{}").items():
            if isinstance(v, int):
                totals[k] = totals.get(k, 0) + v
        print(f"{r['input']}: {r['status']} {r['verdict'] or ''} {r['segments']} segments, "
              f"{r['certified_changes']}/{r['changes']} changes certified {r['detail'] or ''}".rstrip())
    print(f"checked {totals.get('checked_segments', 0)} segments ({totals.get('samples', 0)} samples), "
          f"disagreements {totals.get('disagreements', 0)}")
    print(f"undecidable by the float solver: {totals.get('undecidable', 0)} samples; float solver failures: "
          f"{totals.get('solver_failures', 0)} samples")
    print(summary_line(res) + (f"; table {a.out}" if a.out else ""))
    if res.interrupted:
        return 130
    if any(r["status"] != "ok" for r in res.rows):
        return 2
    return 1 if totals.get("disagreements", 0) else 0


def run_sweep(robot_files: Sequence[Path], n_trajectories: int, duration: float, *, seed: int = 1,
              samples_per_segment: int = 3, reference: ReferenceFactory | None = None,
              tolerances: Tolerances | None = None, enumerate_every: int = 0,
              slack_range: tuple[float, float] = (0.0005, 0.02),
              progress: Callable[[str], None] | None = None,
              bounds: Bounds | str | None = None, kinds: Sequence[str] = ("fourier",)) -> SweepResult:
    """``n_trajectories`` random runs of ``duration`` s each, alternating over ``robot_files``
    and over the trajectory ``kinds`` (:data:`TRAJECTORY_KINDS`; see :func:`random_spec` for
    ``slack_range``, m, and :func:`run_one`).  ``bounds``: measured
    inputs, the same for every run, or ``"random"`` (:meth:`Bounds.random` per run; the runs'
    trajectories and settings are those of the sweep without bounds)."""
    total = SweepResult()
    for i, spec in enumerate(sweep_specs(robot_files, n_trajectories, duration, seed=seed, slack_range=slack_range,
                                         bounds=bounds, kinds=kinds)):
        one = run_one(spec, samples_per_segment=samples_per_segment, tolerances=tolerances,
                      reference=reference, seed=seed * 1000 + i, enumerate_every=enumerate_every)
        total.merge(one)
        if progress is not None:
            for line in one.lines:
                progress(line)
    return total


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: run the sweep, print the figures, exit 1 on any disagreement."""
    parser = argparse.ArgumentParser(prog="python -m cdpr_tools.sweep", description=__doc__.split("\n\n")[0])
    parser.add_argument("--trajectories", type=int, default=20, help="number of random runs (default 20)")
    parser.add_argument("--duration", type=float, default=0.2, help="simulated s per run (default 0.2)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--samples", type=int, default=3, help="times checked per FEASIBLE verdict (default 3)")
    parser.add_argument("--enumerate-every", type=int, default=10,
                        help="also check every n-th sample by 6-subset enumeration (0 = never; default 10)")
    parser.add_argument("--robots", default="cogiro.yaml,robot_6cable.yaml",
                        help="comma-separated robot files (relative to the params folder or paths)")
    parser.add_argument("--bounds", default=None, metavar="LE,VE,SPREAD|random",
                        help="measured inputs: start lengths within +-LE m, velocities within +-VE m/s, time "
                             "constant within +-SPREAD (relative); 'random': drawn per run (Bounds.random)")
    parser.add_argument("--histories", type=int, default=2,
                        help="with --bounds: corner histories checked per sample besides the simulated one")
    parser.add_argument("--kinds", default="fourier",
                        help="comma-separated random trajectory kinds, run i takes kind i modulo their number: "
                             f"{', '.join(TRAJECTORY_KINDS)} (default fourier; scripts/sweep.sh: all three)")
    batch = parser.add_argument_group("batch: the runs as tasks on dask.distributed (cdpr_monitor.batch)")
    batch.add_argument("--workers", type=int, default=None, metavar="N",
                       help="run on a local cluster of N worker processes (a batch; default one per core with "
                       "--out or --scheduler)")
    batch.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT", help="run on this Dask scheduler")
    batch.add_argument("--out", default=None, metavar="TABLE",
                       help="write one row per run to TABLE.csv, .json or .parquet (resumable: a rerun skips "
                       "the rows done)")
    batch.add_argument("--restart", action="store_true", help="with --out: run every row again")
    batch.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                       help="progress bar on stderr (default: when stderr is a terminal)")
    a = parser.parse_args(argv)
    kinds = [k.strip() for k in a.kinds.split(",") if k.strip()]
    if not kinds or any(k not in TRAJECTORY_KINDS for k in kinds):
        parser.error(f"--kinds {a.kinds!r}: expected a comma-separated list of {', '.join(TRAJECTORY_KINDS)}")
    try:
        bounds: Bounds | str | None = None if a.bounds is None else (Bounds.parse(a.bounds, a.histories) or "random")
    except ValueError as err:
        parser.error(str(err))
    if bounds == "random" and a.histories != 2:
        parser.error("--histories with --bounds random: not supported (2 corner histories per sample)")
    files = []
    for name in a.robots.split(","):
        path = Path(name)
        files.append(path if path.is_file() else params.default_params_dir() / name)
    if a.workers is not None or a.scheduler is not None or a.out is not None:
        if a.workers is not None and a.workers < 1:
            parser.error(f"--workers {a.workers}: expected >= 1")
        return _batch_sweep(a, files, bounds, kinds)
    t0 = time.perf_counter()
    res = run_sweep(files, a.trajectories, a.duration, seed=a.seed, samples_per_segment=a.samples,
                    enumerate_every=a.enumerate_every, progress=lambda s: print(s, flush=True), bounds=bounds,
                    kinds=kinds)
    print(res.summary())
    print(f"sweep took {time.perf_counter() - t0:.1f} s wall")
    return 1 if res.disagreements else 0


if __name__ == "__main__":
    sys.exit(main())
