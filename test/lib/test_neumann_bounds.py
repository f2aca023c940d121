"""The Neumann bounds of the linear enclosures J v = rhs (x' and x'' of the refined slack
margins, the tensions in time): the infinity norm and the weighted norm of |C|, C = I - Y J(X),
in the compiled kernel (``fastcert._neumann_bounds``, ``fastcert._linear_enclosure``) and the
numpy reference (``interval.weighted_norm_upper``, ``certify._linear_enclosure``).

* every bound holds the exact norm of the weights it returns, computed in rational arithmetic
  (``fractions.Fraction``), on matrices with magnitudes from 1e-160 to 1e150;
* the enclosure holds the solution of every sampled system (J in J(X), rhs in its box, solved in
  50-digit mpmath), also where the infinity norm of |C| is >= 1 and only the weighted one applies
  (rows of very different scales, as the pose and lambda unknowns of the combined system);
* where neither applies, no enclosure is claimed."""

from __future__ import annotations

from fractions import Fraction

import mpmath
import numpy as np
import pytest

from cdpr_monitor import fastcert
from cdpr_monitor.certify import KrawczykResult, _linear_enclosure
from cdpr_monitor.interval import Interval, matmul, norm_inf_upper, weighted_norm_upper


def _exact_weighted(mag: np.ndarray, u: np.ndarray) -> Fraction:
    """max_i (|C| u)_i / u_i in rational arithmetic."""
    n, k = mag.shape
    best = Fraction(0)
    for i in range(n):
        s = sum((Fraction(float(mag[i, j])) * Fraction(float(u[j])) for j in range(k)), Fraction(0))
        best = max(best, s / Fraction(float(u[i])))
    return best


def _exact_inf(mag: np.ndarray) -> Fraction:
    return max(sum((Fraction(float(x)) for x in row), Fraction(0)) for row in mag)


def _hard_matrix(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    mag = 10.0 ** rng.uniform(-160, 150, (n, n)) if rng.random() < 0.3 else 10.0 ** rng.uniform(-3, 1, (n, n))
    mid = mag * rng.choice([-1.0, 1.0], (n, n))
    mid[rng.random((n, n)) < 0.1] = 0.0
    rad = np.abs(mid) * 10.0 ** rng.uniform(-16, 0, (n, n))
    return mid - rad, mid + rad


@pytest.mark.parametrize("seed", range(40))
def test_norm_bounds_hold_the_exact_norms(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 19))
    lo, hi = _hard_matrix(rng, n)
    mag = np.maximum(np.abs(lo), np.abs(hi))
    nb = np.empty(n + 2)
    fastcert._neumann_bounds(lo, hi, nb)
    u = nb[2:]
    assert np.all(u > 0.0)
    assert Fraction(float(nb[0])) >= _exact_inf(mag)
    assert Fraction(float(nb[1])) >= _exact_weighted(mag, u)
    u_ref, beta_u = weighted_norm_upper(Interval(lo, hi), norm_inf_upper(Interval(lo, hi)))
    assert np.all(u_ref > 0.0)
    assert Fraction(beta_u) >= _exact_weighted(mag, u_ref)
    assert Fraction(norm_inf_upper(Interval(lo, hi))) >= _exact_inf(mag)


def _system(rng: np.random.Generator, n: int, scaled: bool, width: float):
    """J(X) = [J0 - R, J0 + R] with Y the float inverse of J0, and an interval rhs.  ``scaled``:
    rows and columns of scales 1e-3 .. 1e3 (the inverse then couples them unevenly, so that the
    infinity norm of |I - Y J| exceeds its spectral radius by far)."""
    j0 = rng.normal(size=(n, n)) + 3.0 * np.eye(n)
    if scaled:
        d = 10.0 ** rng.uniform(-3, 3, n)
        e = 10.0 ** rng.uniform(-3, 3, n)
        j0 = d[:, None] * j0 * e[None, :]
    r = np.abs(j0) * width * rng.uniform(0.0, 1.0, (n, n))
    jlo, jhi = j0 - r, j0 + r
    y = np.linalg.inv(j0)
    rm = rng.normal(size=n) * (d if scaled else 1.0)
    rr = np.abs(rm) * width * rng.uniform(0.0, 1.0, n)
    return y, jlo, jhi, rm - rr, rm + rr


def _compiled(y, jlo, jhi, rlo, rhi):
    n = y.shape[0]
    clo = np.empty((n, n))
    chi = np.empty((n, n))
    fastcert._contraction(y, jlo, jhi, clo, chi)
    cpre = np.empty((5, n, n))
    fastcert._mid_rad_pre(clo, chi, cpre)
    nb = np.empty(n + 2)
    fastcert._neumann_bounds(clo, chi, nb)
    vlo = np.empty(n)
    vhi = np.empty(n)
    ok = fastcert._linear_enclosure(y, jlo, jhi, cpre, nb, rlo, rhi, vlo, vhi)
    return ok, nb, vlo, vhi


def _reference(y, jlo, jhi, rlo, rhi):
    n = y.shape[0]
    jac = Interval(jlo, jhi)
    c = Interval(np.eye(n), np.eye(n)) - matmul(y, jac)
    kr = KrawczykResult(Interval(np.zeros(n), np.zeros(n)), y, c, jac)
    return _linear_enclosure(kr, Interval(rlo, rhi))


def _solutions_inside(rng, y, jlo, jhi, rlo, rhi, vlo, vhi, samples: int = 12) -> None:
    n = y.shape[0]
    mpmath.mp.dps = 50
    for k in range(samples):
        pick = rng.random((n, n)) if k > 1 else np.full((n, n), float(k))  # the two vertices, then inside
        jj = [[mpmath.mpf(float(jlo[i, c])) + (mpmath.mpf(float(jhi[i, c])) - mpmath.mpf(float(jlo[i, c])))
               * mpmath.mpf(float(pick[i, c])) for c in range(n)] for i in range(n)]
        t = rng.random(n)
        rr = [mpmath.mpf(float(rlo[i])) + (mpmath.mpf(float(rhi[i])) - mpmath.mpf(float(rlo[i])))
              * mpmath.mpf(float(t[i])) for i in range(n)]
        v = mpmath.lu_solve(mpmath.matrix(jj), mpmath.matrix(rr))
        for i in range(n):
            assert mpmath.mpf(float(vlo[i])) <= v[i] <= mpmath.mpf(float(vhi[i])), (k, i)


@pytest.mark.parametrize("seed", range(30))
@pytest.mark.parametrize("scaled", [False, True])
def test_linear_enclosure_holds_every_solution(seed: int, scaled: bool) -> None:
    rng = np.random.default_rng(1000 * scaled + seed)
    n = int(rng.integers(3, 15))
    y, jlo, jhi, rlo, rhi = _system(rng, n, scaled, 10.0 ** rng.uniform(-6, -1.5))
    ok, nb, vlo, vhi = _compiled(y, jlo, jhi, rlo, rhi)
    ref = _reference(y, jlo, jhi, rlo, rhi)
    if not (nb[0] < 1.0 or nb[1] < 1.0):
        assert not ok
        return
    assert ok and ref is not None
    _solutions_inside(rng, y, jlo, jhi, rlo, rhi, vlo, vhi)
    _solutions_inside(rng, y, jlo, jhi, rlo, rhi, ref.lo, ref.hi)


def test_the_weighted_bound_applies_where_the_infinity_norm_does_not() -> None:
    """Scaled systems whose |I - Y J| has an infinity norm >= 1 and a spectral radius well
    below 1: the weighted bound gives the enclosure (before, none was claimed)."""
    found = 0
    for seed in range(400):
        rng = np.random.default_rng(seed)
        n = 12
        y, jlo, jhi, rlo, rhi = _system(rng, n, True, 10.0 ** rng.uniform(-4, -2))
        ok, nb, vlo, vhi = _compiled(y, jlo, jhi, rlo, rhi)
        if nb[0] >= 1.0 and nb[1] < 0.9:
            assert ok
            _solutions_inside(rng, y, jlo, jhi, rlo, rhi, vlo, vhi, samples=6)
            ref = _reference(y, jlo, jhi, rlo, rhi)
            assert ref is not None
            found += 1
    assert found >= 5


def test_no_bound_from_infinite_or_nan_entries() -> None:
    """An overflowed contraction (entries near 1e308, inf or NaN) gives no bound below 1 in
    either norm, and no enclosure."""
    n = 4
    for bad in (1e308, np.inf, np.nan):
        lo = np.full((n, n), 0.01)
        hi = np.full((n, n), 0.02)
        hi[1, 2] = bad
        nb = np.empty(n + 2)
        fastcert._neumann_bounds(lo, hi, nb)
        assert not nb[0] < 1.0 and not nb[1] < 1.0, (bad, nb[:2])
        _u, beta_u = weighted_norm_upper(Interval(lo, hi), norm_inf_upper(Interval(lo, hi)))
        assert not beta_u < 1.0, bad
    y = np.eye(n)
    jlo = np.eye(n) * 0.999
    jhi = np.eye(n) * 1.001
    rlo = np.array([1.0, np.nan, 0.0, 0.0])
    rhi = np.array([1.0, 1.0, 0.0, 0.0])
    ok, _nb, _vlo, _vhi = _compiled(y, jlo, jhi, rlo, rhi)
    assert not ok
    assert _reference(y, jlo, jhi, rlo, rhi) is None
