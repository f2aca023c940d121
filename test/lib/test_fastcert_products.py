"""The compiled kernel's interval products (cdpr_monitor.fastcert): the forms laid out for the
vector units (the loop over independent rows or columns innermost) give the very floats of the
scalar order, and every enclosure holds the exact product.

The exact ranges are computed in rational arithmetic (``fractions.Fraction``: every float is a
rational, every sum and product of them exact; no working precision to choose, unlike mpmath's),
on hard operands: magnitudes from 1e-160 to 1e150 (products down in the subnormal range),
mixed signs, intervals straddling 0, point intervals and exact zeros."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from cdpr_monitor import fastcert


def _hard(rng: np.random.Generator, shape: tuple[int, ...], point: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """An interval matrix [lo, hi] of hard entries (see the module docstring)."""
    mag = 10.0 ** rng.uniform(-160, 150, shape) if rng.random() < 0.3 else 10.0 ** rng.uniform(-3, 3, shape)
    mid = mag * rng.choice([-1.0, 1.0], shape)
    kind = rng.random(shape)
    mid[kind < 0.1] = 0.0
    if point:
        return mid.copy(), mid.copy()
    rad = np.abs(mid) * 10.0 ** rng.uniform(-16, 0, shape)
    rad[kind > 0.8] = 0.0  # point entries
    straddle = (kind > 0.6) & (kind <= 0.8)
    rad[straddle] = np.abs(mid[straddle]) * rng.uniform(1.0, 3.0, int(straddle.sum()))
    return mid - rad, mid + rad


def _exact_range(alo: np.ndarray, ahi: np.ndarray, blo: np.ndarray, bhi: np.ndarray) -> tuple[list, list]:
    """The exact range of every entry of A @ B over the boxes: each entry's sum has every
    variable once, so its range is the sum of the exact ranges of its terms."""
    n, k = alo.shape
    p = blo.shape[1]
    lo: list[list[Fraction]] = []
    hi: list[list[Fraction]] = []
    for i in range(n):
        lo.append([])
        hi.append([])
        for j in range(p):
            s_lo = Fraction(0)
            s_hi = Fraction(0)
            for q in range(k):
                a = (Fraction(float(alo[i, q])), Fraction(float(ahi[i, q])))
                b = (Fraction(float(blo[q, j])), Fraction(float(bhi[q, j])))
                prods = [x * y for x in a for y in b]
                s_lo += min(prods)
                s_hi += max(prods)
            lo[i].append(s_lo)
            hi[i].append(s_hi)
    return lo, hi


def _contains(olo: np.ndarray, ohi: np.ndarray, lo: list, hi: list) -> bool:
    return all(Fraction(float(olo[i, j])) <= lo[i][j] and hi[i][j] <= Fraction(float(ohi[i, j]))
               for i in range(olo.shape[0]) for j in range(olo.shape[1]))


def _mm(alo: np.ndarray, ahi: np.ndarray, apt: bool, blo: np.ndarray, bhi: np.ndarray, bpt: bool
        ) -> tuple[np.ndarray, np.ndarray]:
    olo = np.empty((alo.shape[0], blo.shape[1]))
    ohi = np.empty_like(olo)
    fastcert._mm(alo, ahi, apt, blo, bhi, bpt, olo, ohi)
    return olo, ohi


def _by_columns(alo: np.ndarray, ahi: np.ndarray, apt: bool, blo: np.ndarray, bhi: np.ndarray, bpt: bool
                ) -> tuple[np.ndarray, np.ndarray]:
    """A @ B one column of B at a time: _mm's matrix-vector paths, whose sums run over the
    inner index one entry at a time (the scalar order)."""
    cols = [_mm(alo, ahi, apt, np.ascontiguousarray(blo[:, j:j + 1]), np.ascontiguousarray(bhi[:, j:j + 1]), bpt)
            for j in range(blo.shape[1])]
    return np.hstack([c[0] for c in cols]), np.hstack([c[1] for c in cols])


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.array_equal(a.view(np.int64), b.view(np.int64)))


@pytest.mark.parametrize("apt,bpt", [(True, False), (False, True), (False, False)])
def test_matrix_products_are_the_scalar_orders_floats_and_hold_the_exact_range(apt: bool, bpt: bool) -> None:
    rng = np.random.default_rng(23 + 2 * apt + bpt)
    for trial in range(60):
        n, k, p = (int(x) for x in rng.integers(1, 13, 3))
        p = max(p, 2)
        alo, ahi = _hard(rng, (n, k), point=apt)
        blo, bhi = _hard(rng, (k, p), point=bpt)
        olo, ohi = _mm(alo, ahi, apt, blo, bhi, bpt)
        clo, chi = _by_columns(alo, ahi, apt, blo, bhi, bpt)
        assert _same_bits(olo, clo) and _same_bits(ohi, chi), (trial, n, k, p)
        assert _contains(olo, ohi, *_exact_range(alo, ahi, blo, bhi)), (trial, n, k, p)


def _geometric_jacobian(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """An interval matrix with the geometric Jacobian's structural zeros (rigidity row (i, j)
    zero outside the columns of points i and j)."""
    jlo, jhi = _hard(rng, (12, 12))
    for r in range(6):
        for c in range(12):
            if c // 3 not in (fastcert._PI[r], fastcert._PJ[r]):
                jlo[r, c] = jhi[r, c] = 0.0
    return jlo, jhi


def test_geometric_contraction_is_the_general_ones_floats_and_holds_the_exact_range() -> None:
    """_contraction_geometric (rows side by side, structural zeros skipped) against I - Y J by
    _mm one column at a time, and against the exact range of I - Y J."""
    rng = np.random.default_rng(2312)
    eye = np.eye(12)
    for trial in range(40):
        y, _ = _hard(rng, (12, 12), point=True)
        jlo, jhi = _geometric_jacobian(rng)
        clo = np.empty((12, 12))
        chi = np.empty((12, 12))
        fastcert._contraction_geometric(y, jlo, jhi, clo, chi)
        plo, phi = _by_columns(y, y, True, jlo, jhi, False)
        assert _same_bits(clo, np.array([[fastcert._down(eye[i, j] - phi[i, j]) for j in range(12)]
                                         for i in range(12)]))
        assert _same_bits(chi, np.array([[fastcert._up(eye[i, j] - plo[i, j]) for j in range(12)]
                                         for i in range(12)]))
        lo, hi = _exact_range(y, y, jlo, jhi)
        exact_lo = [[Fraction(int(i == j)) - hi[i][j] for j in range(12)] for i in range(12)]
        exact_hi = [[Fraction(int(i == j)) - lo[i][j] for j in range(12)] for i in range(12)]
        assert _contains(clo, chi, exact_lo, exact_hi), trial


def test_products_with_a_prepared_contraction_are_mms_floats() -> None:
    """_cmv_pre (C w) and _mm_right_pre (A C) on C prepared by _mid_rad_pre give _mm's floats
    (the scalar order) and hold the exact range."""
    rng = np.random.default_rng(2313)
    for trial in range(40):
        n = int(rng.choice([12, 13, 17]))
        clo, chi = _hard(rng, (n, n))
        cpre = np.empty((5, n, n))
        fastcert._mid_rad_pre(clo, chi, cpre)
        wlo, whi = _hard(rng, (n, 1))
        plo = np.empty(n)
        phi = np.empty(n)
        fastcert._cmv_pre(cpre, wlo[:, 0].copy(), whi[:, 0].copy(), plo, phi)
        rlo, rhi = _mm(clo, chi, False, wlo, whi, False)
        assert _same_bits(plo, rlo[:, 0]) and _same_bits(phi, rhi[:, 0]), trial
        assert _contains(plo.reshape(n, 1), phi.reshape(n, 1), *_exact_range(clo, chi, wlo, whi)), trial
        ns = int(rng.integers(1, 7))
        alo, ahi = _hard(rng, (ns, n))
        olo = np.empty((ns, n))
        ohi = np.empty((ns, n))
        fastcert._mm_right_pre(alo, ahi, cpre, olo, ohi)
        rlo, rhi = _by_columns(alo, ahi, False, clo, chi, False)
        assert _same_bits(olo, rlo) and _same_bits(ohi, rhi), trial
        assert _contains(olo, ohi, *_exact_range(alo, ahi, clo, chi)), trial
