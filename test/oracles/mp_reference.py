"""High-precision (mpmath, 50 digits) reference solver for cable configurations.

Independent of ``cdpr_monitor`` by design: robot data come straight from the YAML file,
the winch formula and the kinematics are re-implemented here, and the pose is
parametrised by the platform position ``p`` (world frame, m) and a rotation matrix
``R`` (platform frame -> world frame) updated by rotation vectors, NOT by the
certifier's 12 world coordinates of B1..B4 (use :func:`pose_to_b1234` /
:attr:`ConfigurationResult.B_ref` to convert for comparison).

Model ("exact real-number model", all float inputs are taken as exact reals):

* cable i: exit point ``A_i`` (world, m), attachment ``b_i`` (platform frame, m);
  ``B_i = p + R b_i``; centre of mass ``C = p + R c``; gravity ``M g`` applied at C.
* winch (one control segment, ``s`` in s relative to the segment start):
  ``V(s) = Vc + (V0 - Vc) exp(-s/t_a)``, ``rho(s) = rho0 + int_0^s V``.
* taut cable: ``|A_i B_i| = rho_i`` and tension ``tau_i > 0``; slack: ``|A_i B_i| < rho_i``.
* quasi-static equilibrium: ``sum tau_i u_i + M g = 0`` and
  ``sum tau_i (B_i - C) x u_i = 0`` with ``u_i = (A_i - B_i)/|A_i - B_i|``.

Rotation updates are applied in the WORLD frame: ``R <- exp([w]x) R`` (Rodrigues).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mpmath
import numpy as np
import yaml
from mpmath import mp

DEFAULT_DPS = 50
"""Default working precision in decimal digits."""

RESIDUAL_TOL = mpmath.mpf("1e-40")
"""Maximum accepted residual norm of a converged configuration solve."""

__all__ = [
    "DEFAULT_DPS",
    "ConfigurationResult",
    "load_robot_yaml",
    "mp_event_time",
    "mp_length",
    "mp_lengths",
    "mp_solve_configuration",
    "pose_to_b1234",
    "rodrigues",
]


# ----------------------------------------------------------------------------- robot


def load_robot_yaml(path: str | Path) -> dict[str, Any]:
    """Read a robot YAML file (``robot:`` mapping) with ``yaml.safe_load``.

    Returns a dict with float numpy arrays and exact mpmath copies (mpf(float) is exact):

    * ``name`` (str), ``m`` (int, number of cables);
    * ``A`` (m, 3) exit points, world frame, m; ``b`` (m, 3) attachments, platform frame, m;
    * ``mass`` (kg), ``com`` (3,) centre of mass in the platform frame (m),
      ``gravity`` (3,) world frame (m/s^2);
    * ``ref`` the certifier's reference points, each a zero-based cable index (its
      attachment point) or a platform-frame point (3 floats, a virtual point), from the
      file's ``reference_points`` (default cables 1-4).  When the file gives none and its
      cables 1-4 are not usable, the certifier chooses them itself: set ``ref`` to the
      model's ``reference_points`` (platform frame) to express poses in its unknowns;
    * ``A_mp``, ``b_mp`` lists of 3x1 ``mp.matrix``; ``mass_mp`` mpf; ``com_mp``,
      ``gravity_mp`` 3x1 ``mp.matrix``.
    """
    with open(path, encoding="utf-8") as fh:
        data = yaml.safe_load(fh)
    rob = data.get("robot", data)
    cables = rob["cables"]
    A = np.array([[float(x) for x in c["exit_point"]] for c in cables], dtype=float)
    b = np.array([[float(x) for x in c["attachment_point"]] for c in cables], dtype=float)
    com = np.array([float(x) for x in rob["centre_of_mass"]], dtype=float)
    grav = np.array([float(x) for x in rob.get("gravity", [0.0, 0.0, -9.81])], dtype=float)
    mass = float(rob["platform_mass"])
    ref = [[float(x) for x in i] if isinstance(i, list) else int(i) - 1
           for i in rob.get("reference_points", [1, 2, 3, 4])]
    return {
        "name": str(rob.get("name", "")),
        "m": len(cables),
        "A": A,
        "b": b,
        "mass": mass,
        "com": com,
        "gravity": grav,
        "ref": ref,
        "A_mp": [_vec(a) for a in A],
        "b_mp": [_vec(x) for x in b],
        "mass_mp": mpmath.mpf(mass),
        "com_mp": _vec(com),
        "gravity_mp": _vec(grav),
    }


# ----------------------------------------------------------------------------- winch


def mp_length(rho0: Any, V0: Any, Vc: Any, t_a: Any, s: Any, dps: int = DEFAULT_DPS) -> mpmath.mpf:
    """Cable length (m) at time ``s`` (s, from the segment start) of the first-order winch.

    ``rho(s) = rho0 + V0 s + (Vc - V0) (s - t_a (1 - exp(-s/t_a)))``; rho0 in m, V0 and
    Vc in m/s, t_a in s. Float inputs are treated as exact reals; evaluated at ``dps``
    digits (``-expm1`` avoids the cancellation in ``1 - exp``).
    """
    with mp.workdps(dps + 10):
        rho0, V0, Vc, t_a, s = (mpmath.mpf(x) for x in (rho0, V0, Vc, t_a, s))
        val = rho0 + V0 * s + (Vc - V0) * (s + t_a * mpmath.expm1(-s / t_a))
    with mp.workdps(dps):
        return +val


def mp_lengths(segment: Mapping[str, Any], s: Any, dps: int = DEFAULT_DPS) -> list[mpmath.mpf]:
    """All m cable lengths (m) at time ``s`` of a segment dict (rho0, V0, Vc: (m,); t_a)."""
    rho0, V0, Vc = segment["rho0"], segment["V0"], segment["Vc"]
    return [mp_length(rho0[i], V0[i], Vc[i], segment["t_a"], s, dps) for i in range(len(rho0))]


# ----------------------------------------------------------------------------- linear algebra


def mp_translated_lengths(robot: Mapping[str, Any], p: Sequence[Any], dps: int = DEFAULT_DPS) -> list[float]:
    """The cable lengths |A_i - p - b_i| (m) of the platform at position ``p`` (m, world frame)
    with the identity orientation, computed at ``dps`` digits and rounded to the nearest float."""
    with mp.workdps(dps):
        pm = mpmath.matrix([mpmath.mpf(x) for x in p])
        out = []
        for i in range(robot["m"]):
            d = robot["A_mp"][i] - pm - robot["b_mp"][i]
            out.append(float(mpmath.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)))
    return out


def _vec(x: Sequence[Any]) -> mpmath.matrix:
    return mpmath.matrix([mpmath.mpf(v) if not isinstance(v, mpmath.mpf) else v for v in x])


def _cross(a: mpmath.matrix, b: mpmath.matrix) -> mpmath.matrix:
    return mpmath.matrix([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _dot(a: mpmath.matrix, b: mpmath.matrix) -> mpmath.mpf:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _skew(a: mpmath.matrix) -> mpmath.matrix:
    return mpmath.matrix([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])


def _norm(a: mpmath.matrix) -> mpmath.mpf:
    return mpmath.sqrt(sum(a[i] ** 2 for i in range(a.rows)))


def rodrigues(w: Sequence[Any] | mpmath.matrix) -> mpmath.matrix:
    """Rotation matrix ``exp([w]x)`` of a rotation vector ``w`` (rad), at current mp precision.

    Uses ``R = I + sin(t)/t K + 2 sin^2(t/2)/t^2 K^2`` (no cancellation for small t).
    """
    w = w if isinstance(w, mpmath.matrix) else _vec(w)
    K = _skew(w)
    t = _norm(w)
    if t == 0:
        return mpmath.eye(3)
    a = mpmath.sin(t) / t
    h = mpmath.sin(t / 2) / t
    return mpmath.eye(3) + a * K + 2 * h * h * (K * K)


def _as_mp_pose(p0: Any, R0: Any) -> tuple[mpmath.matrix, mpmath.matrix]:
    p = p0 if isinstance(p0, mpmath.matrix) else _vec(np.asarray(p0, dtype=object).ravel())
    if isinstance(R0, mpmath.matrix):
        R = R0.copy()
    else:
        R = mpmath.matrix([[mpmath.mpf(float(x)) for x in row] for row in np.asarray(R0)])
    return p.copy(), R


def pose_to_b1234(robot: Mapping[str, Any], p: Any, R: Any) -> mpmath.matrix:
    """World coordinates (m) of the certifier's reference points as a 12x1 ``mp.matrix``.

    Order: B_ref[0].x, .y, .z, B_ref[1].x, ... with ``ref`` = ``robot["ref"]`` (cable
    indices or platform-frame points).
    """
    p, R = _as_mp_pose(p, R)
    out: list[mpmath.mpf] = []
    for i in robot["ref"]:
        bi = robot["b_mp"][i] if isinstance(i, int | np.integer) else _vec([float(x) for x in i])
        Bi = p + R * bi
        out.extend([Bi[0], Bi[1], Bi[2]])
    return mpmath.matrix(out)


# ----------------------------------------------------------------------------- result


@dataclass
class ConfigurationResult:
    """Converged configuration solve (all mpf at the working precision).

    Attributes:
        taut: zero-based indices of the taut (dominant) cables, sorted.
        p: 3x1 platform position, world frame (m).
        R: 3x3 rotation platform frame -> world frame.
        tensions: cable index -> tension (N), for the taut cables.
        B: m x 3 world attachment points (m), row i = B_i.
        margins: m values ``rho_i - |A_i B_i|`` (m); ~0 for taut cables, >0 if slack.
        residual: infinity norm of the solved equations (m^2 for lengths, N / N m statics).
        iterations: Newton iterations used.
        B_ref: 12x1 world coordinates of the reference points (for the certifier).
    """

    taut: tuple[int, ...]
    p: mpmath.matrix
    R: mpmath.matrix
    tensions: dict[int, mpmath.mpf]
    B: mpmath.matrix
    margins: list[mpmath.mpf]
    residual: mpmath.mpf
    iterations: int
    B_ref: mpmath.matrix = field(repr=False)

    def p_float(self) -> np.ndarray:
        """Position as a float (3,) array (m)."""
        return np.array([float(x) for x in self.p])

    def R_float(self) -> np.ndarray:
        """Rotation as a float (3, 3) array."""
        return np.array([[float(self.R[i, j]) for j in range(3)] for i in range(3)])


# ----------------------------------------------------------------------------- solvers


def _wrench_columns(
    robot: Mapping[str, Any], p: mpmath.matrix, R: mpmath.matrix, taut: Sequence[int]
) -> tuple[mpmath.matrix, mpmath.matrix]:
    """Unit wrench matrix H (6 x n, columns [u_i; (B_i - C) x u_i]) and gravity wrench."""
    C = p + R * robot["com_mp"]
    H = mpmath.matrix(6, len(taut))
    for k, i in enumerate(taut):
        Bi = p + R * robot["b_mp"][i]
        d = robot["A_mp"][i] - Bi
        u = d / _norm(d)
        mom = _cross(Bi - C, u)
        for r in range(3):
            H[r, k] = u[r]
            H[3 + r, k] = mom[r]
    Mg = robot["mass_mp"] * robot["gravity_mp"]
    W = mpmath.matrix([Mg[0], Mg[1], Mg[2], 0, 0, 0])
    return H, W


def _newton_geometry(
    robot: Mapping[str, Any],
    taut: Sequence[int],
    rho: Sequence[mpmath.mpf],
    p: mpmath.matrix,
    R: mpmath.matrix,
    tol: mpmath.mpf,
    max_iter: int,
) -> tuple[mpmath.matrix, mpmath.matrix, mpmath.mpf, int]:
    """Newton on |B_i - A_i|^2 - rho_i^2 = 0 (6 cables) in (p, world rotation vector)."""
    A, b = robot["A_mp"], robot["b_mp"]
    res = mpmath.inf
    for it in range(max_iter + 1):
        F = mpmath.matrix(6, 1)
        J = mpmath.matrix(6, 6)
        for k, i in enumerate(taut):
            r = R * b[i]
            d = p + r - A[i]
            F[k] = _dot(d, d) - rho[k] ** 2
            rd = _cross(r, d)
            for c in range(3):
                J[k, c] = 2 * d[c]
                J[k, 3 + c] = 2 * rd[c]
        res = mpmath.norm(F, mpmath.inf)
        if res < tol:
            return p, R, res, it
        if it == max_iter:
            break
        delta = mpmath.lu_solve(J, -F)
        step = mpmath.norm(delta, 2)
        if step > 0.5:  # crude damping far from the solution
            delta = delta * (mpmath.mpf("0.5") / step)
        p = p + delta[0:3, 0]
        R = rodrigues(delta[3:6, 0]) * R
    raise RuntimeError(f"geometric Newton failed for taut={tuple(taut)}: residual {res}")


def _combined_system(
    robot: Mapping[str, Any],
    taut: Sequence[int],
    rho: Sequence[mpmath.mpf],
    p: mpmath.matrix,
    R: mpmath.matrix,
    lam: mpmath.matrix,
) -> tuple[mpmath.matrix, mpmath.matrix]:
    """Equations and analytic Jacobian of the (6 + n) pose/tension system.

    Unknown tensions are written ``tau_i = lam_i |A_i - B_i|`` (``lam`` in N/m) so that
    ``tau_i u_i = lam_i (A_i - B_i)``; the equations are

    * ``|B_i - A_i|^2 - rho_i^2 = 0`` (n, m^2),
    * ``-sum lam_i d_i + M g = 0`` (3, N), ``d_i = B_i - A_i``,
    * ``-sum lam_i e_i x d_i = 0`` (3, N m), ``e_i = B_i - C`` (moments about C).

    Jacobian columns: dp (3), world rotation vector w (3), dlam (n).
    """
    n = len(taut)
    A, b = robot["A_mp"], robot["b_mp"]
    rc = R * robot["com_mp"]
    Mg = robot["mass_mp"] * robot["gravity_mp"]
    F = mpmath.matrix(n + 6, 1)
    J = mpmath.matrix(n + 6, n + 6)
    Ff = Mg.copy()
    Fm = mpmath.matrix(3, 1)
    I3 = mpmath.eye(3)
    dFf_dp = mpmath.matrix(3, 3)
    dFf_dw = mpmath.matrix(3, 3)
    dFm_dp = mpmath.matrix(3, 3)
    dFm_dw = mpmath.matrix(3, 3)
    for k, i in enumerate(taut):
        r = R * b[i]
        d = p + r - A[i]
        e = r - rc
        ed = _cross(e, d)
        F[k] = _dot(d, d) - rho[k] ** 2
        rd = _cross(r, d)
        for c in range(3):
            J[k, c] = 2 * d[c]
            J[k, 3 + c] = 2 * rd[c]
        Ff = Ff - lam[k] * d
        Fm = Fm - lam[k] * ed
        Kr, Kd, Ke = _skew(r), _skew(d), _skew(e)
        dFf_dp = dFf_dp - lam[k] * I3
        dFf_dw = dFf_dw + lam[k] * Kr
        dFm_dp = dFm_dp - lam[k] * Ke
        dFm_dw = dFm_dw - lam[k] * (Kd * Ke - Ke * Kr)
        for c in range(3):
            J[n + c, 6 + k] = -d[c]
            J[n + 3 + c, 6 + k] = -ed[c]
    for r_ in range(3):
        F[n + r_] = Ff[r_]
        F[n + 3 + r_] = Fm[r_]
        for c in range(3):
            J[n + r_, c] = dFf_dp[r_, c]
            J[n + r_, 3 + c] = dFf_dw[r_, c]
            J[n + 3 + r_, c] = dFm_dp[r_, c]
            J[n + 3 + r_, 3 + c] = dFm_dw[r_, c]
    return F, J


def _newton_combined(
    robot: Mapping[str, Any],
    taut: Sequence[int],
    rho: Sequence[mpmath.mpf],
    p: mpmath.matrix,
    R: mpmath.matrix,
    lam: mpmath.matrix,
    tol: mpmath.mpf,
    max_iter: int,
) -> tuple[mpmath.matrix, mpmath.matrix, mpmath.matrix, mpmath.mpf, int]:
    """Newton on the square (6 + n) system of :func:`_combined_system`."""
    n = len(taut)
    res = mpmath.inf
    for it in range(max_iter + 1):
        F, J = _combined_system(robot, taut, rho, p, R, lam)
        res = mpmath.norm(F, mpmath.inf)
        if res < tol:
            return p, R, lam, res, it
        if it == max_iter:
            break
        delta = mpmath.lu_solve(J, -F)
        step = mpmath.norm(delta[0:6, 0], 2)
        if step > 0.5:
            delta = delta * (mpmath.mpf("0.5") / step)
        p = p + delta[0:3, 0]
        R = rodrigues(delta[3:6, 0]) * R
        lam = lam + delta[6 : 6 + n, 0]
    raise RuntimeError(f"combined Newton failed for taut={tuple(taut)}: residual {res}")


def mp_solve_configuration(
    robot: Mapping[str, Any],
    taut: Sequence[int],
    rho: Sequence[Any],
    p0: Any,
    R0: Any,
    *,
    dps: int = DEFAULT_DPS,
    method: str = "auto",
    tau0: Sequence[float] | None = None,
    max_iter: int = 60,
) -> ConfigurationResult:
    """Solve the quasi-static pose and tensions of cable configuration ``taut``.

    Args:
        robot: dict from :func:`load_robot_yaml`.
        taut: zero-based indices of the taut cables (n <= 6).
        rho: m cable lengths (m), floats or mpf (exact reals); all m are needed for margins.
        p0: initial position guess (3,), world frame (m); float or mp.matrix.
        R0: initial rotation guess (3, 3) platform -> world; float or mp.matrix.
        dps: working precision (decimal digits), set locally with ``mp.workdps``.
        method: ``"auto"`` (6 cables: geometry then 6x6 statics; n < 6: combined),
            ``"combined"`` (always the (6 + n) pose + tension Newton system).
        tau0: optional tension guess (N) for the combined system (default: least squares
            at the initial pose).
        max_iter: Newton iteration cap.

    Returns:
        :class:`ConfigurationResult`. Newton is iterated until the equation residual is
        below ``10**-(dps-5)`` (scaled; ~45 digits at dps=50); the call raises
        ``RuntimeError`` if that fails or if the final residual exceeds 1e-40.
    """
    taut = tuple(sorted(int(i) for i in taut))
    m = robot["m"]
    if len(rho) != m:
        raise ValueError(f"rho must have {m} entries, got {len(rho)}")
    n = len(taut)
    if not 1 <= n <= 6:
        raise ValueError("between 1 and 6 taut cables are supported")
    with mp.workdps(dps):
        rho_all = [mpmath.mpf(x) for x in rho]
        rho_t = [rho_all[i] for i in taut]
        p, R = _as_mp_pose(p0, R0)
        tol = mpmath.mpf(10) ** (-(dps - 5)) * 100  # lengths^2 ~ 100 m^2, tensions ~ 1e3 N
        if n == 6 and method == "auto":
            p, R, res, it = _newton_geometry(robot, taut, rho_t, p, R, tol, max_iter)
            H, W = _wrench_columns(robot, p, R, taut)
            tau_v = mpmath.lu_solve(H, -W)
            res_stat = mpmath.norm(H * tau_v + W, mpmath.inf)
            res = max(res, res_stat)
            tensions = {i: tau_v[k] for k, i in enumerate(taut)}
        elif method in ("auto", "combined"):
            if tau0 is None:
                H, W = _wrench_columns(robot, p, R, taut)
                Hf = np.array([[float(H[r, c]) for c in range(n)] for r in range(6)])
                Wf = np.array([float(W[r]) for r in range(6)])
                tau_guess = np.linalg.lstsq(Hf, -Wf, rcond=None)[0]
            else:
                tau_guess = np.asarray(tau0, dtype=float)
            lam = mpmath.matrix(n, 1)
            for k in range(n):
                lam[k] = mpmath.mpf(float(tau_guess[k])) / rho_t[k]
            p, R, lam, res, it = _newton_combined(robot, taut, rho_t, p, R, lam, tol, max_iter)
            tensions = {}
            for k, i in enumerate(taut):
                d = robot["A_mp"][i] - p - R * robot["b_mp"][i]
                tensions[i] = lam[k] * _norm(d)
        else:
            raise ValueError(f"unknown method {method!r}")
        if not res < RESIDUAL_TOL:
            raise RuntimeError(f"configuration solve residual {res} >= {RESIDUAL_TOL}")
        B = mpmath.matrix(m, 3)
        margins: list[mpmath.mpf] = []
        for i in range(m):
            Bi = p + R * robot["b_mp"][i]
            for c in range(3):
                B[i, c] = Bi[c]
            margins.append(rho_all[i] - _norm(robot["A_mp"][i] - Bi))
        return ConfigurationResult(
            taut=taut,
            p=p,
            R=R,
            tensions=tensions,
            B=B,
            margins=margins,
            residual=res,
            iterations=it,
            B_ref=pose_to_b1234(robot, p, R),
        )


# ----------------------------------------------------------------------------- events


def mp_event_time(
    robot: Mapping[str, Any],
    taut: Sequence[int],
    segment: Mapping[str, Any],
    cable: int,
    kind: str,
    t_lo: Any,
    t_hi: Any,
    p0: Any,
    R0: Any,
    *,
    dps: int = DEFAULT_DPS,
    accuracy: Any = "1e-30",
) -> mpmath.mpf:
    """Time (s, from the segment start) in [t_lo, t_hi] of a configuration-change event.

    In configuration ``taut`` with all lengths given by the segment's winch formula
    (``segment``: ``rho0``, ``V0``, ``Vc`` of shape (m,) in m, m/s, m/s; ``t_a`` in s):

    * ``kind="taut"``: the slack cable ``cable`` reaches ``|A B| = rho`` (root of its
      margin ``rho - |A B|``);
    * ``kind="zero_tension"``: the taut cable ``cable``'s tension reaches 0.

    The scalar function must change sign on [t_lo, t_hi] (``ValueError`` otherwise). Each
    evaluation is a full :func:`mp_solve_configuration` at ``dps`` digits, warm-started
    from the previous pose. The root is found with mpmath's Anderson-Bjoerk bracketing
    solver and then CERTIFIED to ``accuracy`` (s) by checking that the function changes
    sign on [t - accuracy/2, t + accuracy/2] (bisection fallback if it does not).
    """
    taut = tuple(sorted(int(i) for i in taut))
    if kind == "taut":
        if cable in taut:
            raise ValueError("kind='taut' needs a slack cable (not in taut)")
    elif kind == "zero_tension":
        if cable not in taut:
            raise ValueError("kind='zero_tension' needs a taut cable")
    else:
        raise ValueError(f"unknown kind {kind!r}")
    state: dict[str, Any] = {"p": p0, "R": R0}

    with mp.workdps(dps):
        acc = mpmath.mpf(accuracy)

        def f(s: mpmath.mpf) -> mpmath.mpf:
            with mp.workdps(dps):
                rho = mp_lengths(segment, s, dps)
                res = mp_solve_configuration(robot, taut, rho, state["p"], state["R"], dps=dps)
                state["p"], state["R"] = res.p, res.R
                return res.margins[cable] if kind == "taut" else res.tensions[cable]

        lo, hi = mpmath.mpf(t_lo), mpmath.mpf(t_hi)
        f_lo, f_hi = f(lo), f(hi)
        if f_lo == 0:
            return lo
        if f_hi == 0:
            return hi
        if f_lo * f_hi > 0:
            raise ValueError(f"no sign change on [{t_lo}, {t_hi}]: f = {f_lo}, {f_hi}")
        try:
            t = mpmath.findroot(
                f, (lo, hi), solver="anderson", tol=mpmath.mpf(10) ** (-(dps - 8)), verify=False, maxsteps=200
            )
        except (ValueError, ZeroDivisionError):
            t = (lo + hi) / 2
        t = min(max(mpmath.mpf(t), lo), hi)
        a, b = max(lo, t - acc / 2), min(hi, t + acc / 2)
        fa, fb = f(a), f(b)
        if fa * fb <= 0:
            return t
        # Fallback: plain bisection, certified by the bracket width.
        a, b, fa = lo, hi, f_lo
        while b - a > acc:
            c = (a + b) / 2
            fc = f(c)
            if fc == 0:
                return c
            if fa * fc < 0:
                b = c
            else:
                a, fa = c, fc
        return (a + b) / 2
