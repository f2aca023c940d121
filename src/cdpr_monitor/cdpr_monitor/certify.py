"""Certification of a cable configuration over a time interval (sections II-C to II-E).

For a configuration C (zero-based dominant cables) and the time interval
``[t0 + s_lo, t0 + s_hi]`` of one winch segment:

1. the cable lengths are enclosed over the interval (:mod:`cdpr_monitor.winch`);
2. the pose is certified by the **Krawczyk test** instead of the paper's
   Kantorovich test: with ``x~`` a float approximate solution, ``Y ~ J(x~)^-1``
   and a box ``X`` around ``x~``,
   ``K(X) = x~ - Y F(x~, rho(T)) + (I - Y J(X)) (X - x~)``;
   if ``K(X)`` lies in the interior of ``X`` then for *every* length vector in
   ``rho(T)`` (hence for every time of the interval) the system has exactly one
   solution in ``X``, and it lies in ``K(X)`` (Krawczyk 1969, Moore 1977).  The
   test is at least as strong as Kantorovich's (it holds whenever
   Kantorovich's does for a box of the same radius) and needs no norm of the
   Hessian, though our system's Hessian is constant (see
   :func:`cdpr_monitor.kinematics.geometric_hessian`).  Over an interval of time the
   centre moves along the float tangent, ``x~ + v (s - s_m)``, and the box only holds the
   deviation from it (:func:`krawczyk_moving`); at a single time :func:`krawczyk`;
3. 6-cable configurations: the geometric system (4)+(5) is square (12 unknowns);
   slack cables are checked by ``rho_j(T) - |A_j B_j(X)|`` and the tensions by
   preconditioned interval Gauss elimination on ``H(X) lambda = w(X)`` (II-D),
   intersected, when a lower bound is <= 0, with the mean-value form in time
   (:func:`_tensions_in_time`; the refined margins likewise, :func:`_refined_margins`);
4. fewer than 6 dominant cables: the combined geometric and static system
   (12 + n unknowns, II-E) is certified by the same Krawczyk test;
5. more than 6: OVERCONSTRAINED (never certified).

Statuses, exactly as the paper defines them (II-C, II-D):

* geometry FEASIBLE: pose certified and every slack margin > 0;
  UNFEASIBLE: pose certified and some slack margin < 0 throughout;
  UNCERTAIN: pose test failed or some margin's enclosure holds 0;
* statics FEASIBLE: every tension's lower bound > 0; UNFEASIBLE: some upper
  bound < 0; UNCERTAIN otherwise (or the elimination failed);
* the configuration is FEASIBLE over the interval iff both are (the paper's
  theorem: it then holds over the whole interval).

One status beyond the paper, NEAR_TAUT (a platform at rest: the controller drives
the slack cables to their inverse-kinematics lengths, so their margins tend to 0
below what double precision resolves): the pose is certified as for FEASIBLE
(unique solution of C's system in the box for every time of the interval), every
tension of C has a positive lower bound, and every slack margin is either
certified positive or enclosed in ``[-delta, delta]`` with ``delta`` the
``near_taut`` tolerance (m) given by the caller; no margin is certified negative.
Those cables are listed in :attr:`Verdict.near_taut`.  It does not say that C is
*the* configuration: a margin in ``[-delta, 0)`` means that at C's pose cable j
would be stretched by at most delta beyond its length, i.e. j may be taut too
(C plus j then hold the platform, and C's pose and tensions are those of the
rigid model without j).  Physically, the platform is at C's certified pose with
cable j at its length to within delta, its tension undetermined.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from .interval import (
    Interval,
    IntervalError,
    as_interval,
    concatenate,
    cross,
    intersect,
    matmul,
    norm_inf_upper,
    weighted_norm_upper,
)
from .kinematics import (
    distances_interval,
    geometric_jacobian,
    geometric_jacobian_interval,
    geometric_residual,
    geometric_residual_interval,
)
from .linear import SingularSystemError, gauss_elimination
from .model import PAIRS, Model
from .settings import TRACKER, TRACKER_INTERNAL
from .statics import (
    combined_jacobian,
    combined_jacobian_interval,
    combined_residual,
    combined_residual_interval,
    solve_tensions,
    tensions_float,
    wrench_matrix_interval,
)
from .verdict import (
    Failure,
    FailureError,
    Status,
    Verdict,
    decided_room,
    failure_reason,
    near_taut_margins,
    near_taut_reason,
    overconstrained_verdict,
    signs_reason,
    uncertain_verdict,
    worse,
)
from .winch import (
    WinchSegment,
    acceleration_enclosure,
    acceleration_factors,
    length_enclosure,
    velocity_enclosure,
)
from .workspace import Data

JacobianBox = Callable[[Interval], Interval]  # encloses the Jacobian over a box

__all__ = [
    "BACKENDS",
    "BackendError",
    "CertificationError",
    "Data",
    "Failure",
    "Status",
    "Verdict",
    "certify_configuration",
    "certify_configuration_reference",
    "check_backend",
    "decided_room",
    "near_taut_margins",
    "near_taut_reason",
    "worse",
]

#: The certification backends: the compiled kernel (:mod:`cdpr_monitor.fastcert`) for
#: configurations of 1 to 6 cables, or the numpy reference of this module for all.  Only
#: the compiled one needs numba (imported on its first use): the reference runs without it.
BACKENDS = TRACKER_INTERNAL["backend"].one_of  # ("compiled", "reference")


class BackendError(ValueError):
    """An unknown certification backend was asked for, or the compiled one where numba
    cannot be imported (the message names it)."""


_certify_fast: Callable[..., Verdict] | None = None  # fastcert's, once the compiled backend was used


def _compiled_backend() -> Callable[..., Verdict]:
    """:func:`cdpr_monitor.fastcert.certify_configuration_fast`, imported on the compiled
    backend's first use; a :class:`BackendError` naming the reference backend where numba
    (or llvmlite) is missing."""
    global _certify_fast
    if _certify_fast is None:
        try:
            from .fastcert import certify_configuration_fast
        except ModuleNotFoundError as err:
            if (err.name or "").split(".")[0] not in ("numba", "llvmlite"):
                raise
            raise BackendError(f"the compiled certification backend needs numba, which cannot be imported "
                               f"({err}): install numba or use backend='reference'") from err
        _certify_fast = certify_configuration_fast
    return _certify_fast


def check_backend(backend: str) -> str:
    """``backend`` if it is one of :data:`BACKENDS`, else :class:`BackendError`."""
    if backend not in BACKENDS:
        raise BackendError(f"unknown certification backend {backend!r}: expected one of {', '.join(BACKENDS)}")
    return backend


class CertificationError(FailureError):
    """No certificate could be produced; ``failure`` says why (:class:`Failure`)."""


_NEWTON_MAX = 12
_PI = np.array([i for i, _ in PAIRS])
_PJ = np.array([j for _, j in PAIRS])


def _newton(
    fun: Callable[[np.ndarray], np.ndarray], jac: Callable[[np.ndarray], np.ndarray], z0: np.ndarray
) -> tuple[np.ndarray, bool]:
    z = z0.copy()
    scale = max(1.0, float(np.max(np.abs(z))))
    for _ in range(_NEWTON_MAX):
        try:
            dz = np.linalg.solve(jac(z), fun(z))
        except np.linalg.LinAlgError:
            return z, False
        z = z - dz
        if not np.all(np.isfinite(z)):
            return z0, False
        step = float(np.max(np.abs(dz)))
        if step <= 1e-15 * scale:
            return z, True
        if step <= 1e-9 * scale:
            # quadratic convergence: one more step reaches full precision
            final = z - np.linalg.solve(jac(z), fun(z))
            return (final, True) if np.all(np.isfinite(final)) else (z, True)
    # accept when the last correction is tiny relative to the scale
    return z, bool(float(np.max(np.abs(dz))) <= 1e-11 * scale)


def approximate_solution(
    model: Model, taut: tuple[int, ...], rho: np.ndarray, guess: np.ndarray
) -> tuple[np.ndarray, bool]:
    """Float Newton solution of the configuration's system (no certificate).

    For 6 cables ``z`` is x (12,); for fewer, ``z = (x, lambda)`` (12 + n,) and a
    12-long guess gets least-squares tensions appended.
    """
    t = np.asarray(taut, dtype=np.intp)
    if len(t) == 6:
        z0 = guess[:12]
        return _newton(
            lambda z: geometric_residual(model, z, rho, t),
            lambda z: geometric_jacobian(model, z, t),
            z0,
        )
    z0 = guess
    if len(guess) != 12 + len(t):
        z0 = np.concatenate([guess[:12], tensions_float(model, guess[:12], t)])
    return _newton(
        lambda z: combined_residual(model, z, rho, t),
        lambda z: combined_jacobian(model, z, t),
        z0,
    )


class KrawczykResult(NamedTuple):
    """A certified box and what the margin refinement reuses."""

    box: Interval  # unique solution for every parameter, intersected with K(X)
    y: np.ndarray  # preconditioner ~ J(z)^-1
    contraction: Interval  # C = I - Y J over a box holding both box and z
    jac: Interval  # J over that box


def _preconditioner(jac_point: np.ndarray) -> np.ndarray:
    """Y ~ J(x~)^-1 (floats); :class:`CertificationError` SINGULAR_JACOBIAN if it has none."""
    try:
        y: np.ndarray = np.linalg.inv(jac_point)
    except np.linalg.LinAlgError:
        raise CertificationError(Failure.SINGULAR_JACOBIAN) from None
    if not np.all(np.isfinite(y)):
        raise CertificationError(Failure.SINGULAR_JACOBIAN)
    return y


def _inflated(r: np.ndarray, mag: np.ndarray, inflation: float, tiny: np.ndarray, attempt: int) -> np.ndarray:
    """The epsilon-inflation of the Krawczyk box's radius r after a failed attempt (counting from
    0), the image's distance ``mag`` from the centre: ``max(r, inflation mag + tiny)``, times 10
    from the third attempt on (the kernel's ``_inside_else_grow``)."""
    out: np.ndarray = np.maximum(r, inflation * mag + tiny) * (1.0 if attempt < 2 else 10.0)
    return out


def krawczyk(
    residual: Interval,
    z: np.ndarray,
    jac_point: np.ndarray,
    jac_box: JacobianBox,
    inflation: float,
) -> KrawczykResult:
    """Krawczyk test around the float point z; returns the certified box.

    ``residual`` encloses F(z, p) for all parameters p (one time; over an interval of time
    :func:`krawczyk_moving` is used); ``jac_box(X)`` encloses the Jacobian over a box X.
    Raises :class:`CertificationError`.
    """
    y = _preconditioner(jac_point)
    d = matmul(y, residual)
    tiny = 1e-15 * (1.0 + np.abs(z))
    n = len(z)
    eye = as_interval(np.eye(n))
    # epsilon-inflation: start from the Newton step's size grown by the predicted
    # coupling, then inflate the Krawczyk image itself
    r = _first_radius(y, d.mag(), jac_box, z, inflation, tiny)
    for attempt in range(4):
        box = Interval.from_mid_rad(z, r)
        jac = jac_box(box)
        # a hopeless box can overflow to infinite bounds: still enclosures, and the
        # test below then fails
        with np.errstate(over="ignore", invalid="ignore"):
            c = eye - matmul(y, jac)
            k = (as_interval(z) - d) + matmul(c, box - z)
        if not k.interior_of(box):
            r = _inflated(r, (k - z).mag(), inflation, tiny, attempt)
            continue
        # K(X) holds the solution: one more contraction step on X' = K(X) n X, with J
        # over the hull of X' and z (the slopes in the Krawczyk operator join z to
        # the points of X'; K(X) need not hold z)
        box = intersect(k, box)
        jac = jac_box(Interval(np.minimum(box.lo, z), np.maximum(box.hi, z)))
        c = eye - matmul(y, jac)
        k2 = (as_interval(z) - d) + matmul(c, box - z)
        with contextlib.suppress(IntervalError):  # cannot happen mathematically; stay sound
            box = intersect(k2, box)
        return KrawczykResult(box, y, c, jac)
    raise CertificationError(Failure.KRAWCZYK_FAILED)


def krawczyk_moving(
    res_m: Interval,
    rate: Interval,
    ds: Interval,
    z: np.ndarray,
    jac_point: np.ndarray,
    jac_box: JacobianBox,
    inflation: float,
) -> KrawczykResult:
    """Krawczyk test over an interval of time around the moving centre ``c(s) = z + v (s - s_m)``.

    ``res_m`` encloses F(z, s_m), ``rate`` dF/ds over the interval (the motion of the lengths
    only: dF/ds = -2 rho V on the cable rows), ``ds`` the range of s - s_m; ``v`` is the float
    tangent ``-Y mid(rate)`` (no rigour needed: any v gives a valid test).  G(s) = F(c(s), s)
    moves by ``G'(s) = J(c(s)) v + dF/ds``, about 0 at s_m by the choice of v, so
    ``d`` (an enclosure of Y G(s) for every s, by the mean-value form in time) is of the order
    of ds^2 instead of ds: the Krawczyk box ``E`` is the deviation from the centre, not the
    whole path.  For every s, ``K(c(s) + E) = c(s) - Y G(s) + C E`` with C = I - Y J over the
    hull ``z + v ds + E`` (which holds every c(s) + E); ``-d + C E`` inside E proves a unique
    solution in ``c(s) + E`` for every s and, E being symmetric, |C| r < r, hence
    spectral radius of |C| < 1: the solution is unique in the whole hull too.  The box returned
    is the hull of ``z + v ds + (K n E)`` and z; ``contraction`` and ``jac`` are those of the
    tested hull (they hold that box and z).  Raises :class:`CertificationError`.
    """
    y = _preconditioner(jac_point)
    v = -(y @ rate.mid())
    if not np.all(np.isfinite(v)):
        raise CertificationError(Failure.KRAWCZYK_FAILED)
    path = as_interval(z) + as_interval(v) * ds
    g_rate = matmul(jac_box(path), as_interval(v)) + rate
    d = matmul(y, res_m) + matmul(y, g_rate) * ds
    tiny = 1e-15 * (1.0 + np.abs(z))
    n = len(z)
    eye = as_interval(np.eye(n))
    r = inflation * d.mag() + tiny
    for attempt in range(4):
        e = Interval(-r, r)
        jac = jac_box(path + e)
        with np.errstate(over="ignore", invalid="ignore"):
            c = eye - matmul(y, jac)
            k = matmul(c, e) - d
        if not k.interior_of(e):
            r = _inflated(r, k.mag(), inflation, tiny, attempt)
            continue
        tube = path + intersect(k, e)
        box = Interval(np.minimum(tube.lo, z), np.maximum(tube.hi, z))
        return KrawczykResult(box, y, c, jac)
    raise CertificationError(Failure.KRAWCZYK_FAILED)


def _first_radius(
    y: np.ndarray, dmag: np.ndarray, jac_box: JacobianBox, z: np.ndarray, inflation: float, tiny: np.ndarray
) -> np.ndarray:
    """Radius of the first Krawczyk box: ``inflation |d| + tiny``, grown (at most 3
    times, floats: no rigour needed, it only saves failed attempts) until it covers
    the predicted image ``inflation (|d| + |Y| rad(J(z +- r)) r) + tiny``."""
    r: np.ndarray = inflation * dmag + tiny
    ay = np.abs(y)
    for _ in range(3):
        with np.errstate(over="ignore", invalid="ignore"):
            e = jac_box(Interval.from_mid_rad(z, r)).rad() @ r
            rn = inflation * (dmag + ay @ e) + tiny
        if not bool(np.all(np.isfinite(rn))):
            break  # hopeless box sizes: leave it to the Krawczyk test to fail
        grown = bool(np.any(rn > 1.01 * r))
        r = np.maximum(r, rn)
        if not grown:
            break
    return r


def krawczyk_inside(
    residual: Interval, z: np.ndarray, kr: KrawczykResult, jac_box: JacobianBox, inflation: float
) -> KrawczykResult:
    """Krawczyk test at one parameter value (``residual`` encloses F(z)) on boxes
    inside the certified box ``kr.box``, which must hold z.

    No new contraction: ``kr.contraction`` encloses I - Y J over a box containing
    ``kr.box``, hence over every box X inside it, and the segment from z to any x
    in X stays in X, so ``K(X) = z - Y F(z) + C (X - z)`` is a valid Krawczyk
    operator.  Epsilon-inflation as in :func:`krawczyk` (each box intersected
    with ``kr.box``), then one more contraction step.  The result carries
    ``jac_box`` of the new box (for the residuals of :func:`_linear_enclosure`)
    and ``kr``'s contraction.  Raises :class:`CertificationError`.
    """
    outer = kr.box
    if not (bool(np.all(outer.lo <= z)) and bool(np.all(z <= outer.hi))):
        raise CertificationError(Failure.POINT_OUTSIDE_BOX)
    d = matmul(kr.y, residual)
    c = kr.contraction
    tiny = 1e-15 * (1.0 + np.abs(z))
    r = inflation * d.mag() + tiny
    for attempt in range(4):
        wide = Interval.from_mid_rad(z, r)
        box = Interval(np.maximum(wide.lo, outer.lo), np.minimum(wide.hi, outer.hi))
        k = (as_interval(z) - d) + matmul(c, box - z)
        if not k.interior_of(box):
            r = _inflated(r, (k - z).mag(), inflation, tiny, attempt)
            continue
        box = intersect(k, box)
        k2 = (as_interval(z) - d) + matmul(c, box - z)
        with contextlib.suppress(IntervalError):  # cannot happen mathematically; stay sound
            box = intersect(k2, box)
        return KrawczykResult(box, kr.y, c, jac_box(box))
    raise CertificationError(Failure.POINT_KRAWCZYK_FAILED)


def _linear_enclosure(kr: KrawczykResult, rhs: Interval) -> Interval | None:
    """Enclosure of the solutions v of J v = rhs for all J in ``kr.jac`` (None if
    neither Neumann bound applies).

    v - v0 = Y (rhs - J v0) + (I - Y J)(v - v0), so w = |v - v0| <= |zres| + |C| w with
    zres and C = ``kr.contraction`` enclosing the two terms.  For any norm in which
    ||C|| <= beta < 1, ||w|| <= ||zres|| / (1 - beta): the infinity norm, and the weighted
    max norm ||w||_u = max_i w_i / u_i of :func:`~cdpr_monitor.interval.weighted_norm_upper`
    (whose bound is near the spectral radius of |C|: it applies where the infinity norm
    reaches 1, and where both apply each component keeps the smaller radius)."""
    v0 = kr.y @ rhs.mid()
    zres = matmul(kr.y, rhs - matmul(kr.jac, v0))
    beta = norm_inf_upper(kr.contraction)
    u, beta_u = weighted_norm_upper(kr.contraction, beta)
    if not (beta < 1.0 or beta_u < 1.0):
        return None
    zmag = zres.mag()
    if not bool(np.all(zmag < np.inf)):  # overflow or NaN: no radius bounds it
        return None
    rad = np.full_like(v0, np.inf)
    if beta < 1.0:
        rad[:] = float(np.nextafter(float(np.max(zmag)) / (1.0 - beta) * (1.0 + 1e-12), np.inf))
    if beta_u < 1.0:
        zmag_u = float(np.max(np.nextafter(zmag / u, np.inf)))
        e_u = float(np.nextafter(zmag_u / (1.0 - beta_u) * (1.0 + 1e-12), np.inf))
        rad = np.minimum(rad, np.nextafter(u * e_u, np.inf))
    v = Interval.from_mid_rad(v0, rad)
    try:
        return intersect(v, (zres + v0) + matmul(kr.contraction, v - v0))
    except IntervalError:
        return v


def _centered_distances(
    model: Model, kr: KrawczykResult, z: np.ndarray, residual: Interval, slack: np.ndarray
) -> Interval:
    """Enclosure of |A_j B_j(x)| for the solution x at one parameter value.

    Centered form around x~: for the quadratic system the Krawczyk identity
    ``x - x~ = -Y F(x~) + (I - Y J(xi)) (x - x~)`` holds with ``J(xi)`` in J(X), so
    ``d(x) = d(x~) - (G Y) F(x~) + (G C)(x - x~)`` with G the gradient of d over X.
    Multiplying G and Y first keeps the correlation between the pose
    coordinates, which the box X alone loses (about 20 times tighter here).
    """
    n_unknowns = len(z)
    xb = kr.box[:12]
    dvec = model.attachment_box(xb, slack) - model.exit_points[slack]  # (k, 3)
    dist = distances_interval(model, xb, slack)
    unit = dvec / Interval(dist.lo[:, None], dist.hi[:, None])
    aff = model.affine[slack]
    grad = Interval(aff.lo[:, :, None], aff.hi[:, :, None]) * Interval(
        unit.lo[:, None, :], unit.hi[:, None, :]
    )  # (k, 4, 3)
    k = len(slack)
    g_lo = np.zeros((k, n_unknowns))
    g_hi = np.zeros((k, n_unknowns))
    g_lo[:, :12] = grad.lo.reshape(k, 12)
    g_hi[:, :12] = grad.hi.reshape(k, 12)
    g = Interval(g_lo, g_hi)
    d0 = distances_interval(model, as_interval(z[:12]), slack)
    gy = matmul(g, kr.y)
    return (d0 - matmul(gy, residual)) + matmul(matmul(g, kr.contraction), kr.box - z)


# long: the second-order slack margins in the order of their derivation in the docstring (the
# compiled twin follows it step by step)
def _refined_margins(
    model: Model,
    seg: WinchSegment,
    kr_t: KrawczykResult,
    jac_box: Any,
    inflation: float,
    z: np.ndarray,
    t: np.ndarray,
    slack: np.ndarray,
    s_lo: float,
    s_hi: float,
) -> Interval | None:
    """Slack margins g_j(s) = rho_j(s) - |A_j B_j(x(s))| over [s_lo, s_hi] by Taylor
    forms in time about s_m (the midpoint, where z solves the system).

    * first order: g(s_m) + g'([s]) ([s] - s_m);
    * second order (6 dominant cables): g(s_m) + g'(s_m)([s] - s_m) + g''([s]) [0, h^2/8]
      (Lagrange remainder, h = s_hi - s_lo);
    * when that leaves a sign undecided: x'(T) once more, as x'(s_m) + x''([s]) ([s] - s_m)
      intersected with the first enclosure, then x''([s]) and the second order from it.

    The naive ``rho_j([s]) - |A_j B_j(X)|`` loses the correlation between a slack
    cable's length and the pose (both move with time), and the first-order form
    that between V_j(s) and d/ds |A_j B_j| (the controller drives them together).
    Point quantities at s_m use a Krawczyk box of their own (as narrow as
    rounding allows); only the derivatives over [s] use the box over T,
    ``kr_t``.  x' and x'' come from differentiating F(x(s), s) = 0 (implicit
    function theorem): J x' = 2 rho_k V_k on the rows (5), and J x'' = q with
    q = -2 |X_i' - X_j'|^2 on the rows (4), 2 (V_k^2 + rho_k V_k') - 2 |B_k'|^2 on (5).
    """
    s_m = 0.5 * (s_lo + s_hi)
    rho_m = length_enclosure(seg, s_m, s_m)
    if len(z) == 12:
        res_m = geometric_residual_interval(model, z, rho_m, t)
    else:
        res_m = combined_residual_interval(model, z, rho_m, t)
    if s_hi == s_lo:
        return rho_m[slack] - _centered_distances(model, kr_t, z, res_m, slack)
    try:
        kr_m = krawczyk_inside(res_m, z, kr_t, jac_box, inflation)
    except (CertificationError, IntervalError):
        return None
    g_m = rho_m[slack] - _centered_distances(model, kr_m, z, res_m, slack)
    n_unknowns = len(z)
    n = len(t)
    ds = Interval(np.nextafter(s_lo - s_m, -np.inf), np.nextafter(s_hi - s_m, np.inf))

    def projections(xdot: Interval, dvec: Interval) -> tuple[Interval, Interval]:
        """B_j' = a_j x' (k, 3) and (B_j - A_j).B_j' of the slack cables."""
        bdot = matmul(model.affine[slack], xdot[:12].reshape(4, 3))
        return bdot, (dvec * bdot).sum(axis=1)

    def slack_rates(kr: KrawczykResult, rho: Interval, vel: Interval) -> tuple[Interval, ...] | None:
        rhs = Interval(np.zeros(n_unknowns), np.zeros(n_unknowns))
        rhs[6 : 6 + n] = (rho[t] * vel[t]) * 2.0
        xdot = _linear_enclosure(kr, rhs)
        if xdot is None:
            return None
        xb = kr.box[:12]
        dvec = model.attachment_box(xb, slack) - model.exit_points[slack]  # (k, 3)
        bdot, proj = projections(xdot, dvec)
        dist = distances_interval(model, xb, slack)
        return vel[slack] - proj / dist, xdot, dvec, bdot, dist, proj

    rho_t = length_enclosure(seg, s_lo, s_hi)
    vel_t = velocity_enclosure(seg, s_lo, s_hi)
    over_t = slack_rates(kr_t, rho_t, vel_t)
    if over_t is None:
        return None
    gdot_t, xdot, dvec, bdot, dist, proj = over_t
    first = g_m + gdot_t * ds
    if n != 6:
        return first
    at_m = slack_rates(kr_m, rho_m, velocity_enclosure(seg, s_m, s_m))
    if at_m is None:
        return first
    gdot_m = at_m[0]
    acc_t = acceleration_enclosure(seg, s_lo, s_hi)
    xddot = _pose_acceleration(model, kr_t, t, xdot, rho_t, vel_t, acc_t)
    if xddot is None:
        return first
    # (s - s_m)^2 / 2 <= mag(ds)^2 / 2 (s_m is a float, not the exact midpoint)
    dm = float(ds.mag().max())
    quad = Interval(0.0, float(np.nextafter(np.nextafter(dm * dm, np.inf) * 0.5, np.inf)))

    def second_order(xddot: Interval, bdot: Interval, proj: Interval) -> Interval:
        bddot = matmul(model.affine[slack], xddot.reshape(4, 3))
        gddot = acc_t[slack] - _distance_second_derivative(bdot, dvec, bddot, dist, proj)
        return g_m + gdot_m * ds + gddot * quad

    second = second_order(xddot, bdot, proj)
    margins = Interval(np.maximum(first.lo, second.lo), np.minimum(first.hi, second.hi))
    if bool(np.all((margins.lo > 0.0) | (margins.hi < 0.0))):
        return margins
    # a sign left undecided: x'(T) again, tighter, x'(s_m) + x''(T) (T - s_m) (x'' is continuous
    # on the segment) intersected with the x'(T) of the linear enclosure; then x''(T) and
    # B_j'(T) from it, and the second order once more
    try:
        xdot = intersect(xdot, at_m[1] + xddot * ds)
    except IntervalError:  # an empty intersection cannot happen mathematically
        pass
    else:
        again = _pose_acceleration(model, kr_t, t, xdot, rho_t, vel_t, acc_t)
        if again is not None:
            xddot = again
        bdot, proj = projections(xdot, dvec)
        second = second_order(xddot, bdot, proj)
        margins = Interval(np.maximum(margins.lo, second.lo), np.minimum(margins.hi, second.hi))
        if bool(np.all((margins.lo > 0.0) | (margins.hi < 0.0))):
            return margins
    return _split_second_order(model, seg, kr_t, t, slack, s_lo, s_hi, rho_t, vel_t, xdot, dvec, dist, bdot,
                               proj, g_m + gdot_m * ds, quad, margins)


def _pose_acceleration(
    model: Model, kr_t: KrawczykResult, t: np.ndarray, xdot: Interval, rho_t: Interval, vel_t: Interval,
    acc_t: Interval | None,
) -> Interval | None:
    """x''(T) from J(X_T) x'' = q (:func:`_refined_margins`) for x'(T) in ``xdot``, rho, V, V' over T
    in ``rho_t``, ``vel_t``, ``acc_t``; ``acc_t`` None: q without its V' terms (the x_rest of
    :func:`_split_second_order`).  None if :func:`_linear_enclosure` does not apply."""
    xd = xdot.reshape(4, 3)
    rig = (xd[_PI] - xd[_PJ]).sqr().sum(axis=1) * -2.0
    bdot_t = matmul(model.affine[t], xd)  # (6, 3)
    if acc_t is None:
        taut_q = (vel_t[t].sqr() - bdot_t.sqr().sum(axis=1)) * 2.0
    else:
        taut_q = (vel_t[t].sqr() + rho_t[t] * acc_t[t] - bdot_t.sqr().sum(axis=1)) * 2.0
    return _linear_enclosure(kr_t, concatenate([rig, taut_q]))


def _distance_second_derivative(bdot: Interval, dvec: Interval, bddot: Interval, dist: Interval,
                                proj: Interval) -> Interval:
    """d'' = (|B'|^2 + (B - A).B'') / d - ((B - A).B')^2 / d^3 of the slack cables (k,), from B' and
    B'' (k, 3), B - A (k, 3), d = |A B| and proj = (B - A).B' (k,)."""
    return (bdot.sqr().sum(axis=1) + (dvec * bddot).sum(axis=1)) / dist - proj.sqr() / (dist * dist.sqr())


def _split_second_order(
    model: Model, seg: WinchSegment, kr_t: KrawczykResult, t: np.ndarray, slack: np.ndarray, s_lo: float,
    s_hi: float, rho_t: Interval, vel_t: Interval, xdot: Interval, dvec: Interval, dist: Interval,
    bdot: Interval, proj: Interval, linear: Interval, quad: Interval, margins: Interval,
) -> Interval:
    """The last stage of :func:`_refined_margins`, for margins the other forms leave undecided:
    the second order ``linear + g''(T) quad`` (``linear`` = g(s_m) + g'(s_m) ds) with g'' split
    along the winches' common time constant.  V_k'(s) = K_k eps(s), one factor eps for every
    cable (:func:`~cdpr_monitor.winch.acceleration_factors`), so x'' = x_rest + x_eps eps with
    J x_rest = q without its V' terms and J x_eps = 2 rho_k K_k on the rows (5), and
    ``g_j'' = (K_j - (B_j - A_j).B_eps / d) eps - [(|B'|^2 + (B_j - A_j).B_rest) / d - proj^2 / d^3]``:
    the slack winch's acceleration and the pose's response to the taut winches' are enclosed as
    one coefficient (near a hold they nearly cancel; enclosed apart, they left margins of a
    few micrometres undecided over 1 ms: 3 to 40 times wider enclosures).  Taken only where it
    proves a margin positive: a margin it would certify negative is left to the other forms (at
    rest the controller brings the slack cables within nanometres of taut, and the NEAR_TAUT
    verdict covers those, [-delta, delta])."""
    k_acc, eps = acceleration_factors(seg, s_lo, s_hi)
    q_eps = Interval(np.zeros(12), np.zeros(12))
    q_eps[6:12] = (rho_t[t] * k_acc[t]) * 2.0
    x_eps = _linear_enclosure(kr_t, q_eps)
    x_rest = _pose_acceleration(model, kr_t, t, xdot, rho_t, vel_t, None)
    if x_eps is None or x_rest is None:
        return margins
    b_eps = matmul(model.affine[slack], x_eps.reshape(4, 3))  # (k, 3)
    b_rest = matmul(model.affine[slack], x_rest.reshape(4, 3))
    coef = k_acc[slack] - (dvec * b_eps).sum(axis=1) / dist
    rest = _distance_second_derivative(bdot, dvec, b_rest, dist, proj)
    split = linear + (coef * eps - rest) * quad
    take = (split.lo > 0.0) & ~((margins.lo > 0.0) | (margins.hi < 0.0))
    return Interval(np.where(take, np.maximum(margins.lo, split.lo), margins.lo),
                    np.where(take, np.minimum(margins.hi, split.hi), margins.hi))


def _tensions_in_time(
    model: Model,
    seg: WinchSegment,
    kr_t: KrawczykResult,
    jac_box: Any,
    inflation: float,
    z: np.ndarray,
    t: np.ndarray,
    lam_t: Interval,
    s_lo: float,
    s_hi: float,
    method: str,
) -> Interval | None:
    """lambda (6,) over [s_lo, s_hi] by the mean-value form in time about s_m (the
    midpoint, where z solves the system): ``lambda(s_m) + lambda'([s]) ([s] - s_m)``.

    ``lambda(s_m)`` solves H lambda = w on a Krawczyk box at the single time s_m
    (as narrow as rounding allows; :func:`krawczyk_inside`, as the refined margins);
    lambda' comes from differentiating H(x(s)) lambda(s) = w(x(s)):
    ``H lambda' = w' - H' lambda`` with, over T, H = H(X_T), lambda = ``lam_t`` (the
    enclosure over the box X_T), x' from J(X_T) x' = 2 rho_k V_k (implicit function
    theorem), h_j' = [-B_j' ; B_j' x A_j] and w' = [0 ; (M g) x C'].  Gauss
    elimination on H(X_T) over-estimates lambda over T many times (the pose box loses
    the correlation between the coordinates); here that over-estimation only
    multiplies the change of lambda over T.  None if not available."""
    s_m = 0.5 * (s_lo + s_hi)
    rho_m = length_enclosure(seg, s_m, s_m)
    res_m = geometric_residual_interval(model, z, rho_m, t)
    try:
        kr_m = krawczyk_inside(res_m, z, kr_t, jac_box, inflation)
        lam_m = solve_tensions(model, kr_m.box[:12], t, method)
    except (CertificationError, IntervalError, SingularSystemError):
        return None
    rho_t = length_enclosure(seg, s_lo, s_hi)
    vel_t = velocity_enclosure(seg, s_lo, s_hi)
    rhs = Interval(np.zeros(12), np.zeros(12))
    rhs[6:12] = (rho_t[t] * vel_t[t]) * 2.0
    xdot = _linear_enclosure(kr_t, rhs)
    if xdot is None:
        return None
    xd = xdot.reshape(4, 3)
    bdot = matmul(model.affine[t], xd)  # (6, 3) B_j'
    cdot = matmul(model.com_affine, xd)  # (3,) C'
    lam_col = Interval(lam_t.lo[:, None], lam_t.hi[:, None])
    # w' - H' lambda = [sum_j lambda_j B_j' ; (M g) x C' - sum_j lambda_j B_j' x A_j]
    top = (bdot * lam_col).sum(axis=0)
    bot = cross(model.weight, cdot) - (cross(bdot, model.exit_points[t]) * lam_col).sum(axis=0)
    try:
        lam_dot = gauss_elimination(wrench_matrix_interval(model, kr_t.box[:12], t), concatenate([top, bot]))
    except SingularSystemError:
        return None
    ds = Interval(np.nextafter(s_lo - s_m, -np.inf), np.nextafter(s_hi - s_m, np.inf))
    return lam_m + lam_dot * ds


def _sign_status(iv: Interval) -> tuple[Status, np.ndarray, np.ndarray]:
    """FEASIBLE if all > 0, UNFEASIBLE if some < 0, else UNCERTAIN."""
    neg = iv.hi < 0.0
    strad = ~(iv.lo > 0.0) & ~neg  # a NaN bound never proves a sign
    if bool(np.any(neg)):
        return Status.UNFEASIBLE, neg, strad
    if bool(np.any(strad)):
        return Status.UNCERTAIN, neg, strad
    return Status.FEASIBLE, neg, strad


def certify_configuration(
    model: Model,
    data: Data,
    taut: tuple[int, ...],
    seg: WinchSegment,
    s_lo: float,
    s_hi: float,
    guess: np.ndarray,
    inflation: float = TRACKER.default("krawczyk_inflation"),
    method: str = TRACKER_INTERNAL.default("method"),
    validate: bool = True,
    near_taut: float = 0.0,
    backend: str = TRACKER_INTERNAL.default("backend"),
) -> Verdict:
    """Certify configuration ``taut`` over ``[seg.start + s_lo, seg.start + s_hi]``.

    ``data`` is the workspace of ``model`` (:class:`Data`, built by ``Data(model)``).
    ``validate=False`` skips :meth:`WinchSegment.check` for callers (the tracker)
    that checked the segment once already.  ``near_taut`` is the tolerance delta
    (m, >= 0) of the NEAR_TAUT status (module docstring); 0 gives it only to a
    margin enclosed in [0, 0].

    ``backend`` (:data:`BACKENDS`): ``"compiled"`` certifies configurations of 1 to
    6 cables with the compiled kernel (:mod:`cdpr_monitor.fastcert`, same
    mathematics, same outward rounding, same verdicts), ``"reference"`` everything
    with :func:`certify_configuration_reference`; another value raises
    :class:`BackendError`.
    """
    if data.model is not model:
        raise ValueError(f"the workspace was built for model {data.model.name!r}, not for this one")
    if validate:
        seg.check(model.n_cables)
    if backend == "compiled":
        if 0 < len(taut) <= 6:
            return _compiled_backend()(
                model, data, taut, seg, s_lo, s_hi, guess, inflation, method, validate=False, near_taut=near_taut
            )
    elif backend != "reference":
        check_backend(backend)
    return certify_configuration_reference(
        model, data, taut, seg, s_lo, s_hi, guess, inflation, method, near_taut
    )


# long: the reference certificate, the paper's steps in order (the specification the compiled
# kernel is checked against, block for block)
def certify_configuration_reference(
    model: Model,
    data: Data,
    taut: tuple[int, ...],
    seg: WinchSegment,
    s_lo: float,
    s_hi: float,
    guess: np.ndarray,
    inflation: float = TRACKER.default("krawczyk_inflation"),
    method: str = TRACKER_INTERNAL.default("method"),
    near_taut: float = 0.0,
) -> Verdict:
    """Reference (numpy) certification of ``taut`` over ``[seg.start + s_lo, seg.start + s_hi]``.

    ``guess`` is an approximate solution (12 unknowns, or 12 + n for n < 6).
    Never raises for mathematical reasons: failures give UNCERTAIN with a reason.
    """
    m = model.n_cables
    seg.check(m)
    if not 0.0 <= s_lo <= s_hi <= seg.duration:
        raise ValueError(f"time offsets [{s_lo}, {s_hi}] outside [0, {seg.duration}]")
    data.certifications += 1
    t = np.asarray(taut, dtype=np.intp)
    n = len(t)

    if n > 6:
        return overconstrained_verdict(taut, s_lo, s_hi)
    rho = length_enclosure(seg, s_lo, s_hi)
    rho_mid = seg.length_at(0.5 * (s_lo + s_hi))
    z, ok = approximate_solution(model, taut, rho_mid, guess)
    if not ok:
        return uncertain_verdict(taut, s_lo, s_hi, Failure.NEWTON_FAILED, None)
    slack = np.setdiff1d(np.arange(m), t)
    try:
        residual_of = geometric_residual_interval if n == 6 else combined_residual_interval
        if n == 6:
            jac_point = geometric_jacobian(model, z, t)

            def jac_box(b: Interval) -> Interval:
                return geometric_jacobian_interval(model, b, t)
        else:
            jac_point = combined_jacobian(model, z, t)

            def jac_box(b: Interval) -> Interval:
                return combined_jacobian_interval(model, b, t)

        if s_hi > s_lo:
            s_m = 0.5 * (s_lo + s_hi)
            res_m = residual_of(model, z, length_enclosure(seg, s_m, s_m), t)
            rate = Interval(np.zeros(len(z)), np.zeros(len(z)))
            rate[6 : 6 + n] = (rho[t] * velocity_enclosure(seg, s_lo, s_hi)[t]) * -2.0
            ds = Interval(np.nextafter(s_lo - s_m, -np.inf), np.nextafter(s_hi - s_m, np.inf))
            kr = krawczyk_moving(res_m, rate, ds, z, jac_point, jac_box, inflation)
        else:
            kr = krawczyk(residual_of(model, z, rho, t), z, jac_point, jac_box, inflation)
        box = kr.box
        xbox = box[:12]
    except CertificationError as err:
        return uncertain_verdict(taut, s_lo, s_hi, err.failure, z, **err.detail)
    except (IntervalError, SingularSystemError) as err:
        return uncertain_verdict(taut, s_lo, s_hi, Failure.POSE_ARITHMETIC, z, detail=str(err))

    margins = Interval(np.zeros(m), np.zeros(m))
    violated: list[int] = []
    straddling: list[int] = []
    if len(slack):
        slack_margin = rho[slack] - distances_interval(model, xbox, slack)
        if bool(np.any(slack_margin.lo <= 0.0)):
            try:
                mv = _refined_margins(model, seg, kr, jac_box, inflation, z, t, slack, s_lo, s_hi)
            except IntervalError:  # e.g. a distance enclosure holding 0: keep the naive margins
                mv = None
            if mv is not None:
                slack_margin = Interval(
                    np.maximum(slack_margin.lo, mv.lo), np.minimum(slack_margin.hi, mv.hi)
                )
        margins[slack] = slack_margin
        geometric, neg, strad = _sign_status(slack_margin)
        violated += [int(c) for c in slack[neg]]
        straddling += [int(c) for c in slack[strad]]
    else:
        geometric = Status.FEASIBLE

    tensions = Interval(np.zeros(m), np.zeros(m))
    failure = Failure.NONE
    detail: dict[str, object] = {}
    try:
        lam = solve_tensions(model, xbox, t, method) if n == 6 else box[12:]
        if n == 6 and s_hi > s_lo and bool(np.any(~(lam.lo > 0.0))):
            mv_lam = _tensions_in_time(model, seg, kr, jac_box, inflation, z, t, lam, s_lo, s_hi, method)
            if mv_lam is not None:
                with contextlib.suppress(IntervalError):  # two enclosures of one value: cannot fail
                    lam = intersect(lam, mv_lam)
        static, neg, strad = _sign_status(lam)
        violated += [int(c) for c in t[neg]]
        straddling += [int(c) for c in t[strad]]
        # tau_j = lambda_j rho_j with rho_j = |A_j B_j| for a dominant cable
        dist = distances_interval(model, xbox, t)
        # both enclose the same length; an empty intersection cannot happen for a
        # valid segment and raises IntervalError (statics uncertain) otherwise
        tensions[t] = lam * intersect(dist, rho[t])
    except SingularSystemError as err:
        static = Status.UNCERTAIN
        failure, detail = err.failure, err.detail
    except IntervalError as err:
        static = Status.UNCERTAIN
        failure, detail = Failure.STATICS_ARITHMETIC, {"detail": str(err)}
    if geometric == Status.FEASIBLE and static == Status.FEASIBLE:
        status = Status.FEASIBLE
    elif Status.UNFEASIBLE in (geometric, static):
        status = Status.UNFEASIBLE
    else:
        status = Status.UNCERTAIN
    near: tuple[int, ...] = ()
    if status == Status.UNCERTAIN and static == Status.FEASIBLE and near_taut_margins(
        margins.lo, margins.hi, straddling, near_taut
    ):
        status = geometric = Status.NEAR_TAUT
        near = tuple(sorted(straddling))
        failure = Failure.NEAR_TAUT
        reason = near_taut_reason(near, near_taut)
    elif failure != Failure.NONE:
        reason = failure_reason(failure, **detail)
    elif status != Status.FEASIBLE:
        failure = Failure.SIGNS
        reason = signs_reason(geometric, static)
    else:
        reason = ""
    return Verdict(
        status, geometric, static, taut, s_lo, s_hi, box, tensions, margins,
        tuple(sorted(violated)), tuple(sorted(straddling)), reason, z,
        decided_room(margins, tensions), near, failure,
    )
