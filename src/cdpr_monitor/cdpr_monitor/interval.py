"""Rigorous interval arithmetic on numpy arrays, with outward rounding.

An :class:`Interval` holds two float64 arrays ``lo`` and ``hi`` of one shape; it
stands for every real array ``x`` with ``lo <= x <= hi`` elementwise.  Every
operation returns an enclosure of the exact real result for all real operands in
the operand intervals.

How rounding is covered
-----------------------
* ``+ - * /`` and ``sqrt`` are correctly rounded in IEEE 754 binary64 (round to
  nearest), so the exact result lies within half an ulp of the computed one.
  Each computed bound is moved one ulp outward with ``np.nextafter``; that covers
  the rounding error whatever the rounding direction was.
* ``exp`` from the C library is not guaranteed correctly rounded, so it is not
  used: :func:`exp` evaluates a Taylor polynomial of degree 18 in interval
  arithmetic after halving the argument ``k`` times (``|x / 2**k| <= 1/2``), adds
  the Lagrange remainder bound ``e**0.5 * 0.5**19 / 19! < 3e-23`` as an interval,
  and squares the result ``k`` times in interval arithmetic.  Every step is one of
  the correctly rounded operations above, so the result is a proof, not an
  estimate.
* Matrix and dot products use the midpoint-radius form with Rump's a-priori
  bound for floating-point dot products: ``|fl(a.b) - a.b| <= gamma_k |a|.|b|``
  with ``gamma_k = k u / (1 - k u)``, ``u = 2**-53``, valid for any summation
  order (BLAS blocking, FMA), plus an underflow term.  The radius itself is
  computed in floating point and enlarged by the same relative bound.

Infinite and NaN bounds are not supported: constructors reject NaN.
"""

from __future__ import annotations

import math
import sys
from typing import Any, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "Interval", "IntervalError", "as_interval", "concatenate", "cross", "dot", "exp", "exp_scalar",
    "format_enclosure", "format_time", "hull", "intersect", "matmul", "norm2_upper", "norm_inf_upper", "skew", "sqr",
    "sqrt", "stack",
]

FloatArray = NDArray[np.float64]
Operand = Union["Interval", float, int, np.ndarray]

_U = 2.0**-53  # unit roundoff of binary64
_ETA = 2.0**-1074  # smallest positive subnormal
_NEG_INF = -np.inf
_POS_INF = np.inf

# Remainder bound of the degree-18 Taylor polynomial of exp on [-1/2, 1/2]:
# e**0.5 * 0.5**19 / 19! = 2.59e-23 < 3e-23.
_EXP_DEGREE = 18
_EXP_REMAINDER = 3e-23


class IntervalError(ArithmeticError):
    """An interval operation has no enclosure (division by an interval holding 0,
    NaN operands).  Try a narrower input interval (a shorter time step)."""


def _down(x: FloatArray) -> FloatArray:
    return np.nextafter(x, _NEG_INF)


def _up(x: FloatArray) -> FloatArray:
    return np.nextafter(x, _POS_INF)


def _gamma(k: int) -> float:
    """An upper bound of gamma_{k+2} = (k+2) u / (1 - (k+2) u), with margin."""
    ku = (k + 2) * _U
    return 1.01 * ku / (1.0 - ku)


class Interval:
    """An array of closed real intervals ``[lo, hi]`` (float64, any shape)."""

    __slots__ = ("hi", "lo")
    __array_priority__ = 1000  # make ndarray <op> Interval defer to Interval

    lo: FloatArray
    hi: FloatArray

    def __init__(self, lo: ArrayLike, hi: ArrayLike | None = None) -> None:
        lo_arr = np.asarray(lo, dtype=np.float64)
        hi_arr = lo_arr if hi is None else np.asarray(hi, dtype=np.float64)
        if lo_arr.shape != hi_arr.shape:
            lo_arr, hi_arr = np.broadcast_arrays(lo_arr, hi_arr)
            lo_arr = lo_arr.copy()
            hi_arr = hi_arr.copy()
        self.lo = lo_arr
        self.hi = hi_arr

    # -- constructors and views -------------------------------------------------
    @classmethod
    def checked(cls, lo: ArrayLike, hi: ArrayLike | None = None) -> Interval:
        """Build an interval and check ``lo <= hi`` and no NaN."""
        iv = cls(lo, hi)
        if np.isnan(iv.lo).any() or np.isnan(iv.hi).any():
            raise IntervalError("interval bound is NaN")
        if (iv.lo > iv.hi).any():
            raise IntervalError("interval with lo > hi")
        return iv

    @classmethod
    def from_mid_rad(cls, mid: ArrayLike, rad: ArrayLike) -> Interval:
        """The interval ``[mid - rad, mid + rad]``, rounded outward."""
        m = np.asarray(mid, dtype=np.float64)
        r = np.asarray(rad, dtype=np.float64)
        return cls(_down(m - r), _up(m + r))

    @property
    def shape(self) -> tuple[int, ...]:
        """Shape of the interval array."""
        return self.lo.shape

    def __len__(self) -> int:
        return len(self.lo)

    def __getitem__(self, key: Any) -> Interval:
        return Interval(self.lo[key], self.hi[key])

    def __setitem__(self, key: Any, value: Operand) -> None:
        v = as_interval(value)
        self.lo[key] = v.lo
        self.hi[key] = v.hi

    def copy(self) -> Interval:
        """An independent copy."""
        return Interval(self.lo.copy(), self.hi.copy())

    def reshape(self, *shape: int) -> Interval:
        """The same intervals in another shape."""
        return Interval(self.lo.reshape(*shape), self.hi.reshape(*shape))

    @property
    def T(self) -> Interval:
        """The transpose (2-D arrays)."""
        return Interval(self.lo.T, self.hi.T)

    def __repr__(self) -> str:
        return f"Interval(lo={self.lo!r}, hi={self.hi!r})"

    # -- midpoint / radius ----------------------------------------------------
    def mid(self) -> FloatArray:
        """A float midpoint (not rounded: any point inside is fine)."""
        m: FloatArray = 0.5 * (self.lo + self.hi)
        return np.clip(m, self.lo, self.hi)

    def mid_rad(self) -> tuple[FloatArray, FloatArray]:
        """``(m, r)`` with ``[lo, hi]`` contained in ``[m - r, m + r]`` (r rounded up)."""
        m = self.mid()
        r = np.maximum(_up(m - self.lo), _up(self.hi - m))
        return m, r

    def rad(self) -> FloatArray:
        """Radius of each interval, rounded up (see :meth:`mid_rad`)."""
        return self.mid_rad()[1]

    def width(self) -> FloatArray:
        """Upper bound of ``hi - lo``."""
        w: FloatArray = _up(self.hi - self.lo)
        return w

    def mag(self) -> FloatArray:
        """``max |x|`` over the interval."""
        out: FloatArray = np.maximum(np.abs(self.lo), np.abs(self.hi))
        return out

    def mig(self) -> FloatArray:
        """``min |x|`` over the interval (0 if it holds 0)."""
        out: FloatArray = np.where(
            self.lo > 0.0, self.lo, np.where(self.hi < 0.0, -self.hi, 0.0)
        )
        return out

    # -- set operations -----------------------------------------------------------
    def contains(self, x: ArrayLike) -> NDArray[np.bool_]:
        """Whether each interval contains the matching element of ``x``."""
        xa = np.asarray(x, dtype=np.float64)
        out: NDArray[np.bool_] = (self.lo <= xa) & (xa <= self.hi)
        return out

    def contains_zero(self) -> NDArray[np.bool_]:
        """Whether each interval contains 0."""
        out: NDArray[np.bool_] = (self.lo <= 0.0) & (self.hi >= 0.0)
        return out

    def interior_of(self, other: Interval) -> bool:
        """True if self lies strictly inside ``other`` (every component)."""
        return bool(np.all(self.lo > other.lo) and np.all(self.hi < other.hi))

    def subset_of(self, other: Interval) -> bool:
        """Whether every interval lies inside the matching one of ``other``."""
        return bool(np.all(self.lo >= other.lo) and np.all(self.hi <= other.hi))

    # -- arithmetic -------------------------------------------------------------
    def __neg__(self) -> Interval:
        return Interval(-self.hi, -self.lo)

    def __pos__(self) -> Interval:
        return self

    def __add__(self, other: Operand) -> Interval:
        if isinstance(other, Interval):
            return Interval(_down(self.lo + other.lo), _up(self.hi + other.hi))
        o = np.asarray(other, dtype=np.float64)
        return Interval(_down(self.lo + o), _up(self.hi + o))

    __radd__ = __add__

    def __sub__(self, other: Operand) -> Interval:
        if isinstance(other, Interval):
            return Interval(_down(self.lo - other.hi), _up(self.hi - other.lo))
        o = np.asarray(other, dtype=np.float64)
        return Interval(_down(self.lo - o), _up(self.hi - o))

    def __rsub__(self, other: Operand) -> Interval:
        return as_interval(other) - self

    def __mul__(self, other: Operand) -> Interval:
        if isinstance(other, Interval):
            p1 = self.lo * other.lo
            p2 = self.lo * other.hi
            p3 = self.hi * other.lo
            p4 = self.hi * other.hi
            lo = np.minimum(np.minimum(p1, p2), np.minimum(p3, p4))
            hi = np.maximum(np.maximum(p1, p2), np.maximum(p3, p4))
            return Interval(_down(lo), _up(hi))
        o = np.asarray(other, dtype=np.float64)
        p1 = self.lo * o
        p2 = self.hi * o
        return Interval(_down(np.minimum(p1, p2)), _up(np.maximum(p1, p2)))

    __rmul__ = __mul__

    def reciprocal(self) -> Interval:
        """Enclosure of ``1 / x``; raises :class:`IntervalError` if an interval contains 0."""
        if bool(np.any(self.contains_zero())):
            raise IntervalError("division by an interval that contains 0")
        return Interval(_down(1.0 / self.hi), _up(1.0 / self.lo))

    def __truediv__(self, other: Operand) -> Interval:
        o = as_interval(other)
        if bool(np.any(o.contains_zero())):
            raise IntervalError("division by an interval that contains 0")
        q1 = self.lo / o.lo
        q2 = self.lo / o.hi
        q3 = self.hi / o.lo
        q4 = self.hi / o.hi
        lo = np.minimum(np.minimum(q1, q2), np.minimum(q3, q4))
        hi = np.maximum(np.maximum(q1, q2), np.maximum(q3, q4))
        return Interval(_down(lo), _up(hi))

    def __rtruediv__(self, other: Operand) -> Interval:
        return as_interval(other) / self

    def sqr(self) -> Interval:
        """The exact range of ``x**2`` (tighter than ``x * x``)."""
        mig = self.mig()
        mag = self.mag()
        return Interval(np.maximum(_down(mig * mig), 0.0), _up(mag * mag))

    def sqrt(self) -> Interval:
        """``sqrt`` on the part of the interval where it is defined (``x >= 0``)."""
        if bool(np.any(self.hi < 0.0)):
            raise IntervalError("sqrt of an interval that is entirely negative")
        lo = np.maximum(_down(np.sqrt(np.maximum(self.lo, 0.0))), 0.0)
        return Interval(lo, _up(np.sqrt(self.hi)))

    def exp(self) -> Interval:
        """Rigorous enclosure of ``exp(x)`` (see :func:`exp`)."""
        return exp(self)

    def sum(self, axis: int | None = None) -> Interval:
        """Sum along an axis, with a rigorous rounding bound."""
        n = self.lo.size if axis is None else self.lo.shape[axis]
        g = _gamma(n)
        slo = np.sum(self.lo, axis=axis)
        shi = np.sum(self.hi, axis=axis)
        elo = _up(np.sum(np.abs(self.lo), axis=axis) * g + n * _ETA)
        ehi = _up(np.sum(np.abs(self.hi), axis=axis) * g + n * _ETA)
        return Interval(_down(slo - elo), _up(shi + ehi))


def as_interval(x: Operand) -> Interval:
    """Wrap a float or array (exact point values) as an interval."""
    if isinstance(x, Interval):
        return x
    a = np.asarray(x, dtype=np.float64)
    return Interval(a, a)


def hull(a: Operand, b: Operand) -> Interval:
    """The smallest interval holding both ``a`` and ``b``."""
    ia, ib = as_interval(a), as_interval(b)
    return Interval(np.minimum(ia.lo, ib.lo), np.maximum(ia.hi, ib.hi))


def intersect(a: Interval, b: Interval) -> Interval:
    """The intersection; raises :class:`IntervalError` where it is empty."""
    lo = np.maximum(a.lo, b.lo)
    hi = np.minimum(a.hi, b.hi)
    if bool(np.any(lo > hi)):
        raise IntervalError("empty intersection")
    return Interval(lo, hi)


def stack(items: list[Interval], axis: int = 0) -> Interval:
    """Stack interval arrays along a new ``axis`` (as ``numpy.stack``)."""
    return Interval(
        np.stack([i.lo for i in items], axis=axis), np.stack([i.hi for i in items], axis=axis)
    )


def concatenate(items: list[Interval], axis: int = 0) -> Interval:
    """Join interval arrays along an existing ``axis`` (as ``numpy.concatenate``)."""
    return Interval(
        np.concatenate([i.lo for i in items], axis=axis),
        np.concatenate([i.hi for i in items], axis=axis),
    )


# -- products -------------------------------------------------------------------


def _point_product_bound(a_abs: FloatArray, b_abs: FloatArray, k: int) -> FloatArray:
    """Upper bound of the rounding error of ``fl(a @ b)`` given ``|a|``, ``|b|``."""
    bound: FloatArray = _up(np.matmul(a_abs, b_abs) * (_gamma(k) * (1.0 + 4 * _U)) + k * _ETA)
    return bound


def matmul(a: Operand, b: Operand) -> Interval:
    """Enclosure of ``a @ b`` for interval (or point) matrices/vectors.

    Midpoint-radius product: for ``A = <mA, rA>`` and ``B = <mB, rB>``,
    ``A B`` lies in ``<mA mB, |mA| rB + rA (|mB| + rB)>``; the floating-point
    error of every product is bounded by Rump's ``gamma_k`` bound.
    """
    a_is_point = not isinstance(a, Interval)
    b_is_point = not isinstance(b, Interval)
    if a_is_point:
        ma = np.asarray(a, dtype=np.float64)
        ra = None
    else:
        ma, ra = a.mid_rad()  # type: ignore[union-attr]
    if b_is_point:
        mb = np.asarray(b, dtype=np.float64)
        rb = None
    else:
        mb, rb = b.mid_rad()  # type: ignore[union-attr]
    k = ma.shape[-1]
    if mb.shape[0 if mb.ndim == 1 else -2] != k:
        raise ValueError(f"matmul: shapes {ma.shape} and {mb.shape} do not match")
    c = np.matmul(ma, mb)
    abs_ma = np.abs(ma)
    abs_mb = np.abs(mb)
    g1 = 1.0 + _gamma(k) + 4 * _U
    rad = _point_product_bound(abs_ma, abs_mb, k)
    if rb is not None:
        rad = rad + np.matmul(abs_ma, rb) * g1
    if ra is not None:
        w = abs_mb if rb is None else _up(abs_mb + rb)
        rad = rad + np.matmul(ra, w) * g1
    # the two additions above are rounded: one more relative bound
    rad = _up(rad * (1.0 + 4 * _U) + k * _ETA)
    return Interval(_down(c - rad), _up(c + rad))


def dot(a: Operand, b: Operand) -> Interval:
    """Enclosure of the dot product along the last axis of ``a`` and ``b``."""
    ia, ib = as_interval(a), as_interval(b)
    return (ia * ib).sum(axis=-1)


def norm_inf_upper(x: Interval) -> float:
    """Upper bound of ``max_i |x_i|`` over the interval vector (or matrix row sums)."""
    if x.lo.ndim == 1:
        return float(np.max(x.mag()))
    k = x.shape[1]
    rows = x.mag().sum(axis=1)
    return float(np.max(_up(rows * (1.0 + _gamma(k)) + k * _ETA)))


def weighted_norm_upper(x: Interval, beta: float) -> tuple[np.ndarray, float]:
    """Weights u > 0 and an upper bound of the weighted norm ``max_i (|x| u)_i / u_i`` of the
    interval matrix ``x`` (n, n), whose :func:`norm_inf_upper` is ``beta``.  u = |x| 1 +
    1e-3 beta + 2^-1022: one power step towards the Perron vector of |x|, so that the bound is
    close to the spectral radius of |x| (often half its infinity norm).  Any u > 0 gives a
    valid norm: only the bound is rigorous."""
    mag = x.mag()
    k = mag.shape[1]
    if not beta < np.inf:  # an infinite or NaN entry: no bound
        return np.ones(mag.shape[0]), float(np.inf)
    u = mag.sum(axis=1) + (1e-3 * beta + 2.0**-1022)
    with np.errstate(over="ignore", invalid="ignore"):
        bound = float(np.max(_up(_up(mag @ u * (1.0 + _gamma(k)) + k * _ETA) / u)))
    return u, bound if bound == bound else float(np.inf)  # (NaN: an overflow to inf / inf)


def norm2_upper(x: Interval) -> float:
    """Upper bound of the Euclidean norm of an interval vector."""
    s = Interval(np.zeros_like(x.lo), x.mag()).sqr().sum()
    return float(_up(np.sqrt(s.hi)))


def sqrt(x: Interval) -> Interval:
    """Enclosure of the square root (see :meth:`Interval.sqrt`)."""
    return x.sqrt()


def sqr(x: Interval) -> Interval:
    """Enclosure of the square (see :meth:`Interval.sqr`)."""
    return x.sqr()


# -- exp ------------------------------------------------------------------------

_INV_FACTORIALS: list[Interval] = []


def _inverse_factorials() -> list[Interval]:
    """Enclosures of 1/k! for k = 0..18, by rounded-outward division."""
    if not _INV_FACTORIALS:
        c = Interval(1.0)
        _INV_FACTORIALS.append(c)
        for k in range(1, _EXP_DEGREE + 1):
            c = c / float(k)
            _INV_FACTORIALS.append(c)
    return _INV_FACTORIALS


def _exp_point(x: FloatArray) -> Interval:
    """Enclosure of ``exp(x)`` for float arrays ``x`` (each element exact)."""
    if not np.all(np.isfinite(x)):
        raise IntervalError("exp of a non-finite value")
    amax = float(np.max(np.abs(x))) if x.size else 0.0
    if amax > 700.0:
        raise IntervalError("exp argument out of range (|x| > 700)")
    k = 0 if amax <= 0.5 else math.ceil(math.log2(amax / 0.5))
    r = x * (2.0**-k)  # exact: scaling by a power of two
    coeffs = _inverse_factorials()
    rr = as_interval(r)
    p = coeffs[_EXP_DEGREE]
    for j in range(_EXP_DEGREE - 1, -1, -1):
        p = p * rr + coeffs[j]
    p = p + Interval(-_EXP_REMAINDER, _EXP_REMAINDER)
    for _ in range(k):
        p = p.sqr()
    # exp is positive
    return Interval(np.maximum(p.lo, 0.0), p.hi)


def exp(x: Operand) -> Interval:
    """Rigorous enclosure of ``exp`` over an interval (exp is increasing)."""
    ix = as_interval(x)
    if ix.lo is ix.hi or np.array_equal(ix.lo, ix.hi):
        return _exp_point(ix.lo)
    both = _exp_point(np.stack([ix.lo, ix.hi]))
    return Interval(both.lo[0], both.hi[1])


def exp_scalar(x: float) -> tuple[float, float]:
    """Enclosure ``(lo, hi)`` of ``exp(x)`` for one float, in plain Python floats.

    Same method as :func:`exp` (argument halving, degree-18 Taylor polynomial
    with Lagrange remainder, repeated squaring), with ``math.nextafter`` after
    each operation; about 20 times faster than the array version for scalars.
    """
    if not math.isfinite(x) or abs(x) > 700.0:
        raise IntervalError(f"exp argument {x!r} out of range")
    ax = abs(x)
    k = 0 if ax <= 0.5 else math.ceil(math.log2(ax / 0.5))
    r = math.ldexp(x, -k)
    nd, nu = math.nextafter, math.inf
    coeffs = _inverse_factorials()
    plo = float(coeffs[_EXP_DEGREE].lo)
    phi = float(coeffs[_EXP_DEGREE].hi)
    for j in range(_EXP_DEGREE - 1, -1, -1):
        a, b = plo * r, phi * r
        lo, hi = (a, b) if a <= b else (b, a)
        plo = nd(nd(lo, -nu) + float(coeffs[j].lo), -nu)
        phi = nd(nd(hi, nu) + float(coeffs[j].hi), nu)
    plo = nd(plo - _EXP_REMAINDER, -nu)
    phi = nd(phi + _EXP_REMAINDER, nu)
    for _ in range(k):
        plo = nd(plo * plo, -nu) if plo > 0 else 0.0
        phi = nd(phi * phi, nu)
    return max(plo, 0.0), phi


def cross(a: Operand, b: Operand) -> Interval:
    """Enclosure of the cross product along the last axis (length 3)."""
    ia, ib = as_interval(a), as_interval(b)
    a1, a2, a3 = ia[..., 0], ia[..., 1], ia[..., 2]
    b1, b2, b3 = ib[..., 0], ib[..., 1], ib[..., 2]
    return stack([a2 * b3 - a3 * b2, a3 * b1 - a1 * b3, a1 * b2 - a2 * b1], axis=-1)


def skew(q: Interval) -> Interval:
    """The skew matrices ``[q]_x`` (..., 3, 3) with ``[q]_x v = q x v`` (exact)."""
    lo = np.zeros(q.shape + (3,))
    hi = np.zeros(q.shape + (3,))
    for (r, c, k, sign) in ((0, 1, 2, -1), (0, 2, 1, 1), (1, 0, 2, 1), (1, 2, 0, -1), (2, 0, 1, -1), (2, 1, 0, 1)):
        if sign > 0:
            lo[..., r, c], hi[..., r, c] = q.lo[..., k], q.hi[..., k]
        else:
            lo[..., r, c], hi[..., r, c] = -q.hi[..., k], -q.lo[..., k]
    return Interval(lo, hi)


def format_enclosure(lo: float, hi: float, decimals: int = 12) -> str:
    """``[lo, hi]`` printed with ``decimals`` decimals, rounded outward (the lower end
    down, the upper end up, from the floats' exact decimal values): the printed
    interval contains the enclosure, so a certified time range stays certified."""
    from decimal import ROUND_CEILING, ROUND_FLOOR, Decimal

    q = Decimal(1).scaleb(-decimals)
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return f"[{lo}, {hi}]"
    a = Decimal(lo).quantize(q, rounding=ROUND_FLOOR)
    b = Decimal(hi).quantize(q, rounding=ROUND_CEILING)
    return f"[{a:f}, {b:f}]"


def format_time(t: float, digits: int = 12) -> str:
    """``t`` (s) with ``digits`` significant digits for messages (``%.12g``), except that a
    subnormal value (the outward-rounded neighbour of 0, ``-5e-324``) and ``-0.0`` print as
    ``0``: the text is for reading, the certified floats themselves are unchanged."""
    if t == 0.0 or (math.isfinite(t) and abs(t) < sys.float_info.min):
        return "0"
    return f"{t:.{digits}g}"
