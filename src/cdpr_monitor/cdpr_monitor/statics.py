"""Quasi-static equilibrium of the platform (sections II-B, II-D, II-E).

With ``lambda_j = tau_j / rho_j`` (N/m; same sign as the tension tau_j, and for a
dominant cable rho_j = |A_j B_j|) the equilibrium of the dominant cables'
forces ``lambda_j (A_j - B_j)`` and the weight ``M g`` applied at the centre of
mass C reads ``H lambda = w`` with, column j and right-hand side,

    h_j = [A_j - B_j ; B_j x A_j],        w = [-M g ; (M g) x C]

(forces, and moments about the world origin: ``B_j x (A_j - B_j) = B_j x A_j``).
H is the paper's matrix of Plücker vectors of the dominant cables with each
column scaled by rho_j; every entry is affine in the unknowns x.

For fewer than 6 dominant cables the pose is not fixed by geometry; the
*combined* system (II-E) has the unknowns ``z = (x, lambda)`` (12 + n) and the
equations (4), (5) and ``H(x) lambda - w(x) = 0``: still quadratic in z.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import nnls  # loaded with the module, not at the first change

from .interval import Interval, as_interval, concatenate, cross, matmul, skew
from .kinematics import (
    geometric_jacobian,
    geometric_jacobian_interval,
    geometric_residual,
    geometric_residual_interval,
    pose_from_unknowns,
)
from .linear import gauss_elimination, krawczyk_solve
from .model import Model
from .settings import TRACKER_INTERNAL

__all__ = [
    "combined_jacobian", "combined_jacobian_interval", "combined_residual", "combined_residual_interval",
    "gravity_wrench", "gravity_wrench_interval", "no_equilibrium_near", "solve_tensions", "stability_float",
    "tensions_float",
    "wrench_matrix", "wrench_matrix_interval",
]

# -- float versions (Newton) ------------------------------------------------------


def _skew(q: np.ndarray) -> np.ndarray:
    out = np.zeros(q.shape + (3,))
    out[..., 0, 1], out[..., 0, 2] = -q[..., 2], q[..., 1]
    out[..., 1, 0], out[..., 1, 2] = q[..., 2], -q[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -q[..., 1], q[..., 0]
    return out


def wrench_matrix(model: Model, x: np.ndarray, taut: np.ndarray) -> np.ndarray:
    """H (6, n) at float unknowns x."""
    xs = x.reshape(4, 3)
    b = model.affine_mid[taut] @ xs
    a = model.exit_points[taut]
    return np.vstack([(a - b).T, np.cross(b, a).T])


def gravity_wrench(model: Model, x: np.ndarray) -> np.ndarray:
    """w (6,) at float unknowns x, N and N m."""
    mg = model.weight.mid()
    c = model.com_affine_mid @ x.reshape(4, 3)
    return np.concatenate([-mg, np.cross(mg, c)])


def tensions_float(model: Model, x: np.ndarray, taut: np.ndarray) -> np.ndarray:
    """Least-squares lambda (n,) at float x (N/m); an approximation only."""
    sol, *_ = np.linalg.lstsq(wrench_matrix(model, x, taut), gravity_wrench(model, x), rcond=None)
    out: np.ndarray = sol
    return out


def combined_residual(model: Model, z: np.ndarray, rho: np.ndarray, taut: np.ndarray) -> np.ndarray:
    """Residual (12 + n,) of the combined system at float z = (x, lambda)."""
    x, lam = z[:12], z[12:]
    geo = geometric_residual(model, x, rho, taut)
    st = wrench_matrix(model, x, taut) @ lam - gravity_wrench(model, x)
    return np.concatenate([geo, st])


def combined_jacobian(model: Model, z: np.ndarray, taut: np.ndarray) -> np.ndarray:
    """Jacobian (12 + n, 12 + n) of the combined system at float z."""
    x, lam = z[:12], z[12:]
    n = len(taut)
    jac = np.zeros((12 + n, 12 + n))
    jac[: 6 + n, :12] = geometric_jacobian(model, x, taut)
    aff = model.affine_mid[taut]  # (n, 4)
    mu = aff.T @ lam  # (4,)
    q = (aff * lam[:, None]).T @ model.exit_points[taut]  # (4, 3)
    mg = model.weight.mid()
    blocks = np.zeros((6, 4, 3))
    blocks[:3] = -np.einsum("i,rc->ric", mu, np.eye(3))
    mom = -_skew(q) - model.com_affine_mid[:, None, None] * _skew(mg)[None]  # (4, 3, 3)
    blocks[3:] = np.transpose(mom, (1, 0, 2))
    jac[6 + n :, :12] = blocks.reshape(6, 12)
    jac[6 + n :, 12:] = wrench_matrix(model, x, taut)
    return jac


# -- interval versions (certification) ---------------------------------------------


def wrench_matrix_interval(model: Model, box: Interval, taut: np.ndarray) -> Interval:
    """Enclosure of H (6, n) over the box of unknowns (12,)."""
    b = model.attachment_box(box, taut)
    a = model.exit_points[taut]
    top = as_interval(a) - b
    bot = cross(b, a)
    return concatenate([top.T, bot.T], axis=0)


def gravity_wrench_interval(model: Model, box: Interval) -> Interval:
    """Enclosure of w (6,) over the box of unknowns."""
    c = matmul(model.com_affine, box.reshape(4, 3))
    mg = model.weight
    return concatenate([-mg, cross(mg, c)])


def solve_tensions(
    model: Model, box: Interval, taut: np.ndarray, method: str = TRACKER_INTERNAL.default("method")
) -> Interval:
    """Enclosure of lambda (6,) solving H lambda = w for every pose in the box
    (6-cable configurations; section II-D).  ``method`` is ``"gauss"``
    (preconditioned interval Gauss elimination, the paper's) or ``"krawczyk"``.
    Raises :class:`~cdpr_monitor.linear.SingularSystemError`."""
    if len(taut) != 6:
        raise ValueError(f"solve_tensions needs 6 dominant cables, got {len(taut)}")
    h = wrench_matrix_interval(model, box, taut)
    w = gravity_wrench_interval(model, box)
    if method == "gauss":
        return gauss_elimination(h, w)
    if method == "krawczyk":
        return krawczyk_solve(h, w)
    raise ValueError(f"unknown method {method!r}")


def combined_residual_interval(
    model: Model, z: np.ndarray, rho: Interval, taut: np.ndarray
) -> Interval:
    """Enclosure of the combined residual at the float point z for all rho."""
    x, lam = z[:12], z[12:]
    geo = geometric_residual_interval(model, x, rho, taut)
    xb = as_interval(x)
    st = matmul(wrench_matrix_interval(model, xb, taut), lam) - gravity_wrench_interval(model, xb)
    return concatenate([geo, st])


def combined_jacobian_interval(model: Model, box: Interval, taut: np.ndarray) -> Interval:
    """Enclosure of the combined Jacobian (12 + n, 12 + n) over the box z."""
    n = len(taut)
    xb, lam = box[:12], box[12:]
    geo = geometric_jacobian_interval(model, xb, taut)  # (6+n, 12)
    aff = model.affine[taut]  # (n, 4)
    mu = matmul(aff.T, lam)  # (4,)
    lam_col = Interval(lam.lo[:, None], lam.hi[:, None])
    q = matmul((aff * lam_col).T, model.exit_points[taut])  # (4, 3)
    lo = np.zeros((6, 4, 3))
    hi = np.zeros((6, 4, 3))
    eye = np.eye(3)
    lo[:3] = np.einsum("i,rc->ric", -mu.hi, eye)
    hi[:3] = np.einsum("i,rc->ric", -mu.lo, eye)
    mg_skew = skew(model.weight)  # (3, 3)
    mom = -skew(q) - Interval(model.com_affine.lo[:, None, None], model.com_affine.hi[:, None, None]) * Interval(
        mg_skew.lo[None], mg_skew.hi[None]
    )  # (4, 3, 3)
    lo[3:] = np.transpose(mom.lo, (1, 0, 2))
    hi[3:] = np.transpose(mom.hi, (1, 0, 2))
    # einsum with eye puts -mu on the diagonal and exact zeros elsewhere
    stat_x = Interval(lo.reshape(6, 12), hi.reshape(6, 12))
    h = wrench_matrix_interval(model, xb, taut)  # (6, n)
    top = concatenate([geo, Interval(np.zeros((6 + n, n)), np.zeros((6 + n, n)))], axis=1)
    bottom = concatenate([stat_x, h], axis=1)
    return concatenate([top, bottom], axis=0)


def no_equilibrium_near(model: Model, x0: np.ndarray, radius: float, taut: np.ndarray) -> bool:
    """True if it is proven that the cables ``taut`` cannot hold the platform in
    equilibrium with non-negative tensions at any pose of the box ``x0 +- radius``
    (12 unknowns, m): no ``lambda >= 0`` with ``H(x) lambda = w(x)`` for x in the box.

    Farkas' lemma: a vector u (6,) with ``u . h_j(x) > 0`` for every cable j and
    ``u . w(x) < 0`` over the box excludes it (``u . H lambda >= 0 > u . w``).  u
    comes from floats at x0 (:func:`farkas_direction`); both
    inequalities are then verified in interval arithmetic over the box
    (:func:`excludes_equilibrium`).  False when no such u is found (nothing proven)."""
    x0 = np.asarray(x0[:12], dtype=np.float64)
    u = farkas_direction(model, x0, taut)
    if u is None:
        return False
    lo = np.nextafter(x0 - radius, -np.inf)
    hi = np.nextafter(x0 + radius, np.inf)
    return excludes_equilibrium(model, u, Interval(lo, hi), taut)


_SIMPLEX_WEIGHT = 1e3  # weight of the row sum(lambda) = 1 in the non-negative least squares


def farkas_direction(model: Model, x0: np.ndarray, taut: np.ndarray) -> np.ndarray | None:
    """A candidate u (6,) for :func:`no_equilibrium_near` at the float unknowns x0 (no rigour
    needed: it is only a candidate), or None when none separates at x0.

    With the columns ``g = [-h_j / |h_j|, w / |w|]``, u must make every ``u . g_k < 0``.  The
    point p of their convex hull nearest to 0 (non-negative least squares ``min |G lambda|`` with
    ``sum lambda = 1`` weighted in) gives ``g_k . p >= |p|^2`` for every k, so ``u = -p``
    separates with the largest Euclidean margin, scaled to ``max |u_i| = 1``; None when p is 0
    (0 in the hull: tensions >= 0 balance the weight at x0) or a column does not separate in
    floats.  About 0.1 ms (a linear programme through scipy's HiGHS, its former source, about
    1.5 ms, mostly the call's overhead)."""
    x0 = np.asarray(x0[:12], dtype=np.float64)
    h = wrench_matrix(model, x0, taut)  # (6, n)
    w = gravity_wrench(model, x0)
    scale = np.concatenate([np.linalg.norm(h, axis=0), [np.linalg.norm(w)]])
    if not np.all(np.isfinite(scale)) or np.any(scale <= 0.0):
        return None
    g = np.column_stack([-h, w[:, None]]) / scale  # columns: -h_j / |h_j|, w / |w|
    a = np.vstack([g, np.full((1, g.shape[1]), _SIMPLEX_WEIGHT)])
    try:
        lam, _ = nnls(a, np.r_[np.zeros(6), _SIMPLEX_WEIGHT])
    except RuntimeError:  # the iteration limit: no candidate
        return None
    p = g @ lam
    if not (np.all(np.isfinite(p)) and np.all(g.T @ p > 0.0)):
        return None
    out: np.ndarray = -p / float(np.max(np.abs(p)))
    return out


def excludes_equilibrium(model: Model, u: np.ndarray, box: Interval, taut: np.ndarray) -> bool:
    """``u . h_j(x) > 0`` for every cable j of ``taut`` and ``u . w(x) < 0`` proven for every
    x in the box of unknowns (interval arithmetic, outward rounding): then no tensions >= 0
    balance the weight anywhere in the box (Farkas)."""
    uh = matmul(u.reshape(1, 6), wrench_matrix_interval(model, box, taut))  # (1, n)
    uw = matmul(u.reshape(1, 6), gravity_wrench_interval(model, box).reshape(6, 1))  # (1, 1)
    return bool(np.all(uh.lo > 0.0) and np.all(uw.hi < 0.0))


def stability_float(model: Model, x0: np.ndarray, taut: np.ndarray) -> float:
    """Float (not certified) second-order test of the equilibrium of the cables ``taut`` at the
    float unknowns x0 (12, m): the smallest eigenvalue of the Hessian of the Lagrangian
    ``L = U + sum_j mu_j g_j``, ``U = -(M g) . C`` the potential energy of the weight and
    ``g_j = (|A_j B_j|^2 - rho_j^2) / 2`` the taut cables' constraints ``g_j <= 0``, with the
    multipliers mu_j of x0's stationarity ``grad U + sum mu_j grad g_j = 0`` (least squares), on
    the tangent space of the constraints (their gradients' null space), in the pose coordinates
    (platform position, m; rotation vector about the world axes at x0's orientation, rad),
    divided by the Hessian's Frobenius norm.  Analytic: with ``r = R b_j`` (or R c for the
    centre of mass) the rotated point moves by ``phi x r + phi x (phi x r) / 2``.

    Negative: x0 is not a local minimum of U on the poses with ``|A_j B_j| <= rho_j`` (with every
    tension positive a constrained minimum needs this form positive semidefinite): an
    **unstable** equilibrium, where a quasi-static platform does not rest.  Positive: a strict
    local minimum (stable).  6 independent cables leave no tangent space: +inf.  NaN when the
    multipliers are not all positive, or x0 is not stationary (relative residual above 1e-6):
    no equilibrium of these cables there, nothing said.  For choosing which successor
    candidates count (``Tracker._set_aside``), never a certificate."""
    taut = np.asarray(taut, dtype=np.intp)
    p0, r0 = pose_from_unknowns(model, np.asarray(x0[:12], dtype=np.float64))
    w = model.weight.mid()  # M g, N
    rc = r0 @ (model.com_affine_mid @ model.reference_points)  # centre of mass - origin, world
    r = model.attachment_points[taut] @ r0.T  # (n, 3) B_j - origin, world
    e = p0 + r - model.exit_points[taut]  # (n, 3) B_j - A_j
    grad_u = np.concatenate([-w, -np.cross(rc, w)])
    grad_g = np.hstack([e, np.cross(r, e)])  # (n, 6)
    mu, *_ = np.linalg.lstsq(grad_g.T, -grad_u, rcond=None)
    residual = float(np.linalg.norm(grad_u + grad_g.T @ mu))
    if not (np.all(np.isfinite(mu)) and np.all(mu > 0.0) and residual <= 1e-6 * float(np.linalg.norm(grad_u))):
        return float("nan")  # not an equilibrium of these cables (in floats)
    eye = np.eye(3)
    hess = np.zeros((6, 6))
    hess[3:, 3:] = -(0.5 * (np.outer(w, rc) + np.outer(rc, w)) - float(w @ rc) * eye)
    sk = _skew(r)  # (n, 3, 3)
    hess[:3, :3] = float(mu.sum()) * eye
    hess[:3, 3:] = -np.einsum("j,jab->ab", mu, sk)
    hess[3:, :3] = -hess[:3, 3:]
    sym = 0.5 * (np.einsum("ja,jb->jab", e, r) + np.einsum("ja,jb->jab", r, e))
    rot = np.einsum("jca,jcb->jab", sk, sk) + sym - np.einsum("j,ab->jab", np.einsum("ja,ja->j", e, r), eye)
    hess[3:, 3:] += np.einsum("j,jab->ab", mu, rot)
    _, sv, vt = np.linalg.svd(grad_g)
    rank = int(np.sum(sv > 1e-9 * max(1.0, float(sv[0]))))
    tangent = vt[rank:].T  # (6, 6 - rank)
    if tangent.shape[1] == 0:
        return float("inf")
    norm = float(np.linalg.norm(hess))
    return float(np.linalg.eigvalsh(tangent.T @ hess @ tangent)[0]) / (norm if norm > 0.0 else 1.0)
