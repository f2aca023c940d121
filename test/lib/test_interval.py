"""Enclosure property of :mod:`cdpr_monitor.interval` and :mod:`cdpr_monitor.linear`.

Every test picks random real points inside the operand intervals (float points, whose
exact value is the real number they stand for), computes the exact result with mpmath
and checks ``lo <= exact <= hi`` with the bounds converted exactly (``mpf(float)``).

Precision of the reference: ring operations (``+ - *``, sums, dot and matrix products,
cross products, squares) are evaluated with ``mp.workprec(RING_PREC)`` binary digits,
which makes them EXACT for binary64 inputs of the magnitudes used here (|x| in
[1e-320, 1e160]: a sum of 12 products spans fewer than 2 * 1100 + 60 bits). Division,
square roots and exp use 50 decimal digits: the outward-rounded bounds are at least
one ulp (1e-16 relative) away from the true value, far above 1e-50.
"""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
from mpmath import mp

from cdpr_monitor import interval as ia
from cdpr_monitor.interval import Interval, IntervalError
from cdpr_monitor.linear import SingularSystemError, gauss_elimination, krawczyk_solve

RING_PREC = 4600  # bits: exact for every + - * of the binary64 values below
DPS = 50

CHECKS = {"n": 0}


@pytest.fixture(scope="module", autouse=True)
def _report_counts():
    yield
    print(f"\n[test_interval] enclosure checks performed: {CHECKS['n']}")


def mpf(x: float) -> mpmath.mpf:
    return mpmath.mpf(float(x))


def assert_in(lo: float, hi: float, exact: mpmath.mpf, what: str) -> None:
    """``lo <= exact <= hi`` exactly (bounds converted without rounding)."""
    CHECKS["n"] += 1
    if not (mpf(lo) <= exact <= mpf(hi)):
        raise AssertionError(f"{what}: exact {mpmath.nstr(exact, 25)} not in [{lo!r}, {hi!r}]")


def assert_all_in(iv: Interval, exact: np.ndarray, what: str) -> None:
    """Elementwise enclosure; ``exact`` is an object array of mpf of iv's shape."""
    assert iv.lo.shape == np.shape(exact), (iv.lo.shape, np.shape(exact))
    assert not np.isnan(iv.lo).any() and not np.isnan(iv.hi).any(), f"{what}: NaN bound"
    for idx in np.ndindex(iv.lo.shape):
        assert_in(iv.lo[idx], iv.hi[idx], exact[idx], f"{what}{list(idx)}")


def to_mp(a: np.ndarray) -> np.ndarray:
    out = np.empty(np.shape(a), dtype=object)
    for idx in np.ndindex(out.shape):
        out[idx] = mpf(np.asarray(a)[idx])
    return out


# -- random inputs --------------------------------------------------------------------


def rand_floats(rng: np.random.Generator, shape: tuple[int, ...], emin: int = -20, emax: int = 20) -> np.ndarray:
    """Random floats of both signs, magnitudes 10**emin .. 10**emax (log-uniform)."""
    mant = rng.uniform(1.0, 10.0, size=shape)
    expo = rng.integers(emin, emax + 1, size=shape).astype(float)
    sign = rng.choice([-1.0, 1.0], size=shape)
    return sign * mant * 10.0**expo


def rand_interval(
    rng: np.random.Generator, shape: tuple[int, ...], emin: int = -20, emax: int = 20, positive: bool = False
) -> Interval:
    """Random intervals: points, one-ulp-wide, relatively tiny, wide and zero-straddling."""
    c = rand_floats(rng, shape, emin, emax)
    if positive:
        c = np.abs(c)
    kind = rng.integers(0, 5, size=shape)
    rel = np.choose(kind, [0.0, 2.0**-52, 1e-12, 1e-4, 0.7 if positive else 3.0])
    w = np.abs(c) * rel * rng.uniform(0.1, 1.0, size=shape)
    lo, hi = c - w, c + w
    lo = np.where(kind == 1, np.nextafter(c, -np.inf), lo)
    hi = np.where(kind == 1, np.nextafter(c, np.inf), hi)
    if positive:
        lo = np.maximum(lo, np.abs(c) * 0.25)
    assert np.all(lo <= hi) and np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))
    return Interval(lo, hi)


def pick(rng: np.random.Generator, iv: Interval) -> np.ndarray:
    """A random float point of the interval (end points with probability 1/4 each)."""
    u = rng.random(iv.lo.shape)
    x = iv.lo + u * (iv.hi - iv.lo)
    x = np.where(u < 0.25, iv.lo, np.where(u > 0.75, iv.hi, x))
    return np.clip(x, iv.lo, iv.hi)


SEEDS = list(range(6))
SAMPLES = 6


# -- meta: the checker detects a non-enclosure ----------------------------------------


def test_checker_detects_missing_outward_rounding() -> None:
    # fl(0.1 + 0.2) != 0.1 + 0.2 exactly: a point interval at the float sum must fail
    s = 0.1 + 0.2
    with mp.workprec(RING_PREC):
        exact = mpf(0.1) + mpf(0.2)
    with pytest.raises(AssertionError):
        assert_in(s, s, exact, "unrounded")
    iv = Interval(0.1) + Interval(0.2)
    assert_in(float(iv.lo), float(iv.hi), exact, "rounded")


# -- elementwise arithmetic -------------------------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("op", ["add", "sub", "mul", "div"])
def test_binary_ops_interval_interval(seed: int, op: str) -> None:
    rng = np.random.default_rng(1000 * seed + ["add", "sub", "mul", "div"].index(op))
    n = 40
    a = rand_interval(rng, (n,))
    b = rand_interval(rng, (n,))
    if op == "div":
        z = b.contains_zero()
        b = Interval(np.where(z, np.abs(b.hi) + 1.0, b.lo), np.where(z, np.abs(b.hi) + 2.0, b.hi))
    f = {"add": lambda x, y: x + y, "sub": lambda x, y: x - y, "mul": lambda x, y: x * y, "div": lambda x, y: x / y}[op]
    res = f(a, b)
    for _ in range(SAMPLES):
        xa, xb = pick(rng, a), pick(rng, b)
        prec = {"div": None}.get(op, RING_PREC)
        if prec is None:
            with mp.workdps(DPS):
                exact = np.array([mpf(x) / mpf(y) for x, y in zip(xa, xb)], dtype=object)
        else:
            with mp.workprec(prec):
                exact = np.array([f(mpf(x), mpf(y)) for x, y in zip(xa, xb)], dtype=object)
        assert_all_in(res, exact, f"{op} seed {seed}")


@pytest.mark.parametrize("seed", SEEDS)
def test_binary_ops_mixed_operands(seed: int) -> None:
    """Interval <op> float / ndarray and ndarray <op> Interval (reflected operators)."""
    rng = np.random.default_rng(77 + seed)
    n = 30
    a = rand_interval(rng, (n,))
    p = rand_floats(rng, (n,))
    s = float(rand_floats(rng, (1,))[0])
    nz = Interval(np.abs(a.lo) + 0.5, np.abs(a.lo) + 0.5 + np.abs(a.hi - a.lo))  # 0 not inside
    cases = [
        ("iv+arr", a + p, lambda x, y: x + y, a, p),
        ("arr+iv", p + a, lambda x, y: y + x, a, p),
        ("iv-arr", a - p, lambda x, y: x - y, a, p),
        ("arr-iv", p - a, lambda x, y: y - x, a, p),
        ("iv*arr", a * p, lambda x, y: x * y, a, p),
        ("arr*iv", p * a, lambda x, y: y * x, a, p),
        ("iv*s", a * s, lambda x, y: x * y, a, np.full(n, s)),
        ("s-iv", s - a, lambda x, y: y - x, a, np.full(n, s)),
        ("-iv", -a, lambda x, y: -x, a, p),
    ]
    for name, res, f, iv, pt in cases:
        for _ in range(SAMPLES):
            xa = pick(rng, iv)
            with mp.workprec(RING_PREC):
                exact = np.array([f(mpf(x), mpf(y)) for x, y in zip(xa, pt)], dtype=object)
            assert_all_in(res, exact, name)
    for name, res, f in (
        ("iv/arr", a / p, lambda x, y: x / y),
        ("arr/iv", p / nz, lambda x, y: y / x),
        ("recip", nz.reciprocal(), lambda x, y: 1 / x),
    ):
        iv = nz if name != "iv/arr" else a
        for _ in range(SAMPLES):
            xa = pick(rng, iv)
            with mp.workdps(DPS):
                exact = np.array([f(mpf(x), mpf(y)) for x, y in zip(xa, p)], dtype=object)
            assert_all_in(res, exact, name)


def test_division_by_zero_interval_raises() -> None:
    with pytest.raises(IntervalError):
        Interval(1.0, 2.0) / Interval(-1.0, 1.0)
    with pytest.raises(IntervalError):
        Interval(1.0, 2.0) / Interval(0.0, 1.0)
    with pytest.raises(IntervalError):
        Interval(-1.0, 0.0).reciprocal()


def test_underflow_products_and_quotients() -> None:
    """Products and quotients in the subnormal range (rounding error up to eta/2)."""
    rng = np.random.default_rng(5)
    a = Interval(rand_floats(rng, (50,), -170, -150))
    b = Interval(rand_floats(rng, (50,), -170, -150))
    big = Interval(np.abs(rand_floats(rng, (50,), 150, 160)))
    prod, quot = a * b, a / big
    with mp.workprec(RING_PREC):
        assert_all_in(prod, np.array([mpf(x) * mpf(y) for x, y in zip(a.lo, b.lo)]), "subnormal product")
    with mp.workdps(DPS):
        assert_all_in(quot, np.array([mpf(x) / mpf(y) for x, y in zip(a.lo, big.lo)]), "subnormal quotient")
    # exact zero products stay enclosures
    z = Interval(np.zeros(3)) * Interval(np.array([1.0, -1.0, 5e-324]))
    assert np.all(z.lo <= 0.0) and np.all(z.hi >= 0.0)


@pytest.mark.parametrize("seed", SEEDS)
def test_sqr_sqrt(seed: int) -> None:
    rng = np.random.default_rng(300 + seed)
    n = 40
    a = rand_interval(rng, (n,), -150, 150)
    sq = a.sqr()
    assert np.all(sq.lo >= 0.0)
    pos = rand_interval(rng, (n,), -300, 300, positive=True)
    straddle = Interval(-np.abs(rand_floats(rng, (n,))), np.abs(rand_floats(rng, (n,))))
    rt, rt2 = pos.sqrt(), ia.sqrt(straddle)
    for _ in range(SAMPLES):
        xa = pick(rng, a)
        with mp.workprec(RING_PREC):
            assert_all_in(sq, np.array([mpf(x) ** 2 for x in xa], dtype=object), "sqr")
            assert_all_in(ia.sqr(a), np.array([mpf(x) ** 2 for x in xa], dtype=object), "ia.sqr")
        xp = pick(rng, pos)
        xs = np.maximum(pick(rng, straddle), 0.0)  # sqrt is taken on the part x >= 0
        with mp.workdps(DPS):
            assert_all_in(rt, np.array([mpmath.sqrt(mpf(x)) for x in xp], dtype=object), "sqrt")
            assert_all_in(rt2, np.array([mpmath.sqrt(mpf(x)) for x in xs], dtype=object), "sqrt straddle")
    # sqr of a zero-straddling interval starts at 0 (tight: the exact range)
    assert float(Interval(-2.0, 3.0).sqr().lo) == 0.0
    with pytest.raises(IntervalError):
        Interval(-2.0, -1.0).sqrt()
    # subnormal and zero
    s = Interval(np.array([0.0, 5e-324, 1e-310])).sqrt()
    with mp.workdps(DPS):
        assert_all_in(s, np.array([mpmath.sqrt(mpf(x)) for x in (0.0, 5e-324, 1e-310)], dtype=object), "sqrt tiny")


# -- exp ----------------------------------------------------------------------------------

EXP_SPECIAL = [0.0, -0.0, 5e-324, -5e-324, 1e-300, 1e-17, -1e-17, 0.5, -0.5, np.nextafter(0.5, 1.0),
               1.0, -1.0, 2.0, 1e-3 / 5e-3, 0.2, 4.0, 64.0, -64.0, 709.78, -708.4, 700.0, -700.0,
               np.nextafter(1.0, 2.0), 123.456, -0.693147180559945, 0.693147180559945]


def _exp_points(rng: np.random.Generator, n: int) -> np.ndarray:
    wide = rng.uniform(-700.0, 700.0, size=n)
    small = rand_floats(rng, (n,), -20, 0)
    # near the argument-halving thresholds 0.5 * 2**j
    near = rng.choice([-1.0, 1.0], size=n) * 0.5 * 2.0 ** rng.integers(0, 11, size=n)
    near = near * (1 + rng.uniform(-1e-15, 1e-15, n))
    pts = np.concatenate([wide, small, near, [x for x in EXP_SPECIAL if abs(x) <= 700.0]])
    return pts


def test_exp_scalar_encloses() -> None:
    rng = np.random.default_rng(11)
    pts = _exp_points(rng, 200)
    with mp.workdps(DPS):
        for x in pts:
            lo, hi = ia.exp_scalar(float(x))
            assert isinstance(lo, float) and isinstance(hi, float) and lo <= hi
            assert_in(lo, hi, mpmath.exp(mpf(x)), f"exp_scalar({x!r})")
            # and it is not useless (relative width grows like 2**k ulp with the k squarings)
            assert mpf(hi) - mpf(lo) <= mpmath.exp(mpf(x)) * mpf(2) ** -30
    for bad in (math.nan, math.inf, 700.5, -701.0):
        with pytest.raises(IntervalError):
            ia.exp_scalar(bad)


def test_exp_interval_encloses() -> None:
    rng = np.random.default_rng(12)
    pts = np.clip(_exp_points(rng, 100), -700.0, 700.0)
    point_iv = Interval(pts)
    res_a, res_b = ia.exp(point_iv), point_iv.exp()
    with mp.workdps(DPS):
        exact = np.array([mpmath.exp(mpf(x)) for x in pts], dtype=object)
    assert_all_in(res_a, exact, "exp point")
    assert_all_in(res_b, exact, "Interval.exp point")
    # wide intervals (exp is increasing; check interior points and the end points)
    c = rng.uniform(-690.0, 690.0, size=60)
    w = np.abs(rand_floats(rng, (60,), -15, 0))
    iv = Interval(c - w, c + w)
    res = iv.exp()
    for _ in range(SAMPLES):
        x = pick(rng, iv)
        with mp.workdps(DPS):
            assert_all_in(res, np.array([mpmath.exp(mpf(v)) for v in x], dtype=object), "exp interval")
    # scalar operand of the module function
    lo_hi = ia.exp(0.25)
    with mp.workdps(DPS):
        assert_in(float(lo_hi.lo), float(lo_hi.hi), mpmath.exp(mpf(0.25)), "exp(0.25)")
    with pytest.raises(IntervalError):
        Interval(np.array([1.0, 800.0])).exp()


# -- sums, dot, matmul --------------------------------------------------------------------


def _mp_sum(vals) -> mpmath.mpf:
    acc = mpmath.mpf(0)
    for v in vals:
        acc += v
    return acc


@pytest.mark.parametrize("seed", SEEDS)
def test_sum_and_dot(seed: int) -> None:
    rng = np.random.default_rng(500 + seed)
    for n in (1, 2, 3, 5, 12, 40):
        a = rand_interval(rng, (4, n))
        b = rand_interval(rng, (4, n))
        s_all, s0, s1 = a.sum(), a.sum(axis=0), a.sum(axis=1)
        d = ia.dot(a, b)
        d_pt = ia.dot(a, b.lo)
        for _ in range(SAMPLES):
            xa, xb = pick(rng, a), pick(rng, b)
            with mp.workprec(RING_PREC):
                ma, mb = to_mp(xa), to_mp(xb)
                assert_in(float(s_all.lo), float(s_all.hi), _mp_sum(ma.ravel()), f"sum n={n}")
                assert_all_in(s0, np.array([_mp_sum(ma[:, j]) for j in range(n)], dtype=object), "sum axis0")
                assert_all_in(s1, np.array([_mp_sum(ma[i]) for i in range(4)], dtype=object), "sum axis1")
                assert_all_in(d, np.array([_mp_sum(ma[i] * mb[i]) for i in range(4)], dtype=object), "dot")
                mbl = to_mp(b.lo)
                assert_all_in(d_pt, np.array([_mp_sum(ma[i] * mbl[i]) for i in range(4)], dtype=object), "dot pt")


CANCEL = [
    [1e16, 1.0, -1e16],
    [1.0, 1e100, 1.0, -1e100],
    [1e16, 1.0, 1.0, -1e16, 0.5],
    [3.0, 1e-30, -3.0],
    [2.0**60, -(2.0**60), 2.0**-60],
    [0.1] * 10 + [-1.0],
]


@pytest.mark.parametrize("vals", CANCEL)
def test_ill_conditioned_sums(vals: list[float]) -> None:
    v = np.array(vals)
    with mp.workprec(RING_PREC):
        exact = _mp_sum(to_mp(v))
    s = Interval(v).sum()
    assert_in(float(s.lo), float(s.hi), exact, f"sum {vals}")
    ones = np.ones_like(v)
    d = ia.dot(Interval(v), ones)
    assert_in(float(d.lo), float(d.hi), exact, f"dot {vals}")
    m = ia.matmul(v[None, :], ones)
    assert_in(float(m.lo[0]), float(m.hi[0]), exact, f"matmul row {vals}")
    m2 = ia.matmul(Interval(v[None, :]), Interval(ones))
    assert_in(float(m2.lo[0]), float(m2.hi[0]), exact, f"matmul interval row {vals}")


def hilbert(n: int, shift: float = 1.0) -> np.ndarray:
    i = np.arange(n)
    return 1.0 / (i[:, None] + i[None, :] + shift)


def _mp_matmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Exact product of object arrays (2D @ 2D or 2D @ 1D)."""
    vec = b.ndim == 1
    bb = b[:, None] if vec else b
    out = np.empty((a.shape[0], bb.shape[1]), dtype=object)
    for i in range(a.shape[0]):
        for j in range(bb.shape[1]):
            out[i, j] = _mp_sum(a[i, k] * bb[k, j] for k in range(a.shape[1]))
    return out[:, 0] if vec else out


def _matrix_kinds(rng: np.random.Generator, n: int, k: int) -> list[tuple[str, object, object]]:
    a_iv = rand_interval(rng, (n, k), -8, 8)
    b_iv = rand_interval(rng, (k, n), -8, 8)
    a_pt = rand_floats(rng, (n, k), -8, 8)
    b_pt = rand_floats(rng, (k, n), -8, 8)
    v_iv = rand_interval(rng, (k,), -8, 8)
    h = hilbert(max(n, k))[:n, :k]
    hi_iv = Interval.from_mid_rad(h, np.abs(h) * 1e-9)
    hinv = np.linalg.inv(hilbert(k)) if k <= 12 else None
    out = [
        ("pt@pt", a_pt, b_pt),
        ("pt@iv", a_pt, b_iv),
        ("iv@pt", a_iv, b_pt),
        ("iv@iv", a_iv, b_iv),
        ("iv@vec", a_iv, v_iv),
        ("pt@vec", a_pt, v_iv.lo),
        ("hilbert@hilbert", h, hilbert(k)[:, :n]),
        ("hilbert_iv@pt", hi_iv, b_pt),
    ]
    if hinv is not None:
        out.append(("hilbert@inv", h, hinv))  # heavy cancellation: result near the identity
    return out


@pytest.mark.parametrize("n,k", [(1, 1), (2, 3), (3, 3), (4, 3), (6, 6), (7, 12), (12, 12), (12, 4)])
def test_matmul_encloses(n: int, k: int) -> None:
    rng = np.random.default_rng(100 * n + k)
    for name, a, b in _matrix_kinds(rng, n, k):
        res = ia.matmul(a, b)
        samples = 2 if n * k >= 100 else 4
        for _ in range(samples):
            pa = pick(rng, a) if isinstance(a, Interval) else np.asarray(a)
            pb = pick(rng, b) if isinstance(b, Interval) else np.asarray(b)
            with mp.workprec(RING_PREC):
                exact = _mp_matmul(to_mp(pa), to_mp(pb))
            assert_all_in(res, exact, f"matmul {name} {n}x{k}")


def test_matmul_underflow_and_shape_error() -> None:
    rng = np.random.default_rng(9)
    a = rand_floats(rng, (5, 5), -165, -160)
    b = rand_floats(rng, (5, 5), -165, -158)
    res = ia.matmul(a, Interval(b))
    with mp.workprec(RING_PREC):
        assert_all_in(res, _mp_matmul(to_mp(a), to_mp(b)), "matmul subnormal")
    with pytest.raises(ValueError):
        ia.matmul(np.ones((2, 3)), np.ones((2, 3)))


@pytest.mark.parametrize("seed", SEEDS)
def test_cross_and_skew(seed: int) -> None:
    rng = np.random.default_rng(700 + seed)
    a = rand_interval(rng, (8, 3), -10, 10)
    b = rand_interval(rng, (8, 3), -10, 10)
    res = ia.cross(a, b)
    sk = ia.skew(a)
    for _ in range(SAMPLES):
        xa, xb = pick(rng, a), pick(rng, b)
        with mp.workprec(RING_PREC):
            ma, mb = to_mp(xa), to_mp(xb)
            exact = np.empty((8, 3), dtype=object)
            for i in range(8):
                x, y = ma[i], mb[i]
                exact[i] = [x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0]]
                # [a]_x b = a x b for the point of the skew interval matrix
        assert_all_in(res, exact, "cross")
        # skew matrices are exact: the chosen point's skew matrix lies inside
        for i in range(8):
            x = xa[i]
            m = np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])
            assert np.all(sk.lo[i] <= m) and np.all(m <= sk.hi[i])
            CHECKS["n"] += 9


@pytest.mark.parametrize("seed", SEEDS)
def test_norms(seed: int) -> None:
    rng = np.random.default_rng(800 + seed)
    for n in (1, 3, 12):
        v = rand_interval(rng, (n,), -100, 100)
        m = rand_interval(rng, (n, n), -100, 100)
        n2, ninf_v, ninf_m = ia.norm2_upper(v), ia.norm_inf_upper(v), ia.norm_inf_upper(m)
        for _ in range(SAMPLES):
            xv, xm = pick(rng, v), pick(rng, m)
            with mp.workdps(DPS):
                # 50 digits: the norm is a sum of positive terms, no cancellation
                exact2 = mpmath.sqrt(_mp_sum(mpf(x) ** 2 for x in xv))
                assert_in(-math.inf, n2, exact2, "norm2_upper")
            with mp.workprec(RING_PREC):
                assert_in(-math.inf, ninf_v, max(abs(mpf(x)) for x in xv), "norm_inf vector")
                rows = [_mp_sum(abs(mpf(x)) for x in row) for row in xm]
                assert_in(-math.inf, ninf_m, max(rows), "norm_inf matrix")
        # and the bounds are not trivially huge
        with mp.workdps(DPS):
            mag = v.mag()
            true_max = mpmath.sqrt(_mp_sum(mpf(x) ** 2 for x in mag))
            assert mpf(n2) <= true_max * (1 + mpf(1e-12)) + mpf(1e-300)


@pytest.mark.parametrize("seed", SEEDS)
def test_hull_intersect_mid_rad(seed: int) -> None:
    rng = np.random.default_rng(900 + seed)
    a = rand_interval(rng, (30,))
    b = rand_interval(rng, (30,))
    h = ia.hull(a, b)
    assert a.subset_of(h) and b.subset_of(h)
    # the smallest: its bounds are bounds of a or b
    assert np.all((h.lo == a.lo) | (h.lo == b.lo)) and np.all((h.hi == a.hi) | (h.hi == b.hi))
    # hull with a point
    p = rand_floats(rng, (30,))
    hp = ia.hull(a, p)
    assert np.all(hp.contains(p)) and a.subset_of(hp)
    # intersection: overlapping intervals built from a
    c = Interval(pick(rng, a), a.hi + np.abs(a.hi) + 1.0)
    i = ia.intersect(a, c)
    for _ in range(SAMPLES):
        x = pick(rng, i)
        assert np.all(a.contains(x)) and np.all(c.contains(x))
    assert np.all(i.lo == np.maximum(a.lo, c.lo)) and np.all(i.hi == np.minimum(a.hi, c.hi))
    with pytest.raises(IntervalError):
        ia.intersect(Interval(0.0, 1.0), Interval(np.nextafter(1.0, 2.0), 2.0))
    # mid_rad encloses, width bounds hi - lo (exact comparison)
    m, r = a.mid_rad()
    with mp.workprec(RING_PREC):
        for j in range(30):
            CHECKS["n"] += 3
            assert mpf(m[j]) - mpf(r[j]) <= mpf(a.lo[j]) and mpf(a.hi[j]) <= mpf(m[j]) + mpf(r[j])
            assert mpf(a.width()[j]) >= mpf(a.hi[j]) - mpf(a.lo[j])
    fm = Interval.from_mid_rad(m, r)
    assert a.subset_of(fm)
    # checked constructor
    with pytest.raises(IntervalError):
        Interval.checked(1.0, 0.0)
    with pytest.raises(IntervalError):
        Interval.checked(math.nan, 1.0)


# -- linear systems ---------------------------------------------------------------------


def _mp_solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    with mp.workdps(60):
        am = mpmath.matrix([[mpf(x) for x in row] for row in a])
        if b.ndim == 1:
            sol = mpmath.lu_solve(am, mpmath.matrix([mpf(x) for x in b]))
            return np.array([sol[i] for i in range(len(b))], dtype=object)
        cols = []
        for j in range(b.shape[1]):
            sol = mpmath.lu_solve(am, mpmath.matrix([mpf(x) for x in b[:, j]]))
            cols.append([sol[i] for i in range(b.shape[0])])
        return np.array(cols, dtype=object).T


def _random_system(rng: np.random.Generator, n: int, rel: float, kind: str) -> tuple[Interval, Interval]:
    if kind == "random":
        mid = rng.normal(size=(n, n)) + n * 0.3 * np.eye(n)
    elif kind == "scaled":  # rows of very different magnitudes
        mid = (rng.normal(size=(n, n)) + n * 0.3 * np.eye(n)) * 10.0 ** rng.integers(-6, 7, size=(n, 1))
    else:  # hilbert-like, ill-conditioned
        mid = hilbert(n, 1.5)
    a = Interval.from_mid_rad(mid, np.abs(mid) * rel)
    bm = rng.normal(size=n) * 10.0 ** rng.integers(-3, 4)
    b = Interval.from_mid_rad(bm, np.abs(bm) * rel * rng.random(n))
    return a, b


# Hilbert matrices beyond n = 8 are too ill-conditioned for a float preconditioner
LINEAR_CASES = [
    (n, k) for k in ("random", "scaled", "hilbert") for n in (1, 2, 4, 6, 12, 18) if k != "hilbert" or n <= 8
]


@pytest.mark.parametrize("solver", ["gauss", "krawczyk"])
@pytest.mark.parametrize("n,kind", LINEAR_CASES)
def test_linear_solvers_enclose(solver: str, n: int, kind: str) -> None:
    rng = np.random.default_rng(31 * n + len(kind) + (solver == "gauss"))
    solve = gauss_elimination if solver == "gauss" else krawczyk_solve
    rels = [0.0, 1e-12, 1e-7] if kind != "hilbert" else [0.0, 1e-14]
    checked = 0
    for rel in rels:
        a, b = _random_system(rng, n, rel, kind)
        try:
            x = solve(a, b)
        except SingularSystemError:
            # allowed only when the interval matrix is genuinely hard: not for these
            pytest.fail(f"{solver} failed on a regular {kind} system n={n} rel={rel}")
        assert x.shape == (n,)
        for _ in range(3 if n > 6 else 5):
            pa, pb = pick(rng, a), pick(rng, b)
            assert_all_in(x, _mp_solve(pa, pb), f"{solver} {kind} n={n} rel={rel}")
            checked += 1
    assert checked > 0


def test_gauss_matrix_right_hand_side() -> None:
    rng = np.random.default_rng(4)
    a, _ = _random_system(rng, 4, 1e-10, "random")
    bm = rng.normal(size=(4, 10))
    b = Interval.from_mid_rad(bm, np.abs(bm) * 1e-9)
    x = gauss_elimination(a, b)
    assert x.shape == (4, 10)
    for _ in range(4):
        pa, pb = pick(rng, a), pick(rng, b)
        assert_all_in(x, _mp_solve(pa, pb), "gauss matrix rhs")


def test_point_system_is_tight() -> None:
    """A point system's enclosure is a few ulps wide (a sound but useless answer fails)."""
    rng = np.random.default_rng(8)
    a = rng.normal(size=(6, 6)) + 2 * np.eye(6)
    b = rng.normal(size=6)
    for solve in (gauss_elimination, krawczyk_solve):
        x = solve(a, b)
        assert_all_in(x, _mp_solve(a, b), solve.__name__)
        assert np.all(x.width() <= 1e-12 * (1.0 + x.mag()))


SINGULAR = [
    ("exact singular point", np.array([[1.0, 2.0], [2.0, 4.0]]), np.array([[1.0, 2.0], [2.0, 4.0]])),
    ("rank-2 3x3", np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]]),
     np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]])),
    ("contains singular (regular mid)", np.array([[2.0, 1.0], [1.0, 0.3]]), np.array([[2.0, 1.0], [1.0, 0.8]])),
    ("wide around zero", np.array([[-1.0, 0.0], [0.0, 1.0]]), np.array([[1.0, 0.0], [0.0, 1.0]])),
    ("zero matrix", np.zeros((3, 3)), np.zeros((3, 3))),
]


@pytest.mark.parametrize("name,lo,hi", SINGULAR, ids=[s[0] for s in SINGULAR])
@pytest.mark.parametrize("solver", ["gauss", "krawczyk"])
def test_singular_interval_matrix_raises(name: str, lo: np.ndarray, hi: np.ndarray, solver: str) -> None:
    solve = gauss_elimination if solver == "gauss" else krawczyk_solve
    a = Interval(lo, hi)
    b = np.ones(lo.shape[0])
    with pytest.raises(SingularSystemError):
        solve(a, b)


def test_rank_deficient_random_point_matrices_raise() -> None:
    """Integer-valued rank-deficient matrices (exact in binary64): no bounded enclosure exists."""
    rng = np.random.default_rng(21)
    for n in (3, 5, 8):
        for _ in range(5):
            u = rng.integers(-5, 6, size=(n, n - 1)).astype(float)
            v = rng.integers(-5, 6, size=(n - 1, n)).astype(float)
            a = u @ v  # exact: small integers
            b = a @ np.ones(n)  # consistent: infinitely many solutions
            for solve in (gauss_elimination, krawczyk_solve):
                with pytest.raises(SingularSystemError):
                    solve(a, b)


def test_dimension_errors() -> None:
    with pytest.raises(ValueError):
        gauss_elimination(np.ones((2, 3)), np.ones(2))
    with pytest.raises(ValueError):
        krawczyk_solve(np.eye(3), np.ones(2))


def test_format_enclosure_rounds_outward() -> None:
    from decimal import Decimal

    from cdpr_monitor.interval import format_enclosure

    lo, hi = 0.09348472979085015, 0.0934847306699369
    text = format_enclosure(lo, hi)
    assert text == "[0.093484729790, 0.093484730670]"
    a, b = (Decimal(x) for x in text.strip("[]").split(", "))
    assert a <= Decimal(lo) and Decimal(hi) <= b
    assert format_enclosure(-1.5e-13, 2.0, 12) == "[-0.000000000001, 2.000000000000]"
