"""Float (numpy/scipy, non-interval) quasi-static reference solvers.

Independent of ``cdpr_monitor``. Pose = platform position ``p`` (world frame, m) and
rotation ``R`` (platform -> world), rotations parametrised by world-frame rotation
vectors ``w`` relative to a reference rotation: ``R = exp([w]x) R0``.

Two independent ways of finding which cables are taut for given cable lengths ``rho``:

* :func:`equilibrium_by_energy` -- the quasi-static pose is a local minimum of the
  potential energy ``-M g . C`` under the unilateral constraints ``|A_i B_i| <= rho_i``
  for ALL cables; the taut set is the set of active constraints with positive
  multipliers (tensions).
* :func:`feasible_six_subsets` / :func:`five_cable_equilibria` -- brute-force enumeration
  of all cable subsets: pose by Newton, tensions by linear algebra, keep the subsets with
  all tensions > 0 and all other cables slack.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from itertools import combinations
from typing import Any

import numpy as np
from scipy.optimize import minimize, nnls
from scipy.spatial.transform import Rotation

ACTIVE_TOL = 1e-7
"""A constraint is active (cable at full length) if ``|rho_i - |A_i B_i|| < ACTIVE_TOL`` (m)."""

TENSION_TOL = 1e-6
"""An active cable is taut if its recovered tension exceeds this value (N)."""

__all__ = [
    "ACTIVE_TOL",
    "TENSION_TOL",
    "attachment_points",
    "equilibrium_by_energy",
    "feasible_six_subsets",
    "five_cable_equilibria",
    "margins",
    "newton_pose",
    "tensions_for",
]


def _expm(w: np.ndarray) -> np.ndarray:
    return Rotation.from_rotvec(np.asarray(w, dtype=float)).as_matrix()


def _skew(a: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def _left_jacobian(w: np.ndarray) -> np.ndarray:
    """SO(3) left Jacobian: exp([w + dw]x) = exp([J_l(w) dw]x) exp([w]x) + O(dw^2)."""
    t = float(np.linalg.norm(w))
    K = _skew(w)
    if t < 1e-6:
        return np.eye(3) + 0.5 * K + K @ K / 6.0
    return np.eye(3) + (1.0 - np.cos(t)) / t**2 * K + (t - np.sin(t)) / t**3 * (K @ K)


def attachment_points(robot: Mapping[str, Any], p: np.ndarray, R: np.ndarray) -> np.ndarray:
    """World attachment points B_i = p + R b_i, shape (m, 3) (m)."""
    return np.asarray(p, dtype=float) + robot["b"] @ np.asarray(R, dtype=float).T


def margins(robot: Mapping[str, Any], rho: Sequence[float], p: np.ndarray, R: np.ndarray) -> np.ndarray:
    """``rho_i - |A_i B_i|`` for all m cables (m); > 0 slack, 0 taut, < 0 infeasible."""
    B = attachment_points(robot, p, R)
    return np.asarray(rho, dtype=float) - np.linalg.norm(robot["A"] - B, axis=1)


def _wrench(
    robot: Mapping[str, Any], p: np.ndarray, R: np.ndarray, cables: Sequence[int]
) -> tuple[np.ndarray, np.ndarray]:
    """Unit wrench matrix (6 x n; [u_i; (B_i - C) x u_i], moments about C) and M g wrench."""
    B = attachment_points(robot, p, R)
    C = p + R @ robot["com"]
    cols = []
    for i in cables:
        d = robot["A"][i] - B[i]
        u = d / np.linalg.norm(d)
        cols.append(np.concatenate([u, np.cross(B[i] - C, u)]))
    H = np.array(cols).T if cols else np.zeros((6, 0))
    W = np.concatenate([robot["mass"] * robot["gravity"], np.zeros(3)])
    return H, W


def tensions_for(
    robot: Mapping[str, Any], p: np.ndarray, R: np.ndarray, cables: Sequence[int], nonneg: bool = False
) -> tuple[np.ndarray, float]:
    """Tensions (N) of ``cables`` balancing gravity at pose (p, R), and the wrench residual.

    Least squares (``nonneg=False``) or NNLS (``nonneg=True``) on ``H tau = -M g``.
    """
    H, W = _wrench(robot, p, R, cables)
    if nonneg:
        tau, _ = nnls(H, -W)
    else:
        tau = np.linalg.lstsq(H, -W, rcond=None)[0]
    return tau, float(np.linalg.norm(H @ tau + W))


def newton_pose(
    robot: Mapping[str, Any],
    cables: Sequence[int],
    rho: Sequence[float],
    p0: np.ndarray,
    R0: np.ndarray,
    *,
    max_iter: int = 50,
    tol: float = 1e-12,
) -> tuple[np.ndarray, np.ndarray] | None:
    """Float Newton on ``|B_i - A_i|^2 = rho_i^2`` for 6 cables; None if no convergence.

    Unknowns: p (m) and a world rotation vector update (rad), ``R <- exp([w]x) R``.
    """
    p = np.array(p0, dtype=float)
    R = np.array(R0, dtype=float)
    rho = np.asarray(rho, dtype=float)
    idx = list(cables)
    for _ in range(max_iter):
        r = robot["b"][idx] @ R.T
        d = p + r - robot["A"][idx]
        F = np.einsum("ij,ij->i", d, d) - rho[idx] ** 2
        if np.max(np.abs(F)) < tol * max(1.0, float(np.max(rho[idx] ** 2))):
            return p, R
        J = np.hstack([2 * d, 2 * np.cross(r, d)])
        try:
            delta = np.linalg.solve(J, -F)
        except np.linalg.LinAlgError:
            return None
        step = np.linalg.norm(delta)
        if not np.isfinite(step):
            return None
        if step > 0.5:
            delta *= 0.5 / step
        p = p + delta[:3]
        R = _expm(delta[3:]) @ R
    return None


def equilibrium_by_energy(
    robot: Mapping[str, Any],
    rho: Sequence[float],
    p0: np.ndarray,
    R0: np.ndarray,
    *,
    active_tol: float = ACTIVE_TOL,
    tension_tol: float = TENSION_TOL,
    method: str = "SLSQP",
) -> tuple[np.ndarray, np.ndarray, frozenset[int], dict[int, float]]:
    """Quasi-static pose as a local minimum of the potential energy, started from (p0, R0).

    Minimises ``E = -M g . C(p, R)`` (J; = M 9.81 z_C for g = (0, 0, -9.81)), scaled by
    ``1/(M |g|)``, over (p, w) with ``R = exp([w]x) R0`` subject to, for ALL m cables,
    ``(rho_i^2 - |A_i B_i|^2) / (2 rho_i) >= 0`` (m, ~ the length margin). Analytic
    gradients (SO(3) left Jacobian). SLSQP with ftol 1e-16.

    Returns:
        ``(p, R, taut, tensions)``: p (3,) world (m), R (3, 3), ``taut`` = zero-based
        indices with ``|rho_i - |A_i B_i|| < active_tol`` (default 1e-7 m) AND positive
        tension (> ``tension_tol`` N) recovered by NNLS on the active set, and
        ``tensions`` dict cable -> N for the taut cables.
    """
    A, b = robot["A"], robot["b"]
    c = robot["com"]
    g = robot["gravity"]
    gn = g / np.linalg.norm(g)
    rho = np.asarray(rho, dtype=float)
    p0 = np.asarray(p0, dtype=float)
    R0 = np.asarray(R0, dtype=float)

    def unpack(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return p0 + x[:3], _expm(x[3:]) @ R0, _left_jacobian(x[3:])

    def fun(x: np.ndarray) -> float:
        p, R, _ = unpack(x)
        return float(-gn @ (p + R @ c))

    def jac(x: np.ndarray) -> np.ndarray:
        p, R, Jl = unpack(x)
        rc = R @ c
        return np.concatenate([-gn, -Jl.T @ np.cross(rc, gn)])

    def cons(x: np.ndarray) -> np.ndarray:
        p, R, _ = unpack(x)
        d = p + b @ R.T - A
        return (rho**2 - np.einsum("ij,ij->i", d, d)) / (2 * rho)

    def cons_jac(x: np.ndarray) -> np.ndarray:
        p, R, Jl = unpack(x)
        r = b @ R.T
        d = p + r - A
        gp = -d / rho[:, None]
        gw = -(np.cross(r, d) @ Jl) / rho[:, None]
        return np.hstack([gp, gw])

    x0 = np.zeros(6)
    res = minimize(
        fun,
        x0,
        jac=jac,
        method=method,
        constraints=[{"type": "ineq", "fun": cons, "jac": cons_jac}],
        options={"ftol": 1e-16, "maxiter": 1000},
    )
    p, R, _ = unpack(res.x)
    marg = margins(robot, rho, p, R)
    active = [i for i in range(len(rho)) if abs(marg[i]) < active_tol]
    tau, _ = tensions_for(robot, p, R, active, nonneg=True) if active else (np.zeros(0), 0.0)
    tensions = {i: float(t) for i, t in zip(active, tau) if t > tension_tol}
    return p, R, frozenset(tensions), tensions


def feasible_six_subsets(
    robot: Mapping[str, Any],
    rho: Sequence[float],
    p0: np.ndarray,
    R0: np.ndarray,
    *,
    max_dist: float = 0.5,
    margin_tol: float = 1e-9,
) -> list[tuple[tuple[int, ...], np.ndarray, np.ndarray, dict[int, float], np.ndarray]]:
    """All feasible 6-cable configurations near (p0, R0), by enumeration.

    For every 6-subset: float Newton pose from (p0, R0) (must converge with
    ``|p - p0| < max_dist`` m), tensions from the 6x6 statics system (all > 0 N), and all
    other cables slack (margin > ``margin_tol`` m).

    Returns:
        list of ``(subset, p, R, tensions, margins)`` with zero-based sorted ``subset``,
        p (3,) m, R (3, 3), ``tensions`` dict cable -> N, ``margins`` (m,) m.
    """
    m = len(rho)
    out = []
    for sub in combinations(range(m), 6):
        sol = newton_pose(robot, sub, rho, p0, R0)
        if sol is None:
            continue
        p, R = sol
        if np.linalg.norm(p - np.asarray(p0, dtype=float)) > max_dist:
            continue
        H, W = _wrench(robot, p, R, sub)
        try:
            tau = np.linalg.solve(H, -W)
        except np.linalg.LinAlgError:
            continue
        marg = margins(robot, rho, p, R)
        others = [i for i in range(m) if i not in sub]
        if np.all(tau > 0) and all(marg[i] > margin_tol for i in others):
            out.append((sub, p, R, {i: float(t) for i, t in zip(sub, tau)}, marg))
    return out


def _combined_newton(
    robot: Mapping[str, Any],
    cables: Sequence[int],
    rho: np.ndarray,
    p: np.ndarray,
    R: np.ndarray,
    lam: np.ndarray,
    max_iter: int = 60,
    tol: float = 1e-10,
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Float Newton on n length + 6 statics equations (unknowns p, w, lam = tau/|AB|)."""
    idx = list(cables)
    n = len(idx)
    Mg = robot["mass"] * robot["gravity"]
    for _ in range(max_iter):
        r = robot["b"][idx] @ R.T
        d = p + r - robot["A"][idx]
        rc = R @ robot["com"]
        e = r - rc
        F = np.concatenate(
            [
                np.einsum("ij,ij->i", d, d) - rho[idx] ** 2,
                Mg - lam @ d,
                -lam @ np.cross(e, d),
            ]
        )
        if np.max(np.abs(F)) < tol * 1e3:
            return p, R, lam
        J = np.zeros((n + 6, n + 6))
        J[:n, :3] = 2 * d
        J[:n, 3:6] = 2 * np.cross(r, d)
        for k in range(n):
            Kr, Kd, Ke = _skew(r[k]), _skew(d[k]), _skew(e[k])
            J[n : n + 3, :3] -= lam[k] * np.eye(3)
            J[n : n + 3, 3:6] += lam[k] * Kr
            J[n + 3 :, :3] -= lam[k] * Ke
            J[n + 3 :, 3:6] -= lam[k] * (Kd @ Ke - Ke @ Kr)
            J[n : n + 3, 6 + k] = -d[k]
            J[n + 3 :, 6 + k] = -np.cross(e[k], d[k])
        try:
            delta = np.linalg.solve(J, -F)
        except np.linalg.LinAlgError:
            return None
        step = np.linalg.norm(delta[:6])
        if not np.all(np.isfinite(delta)):
            return None
        if step > 0.5:
            delta *= 0.5 / step
        p = p + delta[:3]
        R = _expm(delta[3:6]) @ R
        lam = lam + delta[6:]
    return None


def five_cable_equilibria(
    robot: Mapping[str, Any],
    rho: Sequence[float],
    p0: np.ndarray,
    R0: np.ndarray,
    *,
    max_dist: float = 0.5,
    margin_tol: float = 1e-9,
) -> list[tuple[tuple[int, ...], np.ndarray, np.ndarray, dict[int, float], np.ndarray]]:
    """All feasible 5-cable equilibria near (p0, R0), by enumeration (paper II-E).

    For every 5-subset: float Newton on the square pose + tension system (5 length
    equations, 6 statics equations; tension guess by least squares at (p0, R0)); keep it
    if it converges within ``max_dist`` m of p0 with all 5 tensions > 0 N and the other
    cables slack (margin > ``margin_tol`` m). Same return format as
    :func:`feasible_six_subsets`.
    """
    rho = np.asarray(rho, dtype=float)
    m = len(rho)
    p0 = np.asarray(p0, dtype=float)
    R0 = np.asarray(R0, dtype=float)
    out = []
    for sub in combinations(range(m), 5):
        tau0, _ = tensions_for(robot, p0, R0, sub)
        B0 = attachment_points(robot, p0, R0)
        lam0 = tau0 / np.linalg.norm(robot["A"][list(sub)] - B0[list(sub)], axis=1)
        sol = _combined_newton(robot, sub, rho, p0.copy(), R0.copy(), lam0)
        if sol is None:
            continue
        p, R, lam = sol
        if np.linalg.norm(p - p0) > max_dist:
            continue
        marg = margins(robot, rho, p, R)
        B = attachment_points(robot, p, R)
        tau = lam * np.linalg.norm(robot["A"][list(sub)] - B[list(sub)], axis=1)
        others = [i for i in range(m) if i not in sub]
        if np.all(tau > 0) and all(marg[i] > margin_tol for i in others):
            out.append((sub, p, R, {i: float(t) for i, t in zip(sub, tau)}, marg))
    return out
