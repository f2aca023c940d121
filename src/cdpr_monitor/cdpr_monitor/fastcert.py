"""Compiled (numba) kernel of :func:`cdpr_monitor.certify.certify_configuration`
for configurations of 1 to 6 cables: the same certificate, 20-100 times faster.

It is the ``backend="compiled"`` of :func:`~cdpr_monitor.certify.certify_configuration`;
:func:`certify_configuration_fast` takes the same arguments and gives the same
:class:`~cdpr_monitor.verdict.Verdict` (statuses, violated / straddling cables,
boxes, tensions, margins, the float approximate solution ``z``), the same failure
codes and reasons (both statics methods, ``"gauss"`` and ``"krawczyk"``): the
kernel returns :class:`~cdpr_monitor.verdict.Failure` values, the texts come from
the one table of :mod:`cdpr_monitor.verdict`.  Fewer than 6 cables (II-E): the
combined system of 12 + n unknowns (pose and lambda) through the same kernel and the
same steps (Newton with the chord start, Krawczyk with the mean-value form in time,
naive / centered / first-order margins; lambda from the box, no separate statics).
More than 6: OVERCONSTRAINED, never certified.  This module does not import
:mod:`cdpr_monitor.certify` (which imports it on the compiled backend's first use).

Kernel layout
-------------
One kernel, :func:`_kernel`, written once over the system size nz = :func:`_system_size`
(n): 12 unknowns (the pose) for 6 taut cables, 12 + n (pose and lambda) for fewer.  Every
step is the same code for both; what depends on the system sits in a few functions that
branch on it: the system's residual and Jacobian (``_system_residual_float_into``,
``_system_jacobian_float_into``, ``_system_residual_interval``,
``_system_jacobian_interval``: the geometric rows, plus the statics rows for n < 6), the
contraction ``I - Y J`` (:func:`_system_contraction`: the structured 12 x 12 product or the
general one), the first Krawczyk radius (:func:`_first_radius` or
:func:`_first_radius_combined`) and the statics (6 cables: :func:`_solve_tensions` over the
box and its mean-value form in time; fewer: lambda read off the box).  :func:`_kernel` inlines
that one body, :func:`_certify`, twice: once with nz the constant 12, once with 12 + n.  The
model reaches every step as one named tuple of arrays, :class:`KernelModel` (views of the
packed model, :func:`_unpack_model`; the functions bind the fields they use once, at their
top), except the two primitives :func:`_attach` and :func:`_distances`, which take the affine
coefficients and exit points as :func:`_mm` takes its operands.  NEAR_TAUT is decided in the kernel for every size, by
:func:`_near_taut` (the rule of ``verdict.near_taut_margins``, which the reference applies;
tested equal), and :func:`certify_configuration_fast` is the one Python front end.

What the kernel does (one compiled call, no Python in between), step by step as
in :mod:`cdpr_monitor.certify`:

1. the winch length enclosure over ``[s_lo, s_hi]`` (port of
   :func:`cdpr_monitor.winch.length_enclosure`: monotone hull of the two end
   enclosures where the velocity sign is certified, else the interval formula),
   with the exponential enclosed as in :func:`cdpr_monitor.interval.exp_scalar`
   (argument halving, degree-18 Taylor polynomial in interval arithmetic, the
   Lagrange remainder, repeated squaring); a segment with measurement bounds (its packed
   array continues with :func:`bounds_layout`) is enclosed over the whole parameter box
   (:func:`_winch_enclosure`, :func:`_acceleration_into`), an exact one as before;
2. float Newton on the 12 geometric equations (same stopping rules as
   ``certify._newton``; a 12x12 LU with partial pivoting replaces LAPACK, and
   Gauss-Jordan replaces ``np.linalg.inv`` for the preconditioners);
3. over an interval of time, the Krawczyk test around the moving centre
   ``z + v (s - s_m)`` (``certify.krawczyk_moving``, :func:`_moving_residual`,
   :func:`_krawczyk_moving`): v = -Y dF/ds (floats), ``d = Y F(z, s_m) + (Y (J(path) v
   + dF/ds)) [s - s_m]`` with dF/ds = -2 rho_k V_k on the taut rows, the box E of the
   deviation from the centre, K = -d + C E with C over the hull path + E, the same
   epsilon-inflation, no extra contraction; at a single time the Krawczyk test around z
   (``certify.krawczyk``): d = Y F, the first radius from the predicted coupling
   (``certify._first_radius``), the same epsilon-inflation (up to 4 boxes, inflating the
   Krawczyk image) and the one extra contraction step, with J over the hull of its box
   and z;
4. the naive slack margins, and the refined margins when a naive one reaches 0
   (``certify._refined_margins``): for an interval, a Krawczyk box at the point
   time s_m inside the box over T, with that box's contraction
   (``certify.krawczyk_inside``), gives g(s_m) by centered distances; the first-order form
   g(s_m) + g'(T) ds (x' from the implicit function theorem over the box of T)
   is intersected with the second-order form g(s_m) + g'(s_m) ds + g''(T) [0, ds^2/2]
   (x'' from J(X_T) x'' = q, V' from the winch acceleration enclosure), and, for a
   margin still undecided, the second order split along the winches' common time
   constant (V' = K eps(s), :func:`_split_second_order`, ``certify._split_second_order``),
   taken where it proves the margin positive; at a single time, the centered form with
   the box of T;
5. the statics by preconditioned interval Gauss elimination (paper II-D;
   ``method="gauss"``) or the linear Krawczyk operator (``"krawczyk"``) over the box;
   when a lower bound is <= 0, intersected with the mean-value form in time
   (``certify._tensions_in_time``, :func:`_tensions_in_time`): lambda(s_m) on the
   point-time Krawczyk box plus lambda'(T) ds, H(X_T) lambda' = w' - H' lambda by
   Gauss elimination; the tensions ``lambda * (|A_j B_j(X)| n rho_j)``;
6. the NEAR_TAUT decision (:func:`_near_taut`, ``verdict.near_taut_margins``'s rule): statics
   FEASIBLE, no margin certified negative, every undecided margin inside
   ``[-near_taut, near_taut]``.

Rounding (identical rigour to :mod:`cdpr_monitor.interval`)
----------------------------------------------------------
* every ``+ - * /`` and ``sqrt`` of an interval bound is followed by a move of one
  ulp outward (:func:`_upp` / :func:`_downp`: an exact bit-level ``nextafter``,
  checked against ``np.nextafter`` in the tests).  After a single addition or
  subtraction (:func:`_up` / :func:`_down`) a zero result is kept as it is: with
  gradual underflow ``fl(a + b) = 0`` iff ``a + b = 0`` exactly.  Exact zeros
  (the zero entries of the Jacobian, point intervals' radii, a zero gravity
  component times the mass) thus stay exact, instead of becoming +-2**-1074
  bounds whose subnormal arithmetic is ~100 times slower;
* matrix products use the midpoint-radius form with Rump's ``gamma_k`` bound,
  the very formulas of :func:`cdpr_monitor.interval.matmul` (valid for any
  summation order and with or without FMA), except that the underflow term
  ``k * 2**-1074`` is replaced by the larger normal number ``2**-1022``.  The hot
  products (``I - Y J``, ``C w``, ``A C``, :func:`_mm` with several columns)
  run the loop over independent rows or columns innermost, so that the vector units
  take four entries at once; each entry's sum keeps its order (no reassociation), so
  the floats are those of the scalar loops (``test/lib/test_fastcert_products.py``);
* sums of a few interval terms are accumulated term by term with outward
  rounding (rigorous; the reference uses a ``gamma_k`` bound instead);
* the exponential's argument is halved until ``|r| <= 1/2`` by a loop (exact),
  not by ``ceil(log2(...))``, so the Taylor remainder bound always applies;
* a NaN bound never proves a sign (it counts as straddling 0);
* numba compiles without ``fastmath``: no reassociation, no reciprocal
  approximations, no FMA contraction flags.  IEEE round-to-nearest is assumed,
  as in the numpy reference.

Boxes, tensions and margins agree with the reference to within a few ulps
(the tests require intersection and at most a factor 10 in width; in practice
the widths are equal); ``z`` agrees to ~1e-12 (another LU).

Cost (CoGiRo paper case): ~32 us per call against ~4.5 ms for the reference, 1.14 calls
per 1 ms segment on the 20 s circle.  Scratch arrays live on the stack (``carray`` of an
``alloca``, :func:`_sf`) and the packed model's views are borrowed (:func:`_borrow`): no heap
allocation or atomic reference count for them (a quarter of the kernel's time before).  The
compiled code is cached (``cache=True``) in ``__pycache__`` beside this file (for
the colcon symlink install that is ``src/cdpr_monitor/cdpr_monitor/__pycache__``,
git-ignored), or, where that folder is not writable, in numba's per-user cache
(``NUMBA_CACHE_DIR`` chooses another).  The first call in a fresh checkout
compiles (about 30 s of CPU); later processes load the cache in about 0.6 s.  The
segment's floats reach the kernel as :attr:`WinchSegment.packed`, computed once per
segment (segments are immutable: do not modify their arrays in place), the model's
as :attr:`Data.model_pack <cdpr_monitor.workspace.Data>` (:func:`pack_model`, once
per workspace); both layouts, and those of the kernel's outputs, are named in the
"packed layouts" section below.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any, NamedTuple, Protocol

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic
from numba.np.numpy_support import carray

from .interval import Interval, _inverse_factorials
from .model import Model
from .settings import TRACKER, TRACKER_INTERNAL
from .verdict import (
    Failure,
    Status,
    Verdict,
    failure_reason,
    near_taut_reason,
    overconstrained_verdict,
    signs_reason,
    uncertain_verdict,
)
from .winch import WinchSegment

__all__ = ["OutLayout", "certify_configuration_fast", "model_layout", "out_layout", "pack_model", "warm_up"]

_U = 2.0**-53
_ETA = 2.0**-1074
_TINY_NORMAL = 2.0**-1022  # >= k * _ETA for every k <= 2**52
_INF = np.inf
_EXP_DEGREE = 18
_EXP_REMAINDER = 3e-23
_NEWTON_MAX = 12

# 1/k!, k = 0..18, as intervals (the reference's own enclosures)
_IFACT_LO = np.array([float(c.lo) for c in _inverse_factorials()])
_IFACT_HI = np.array([float(c.hi) for c in _inverse_factorials()])
_PI = np.array([0, 0, 0, 1, 1, 2], dtype=np.int64)
_PJ = np.array([1, 2, 3, 2, 3, 3], dtype=np.int64)
# rows of the geometric Jacobian that can be non-zero in the columns of point p, in
# increasing order: the three rigidity rows of pairs holding p, the six cable rows
_COL_ROWS = np.array(
    [[r for r in range(6) if p in (_PI[r], _PJ[r])] + list(range(6, 12)) for p in range(4)], dtype=np.int64
)

# ---------------------------------------------------------------- packed layouts
# The kernels' inputs and outputs are flat arrays, laid out here once for the kernels and
# the Python front end (numba freezes a global's value into its on-disk cache, which is
# refreshed when this file changes: hence here, not in another module).

# the kernel's failure codes: the values of verdict.Failure (checked at import, below)
_OK = 0  # Failure.NONE
_NEWTON_FAILED = 4  # Failure.NEWTON_FAILED
_SINGULAR_JACOBIAN = 5  # Failure.SINGULAR_JACOBIAN
_KRAWCZYK_FAILED = 6  # Failure.KRAWCZYK_FAILED
_ST_OK = 0  # Failure.NONE
_ST_MID_SINGULAR = 8  # Failure.STATICS_SINGULAR
_ST_PIVOT = 9  # Failure.STATICS_PIVOT
_ST_NOT_CONTRACTING = 10  # Failure.STATICS_NOT_CONTRACTING
_ST_EMPTY = 11  # Failure.STATICS_EMPTY

# the kernel's int64 codes (size C_FLAGS + m): indices
C_FAILURE = 0  # _OK or the failure of the pose test (nothing certified)
C_GEOMETRIC = 1  # Status of the slack margins
C_STATIC = 2  # Status of the tensions
C_STATUS = 3  # Status of the verdict
C_STATICS = 4  # 6 cables: _ST_OK or the statics' failure
C_PIVOT = 5  # 6 cables: the pivot of _ST_PIVOT
C_REFINED = 6  # 1 if the refined slack margins were used
C_Y_WRITTEN = 7  # 1 if the new preconditioner was written to ynext
C_CHORD = 8  # 1 if the chord iterations from the previous preconditioner converged
C_FLAGS = 9  # from here, per cable: 1 violated, 2 straddling, else 0


def out_layout(nz: int, m: int) -> tuple[int, int, int, int, int, int, int, int, int]:
    """Offsets in the kernel's float64 output, nz unknowns (12, or 12 + n for n < 6
    cables) and m cables: z from 0 (nz), then ``(box lo, box hi`` (nz each)``,
    margins lo, margins hi, tensions lo, tensions hi`` (m each, by cable)``, the
    statics' contraction bound, Verdict.room, size)``."""
    box_lo = nz
    box_hi = 2 * nz
    mar_lo = 3 * nz
    mar_hi = mar_lo + m
    ten_lo = mar_hi + m
    ten_hi = ten_lo + m
    beta = ten_hi + m
    room = beta + 1
    return box_lo, box_hi, mar_lo, mar_hi, ten_lo, ten_hi, beta, room, room + 1


class OutLayout(NamedTuple):
    """:func:`out_layout` by name (the Python front end's view)."""

    box_lo: int
    box_hi: int
    margins_lo: int
    margins_hi: int
    tensions_lo: int
    tensions_hi: int
    beta: int
    room: int
    size: int


def model_layout(m: int) -> tuple[int, int, int, int, int, int, int, int, int, int, int, int, int, int]:
    """Offsets in :func:`pack_model`'s array for m cables: ``(affine lo, affine hi,
    affine mid`` ((m, 4) each, row-major)``, exit points`` ((m, 3))``, d2 lo, d2 hi,
    d2 mid`` (6 each)``, n_q lo, n_q hi`` (4 each)``, M g lo, M g hi`` (3 each)``,
    affine midpoints, affine radii`` ((m, 4) each: :func:`_mid_rad` of the affine
    intervals, what :func:`_mm` computes of them)``, size)``; the size is 23 m + 32."""
    aff_lo = 0
    aff_hi = 4 * m
    aff_mid = 8 * m
    exit_pts = 12 * m
    d2_lo = 15 * m
    d2_hi = d2_lo + 6
    d2_mid = d2_hi + 6
    com_lo = d2_mid + 6
    com_hi = com_lo + 4
    wt_lo = com_hi + 4
    wt_hi = wt_lo + 3
    aff_m = wt_hi + 3
    aff_r = aff_m + 4 * m
    size = aff_r + 4 * m
    return aff_lo, aff_hi, aff_mid, exit_pts, d2_lo, d2_hi, d2_mid, com_lo, com_hi, wt_lo, wt_hi, aff_m, aff_r, size


def segment_layout(m: int) -> tuple[int, int, int, int, int]:
    """Offsets in :attr:`WinchSegment.packed` for m cables: ``(rho0, V0, Vc``
    (m each)``, t_a, size)``."""
    return 0, m, 2 * m, 3 * m, 3 * m + 1


def bounds_layout(m: int) -> tuple[int, int, int, int, int]:
    """Offsets of the measurement bounds in the :attr:`WinchSegment.packed` of a bounded
    segment (:attr:`WinchSegment.bounded`), after :func:`segment_layout`'s:
    ``(length error (m), velocity error (m/s)`` (m each)``, t_a min, t_a max (s), size)``.
    An exact segment's array ends at ``segment_layout(m)[-1]``: its size tells them apart."""
    b = 3 * m + 1
    return b, b + m, b + 2 * m, b + 2 * m + 1, b + 2 * m + 2


class KernelModel(NamedTuple):
    """The model's constants as every kernel function takes them: one argument, the views of
    :func:`pack_model`'s array (:func:`model_layout`) by name (:func:`_unpack_model`, once per
    call).  Affine coefficients ``B_j = sum_q a_jq X_q`` (m, 4) and the exit points A_j (m, 3)
    in m; the squared distances of the four reference points (6,) in m^2; the centre of mass's
    coefficients n_q (4,); the weight M g (3,) in N (zero components exact)."""

    aff_lo: np.ndarray
    aff_hi: np.ndarray
    aff_mid: np.ndarray
    exit_pts: np.ndarray
    d2_lo: np.ndarray
    d2_hi: np.ndarray
    d2_mid: np.ndarray
    com_lo: np.ndarray
    com_hi: np.ndarray
    wt_lo: np.ndarray
    wt_hi: np.ndarray
    aff_m: np.ndarray
    aff_r: np.ndarray


_out_layout = njit(cache=True)(out_layout)
_model_layout = njit(cache=True)(model_layout)
_segment_layout = njit(cache=True)(segment_layout)
_bounds_layout = njit(cache=True)(bounds_layout)

_FEAS = int(Status.FEASIBLE)
_UNC = int(Status.UNCERTAIN)
_UNF = int(Status.UNFEASIBLE)
_NEAR = int(Status.NEAR_TAUT)


# ---------------------------------------------------------------- rounding


def _f2i_codegen(typingctx, x):
    sig = types.int64(types.float64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return sig, codegen


def _i2f_codegen(typingctx, i):
    sig = types.float64(types.int64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return sig, codegen


# bit casts float64 <-> int64 (LLVM bitcast)
_f2i: Any = intrinsic(_f2i_codegen)
_i2f: Any = intrinsic(_i2f_codegen)


# Scratch arrays on the stack.  ``carray(_sf(n), n)`` (or a shape tuple) is an
# uninitialised float64 array in the calling function's stack frame (``_szf``: zeroed;
# ``_si`` / ``_szi``: int64) without a heap allocation or a reference count (no meminfo):
# about 40 ns less than ``np.empty`` per array, ~280 arrays per certification.  Only
# for arrays that do not outlive the function that creates them (never returned or
# stored), created outside loops (an alloca in a loop body grows the frame).
def _stack_codegen(elem: Any, zero: bool) -> Any:
    def typer(typingctx: Any, n: Any) -> Any:
        sig = types.CPointer(elem)(types.intp)

        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            count = args[0]
            ptr = builder.alloca(context.get_value_type(elem), size=count)
            if zero:
                nbytes = builder.mul(count, ir.Constant(count.type, 8))
                cgutils.memset(builder, ptr, nbytes, 0)
            return ptr

        return sig, codegen

    return typer


_sf: Any = intrinsic(_stack_codegen(types.float64, False))
_szf: Any = intrinsic(_stack_codegen(types.float64, True))
_si: Any = intrinsic(_stack_codegen(types.int64, False))
_szi: Any = intrinsic(_stack_codegen(types.int64, True))


def _data_ptr_codegen(typingctx: Any, arr: Any) -> Any:
    sig = types.CPointer(arr.dtype)(arr)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        return context.make_array(signature.args[0])(context, builder, args[0]).data

    return sig, codegen


_data_ptr: Any = intrinsic(_data_ptr_codegen)


@njit(cache=True)
def _borrow(a):
    """The same memory as ``a`` (C-contiguous) without a reference to its owner: no
    atomic reference counting when it is passed around.  Only while ``a``'s owner
    lives (the kernels' views of their input and output arrays, within the call)."""
    return carray(_data_ptr(a), a.shape)


@njit(cache=True)
def _upp(x: float) -> float:
    """``nextafter(x, +inf)``, to follow a product, quotient or sqrt (NaN stays NaN,
    +inf stays +inf).  Branch-free on the bits: +1 for x >= 0 (after -0 -> +0),
    -1 for x < 0 (two's complement view of a negative float)."""
    y = x + 0.0  # -0.0 -> +0.0 (round to nearest)
    i = _f2i(y)
    r = _i2f(i + (1 if y >= 0.0 else -1))
    return x if not x < _INF else r


@njit(cache=True)
def _downp(x: float) -> float:
    """``nextafter(x, -inf)``."""
    return -_upp(-x)


@njit(cache=True)
def _up(x: float) -> float:
    """Upper bound of the exact value of ONE float addition or subtraction whose
    rounded result is x: ``nextafter(x, +inf)``, except that a zero result is exact
    (with gradual underflow fl(a + b) = 0 iff a + b = 0), which keeps exact zeros
    (and the slow subnormal arithmetic) out of the bounds."""
    i = _f2i(x)
    r = _i2f(i + ((1 if x > 0.0 else 0) - (1 if x < 0.0 else 0)))
    return x if not x < _INF else r


@njit(cache=True)
def _down(x: float) -> float:
    """Lower bound of the exact value of one float addition or subtraction."""
    return -_up(-x)


@njit(cache=True)
def nextafter_check(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Vectorised :func:`_down`, :func:`_up` (for the tests)."""
    lo = np.empty_like(x)
    hi = np.empty_like(x)
    for i in range(x.size):
        lo[i] = _downp(x[i])
        hi[i] = _upp(x[i])
    return lo, hi


@njit(cache=True)
def _gamma(k: int) -> float:
    ku = (k + 2) * _U
    return 1.01 * ku / (1.0 - ku)


@njit(cache=True)
def _mul(alo: float, ahi: float, blo: float, bhi: float) -> tuple[float, float]:
    if (alo == 0.0 and ahi == 0.0) or (blo == 0.0 and bhi == 0.0):
        return 0.0, 0.0  # exact
    p1 = alo * blo
    p2 = alo * bhi
    p3 = ahi * blo
    p4 = ahi * bhi
    return _downp(min(min(p1, p2), min(p3, p4))), _upp(max(max(p1, p2), max(p3, p4)))


@njit(cache=True)
def _div(alo: float, ahi: float, blo: float, bhi: float) -> tuple[float, float]:
    """Caller checks that [blo, bhi] excludes 0."""
    q1 = alo / blo
    q2 = alo / bhi
    q3 = ahi / blo
    q4 = ahi / bhi
    return _downp(min(min(q1, q2), min(q3, q4))), _upp(max(max(q1, q2), max(q3, q4)))


@njit(cache=True)
def _sqr(lo: float, hi: float) -> tuple[float, float]:
    if lo > 0.0:
        mig = lo
    elif hi < 0.0:
        mig = -hi
    else:
        mig = 0.0
    mag = max(abs(lo), abs(hi))
    return max(_downp(mig * mig), 0.0), _upp(mag * mag)


@njit(cache=True)
def _sqrt(lo: float, hi: float) -> tuple[float, float]:
    """Caller checks hi >= 0."""
    return max(_downp(np.sqrt(max(lo, 0.0))), 0.0), _upp(np.sqrt(hi))


# ---------------------------------------------------------------- products


@njit(cache=True)
def _mid_rad(lo, hi):
    """Interval.mid_rad: m in [lo, hi] and r with [lo, hi] in [m - r, m + r]."""
    m = 0.5 * (lo + hi)
    m = min(max(m, lo), hi)
    a = _up(m - lo)
    b = _up(hi - m)
    return m, (a if a > b else b)


@njit(cache=True)
def _mid_rad_into(lo, hi, mid, rad):
    """:func:`_mid_rad` of every entry of [lo, hi] (1-D) into mid, rad."""
    for i in range(lo.size):
        mid[i], rad[i] = _mid_rad(lo[i], hi[i])


@njit(cache=True)
def _finish(c, sab, srb, sra, bpt, apt, g0, g1):
    """Radius of one entry of interval.matmul from the float sums (same constants):
    ``sab = |mA||mB|``, ``srb = |mA| rB``, ``sra = rA (|mB| + rB)``."""
    keta = _TINY_NORMAL  # >= k * 2**-1074 for k <= 2**52, a normal number
    rad = _upp(sab * g0 + keta)
    if not bpt:
        rad = rad + srb * g1
    if not apt:
        rad = rad + sra * g1
    rad = _upp(rad * (1.0 + 4 * _U) + keta)
    return _down(c - rad), _up(c + rad)


# long: one interval product written out per operand kind (point or interval, each side), so that
# every entry's terms stay in interval.matmul's order (the same floats)
@njit(cache=True)
def _mm(alo, ahi, apt, blo, bhi, bpt, olo, ohi):
    """Enclosure of A @ B (2-D), the midpoint-radius product of interval.matmul:
    ``A B`` lies in ``<mA mB, |mA| rB + rA (|mB| + rB)>`` plus Rump's bound
    ``gamma_k |mA| |mB|`` of the rounding errors of ``fl(mA mB)`` (valid for any
    summation order, with or without FMA), with the reference's constants.

    ``apt`` / ``bpt``: the operand is a point matrix (``lo`` is ``hi``; no radius)."""
    n, k = alo.shape
    p = blo.shape[1]
    g = _gamma(k)
    g0 = g * (1.0 + 4 * _U)
    g1 = 1.0 + g + 4 * _U
    if apt:
        # point A: precompute mid / radius of B
        kp = k * p
        mr = carray(_sf(2 * kp), 2 * kp)
        for q in range(k):
            for j in range(p):
                mr[q * p + j], mr[kp + q * p + j] = _mid_rad(blo[q, j], bhi[q, j])
        if p > 1:
            # a row's p sums side by side (the loop over the columns innermost: the vector
            # units without reassociation; each entry's terms in the same order)
            acc = carray(_sf(3 * p), 3 * p)
            for i in range(n):
                for j in range(3 * p):
                    acc[j] = 0.0
                for q in range(k):
                    a = alo[i, q]
                    aa = abs(a)
                    for j in range(p):
                        b = mr[q * p + j]
                        acc[j] += a * b
                        acc[p + j] += aa * abs(b)
                        acc[2 * p + j] += aa * mr[kp + q * p + j]
                for j in range(p):
                    olo[i, j], ohi[i, j] = _finish(acc[j], acc[p + j], acc[2 * p + j], 0.0, False, True, g0, g1)
            return
        for i in range(n):
            for j in range(p):
                c = 0.0
                sab = 0.0
                srb = 0.0
                for q in range(k):
                    a = alo[i, q]
                    aa = abs(a)
                    b = mr[q * p + j]
                    c += a * b
                    sab += aa * abs(b)
                    srb += aa * mr[kp + q * p + j]
                olo[i, j], ohi[i, j] = _finish(c, sab, srb, 0.0, False, True, g0, g1)
        return
    if p == 1 and bpt:
        # interval matrix times point vector: every entry of A is used once
        for i in range(n):
            c = 0.0
            sab = 0.0
            sra = 0.0
            for q in range(k):
                a, ar = _mid_rad(alo[i, q], ahi[i, q])
                b = blo[q, 0]
                ab = abs(b)
                c += a * b
                sab += abs(a) * ab
                sra += ar * ab
            olo[i, 0], ohi[i, 0] = _finish(c, sab, 0.0, sra, True, False, g0, g1)
        return
    # interval A: one scratch allocation, flat indexing (the sums below stay in
    # registers; the scratch is only read)
    nk = n * k
    kp = k * p
    buf = carray(_sf(2 * nk + (3 * kp if not bpt else 0)), 2 * nk + (3 * kp if not bpt else 0))
    for i in range(n):
        for q in range(k):
            buf[i * k + q], buf[nk + i * k + q] = _mid_rad(alo[i, q], ahi[i, q])
    if bpt:
        acc = carray(_sf(3 * p), 3 * p)
        for i in range(n):
            # the row's p sums side by side (columns innermost; each entry's terms in order)
            for j in range(3 * p):
                acc[j] = 0.0
            for q in range(k):
                a = buf[i * k + q]
                aa = abs(a)
                ar = buf[nk + i * k + q]
                for j in range(p):
                    b = blo[q, j]
                    ab = abs(b)
                    acc[j] += a * b
                    acc[p + j] += aa * ab
                    acc[2 * p + j] += ar * ab
            for j in range(p):
                olo[i, j], ohi[i, j] = _finish(acc[j], acc[p + j], 0.0, acc[2 * p + j], True, False, g0, g1)
        return
    o_mb = 2 * nk
    o_rb = o_mb + kp
    o_wb = o_rb + kp
    for q in range(k):
        for j in range(p):
            m, r = _mid_rad(blo[q, j], bhi[q, j])
            buf[o_mb + q * p + j] = m
            buf[o_rb + q * p + j] = r
            buf[o_wb + q * p + j] = _up(abs(m) + r)
    if p > 1:
        acc = carray(_sf(4 * p), 4 * p)
        for i in range(n):
            # the row's p sums side by side (columns innermost; each entry's terms in order)
            for j in range(4 * p):
                acc[j] = 0.0
            for q in range(k):
                a = buf[i * k + q]
                aa = abs(a)
                ar = buf[nk + i * k + q]
                for j in range(p):
                    b = buf[o_mb + q * p + j]
                    acc[j] += a * b
                    acc[p + j] += aa * abs(b)
                    acc[2 * p + j] += aa * buf[o_rb + q * p + j]
                    acc[3 * p + j] += ar * buf[o_wb + q * p + j]
            for j in range(p):
                olo[i, j], ohi[i, j] = _finish(acc[j], acc[p + j], acc[2 * p + j], acc[3 * p + j], False, False, g0, g1)
        return
    for i in range(n):
        for j in range(p):
            c = 0.0
            sab = 0.0
            srb = 0.0
            sra = 0.0
            for q in range(k):
                a = buf[i * k + q]
                aa = abs(a)
                b = buf[o_mb + q * p + j]
                c += a * b
                sab += aa * abs(b)
                srb += aa * buf[o_rb + q * p + j]
                sra += buf[nk + i * k + q] * buf[o_wb + q * p + j]
            olo[i, j], ohi[i, j] = _finish(c, sab, srb, sra, False, False, g0, g1)


# ---------------------------------------------------------------- float linear algebra


@njit(cache=True)
def _lu_into(a, piv):
    """In-place LU with partial pivoting, pivots into piv; False on an exact zero (or
    non-finite) pivot, as LAPACK's getrf reports singularity."""
    n = a.shape[0]
    for k in range(n):
        p = k
        best = abs(a[k, k])
        for i in range(k + 1, n):
            v = abs(a[i, k])
            if v > best:
                best = v
                p = i
        piv[k] = p
        if not (best > 0.0 and best < _INF):
            return False
        if p != k:
            for j in range(n):
                t = a[k, j]
                a[k, j] = a[p, j]
                a[p, j] = t
        inv = 1.0 / a[k, k]
        for i in range(k + 1, n):
            f = a[i, k] * inv
            a[i, k] = f
            if f != 0.0:
                for j in range(k + 1, n):
                    a[i, j] -= f * a[k, j]
    return True


@njit(cache=True)
def _lu_solve_into(lu, piv, x):
    """Solve in place: x <- A^-1 x for the LU factors of :func:`_lu`."""
    n = lu.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            t = x[k]
            x[k] = x[p]
            x[p] = t
    for i in range(n):
        s = x[i]
        for j in range(i):
            s -= lu[i, j] * x[j]
        x[i] = s
    for i in range(n - 1, -1, -1):
        s = x[i]
        for j in range(i + 1, n):
            s -= lu[i, j] * x[j]
        x[i] = s / lu[i, i]


@njit(cache=True)
def _inverse_into(w, inv):
    """Float inverse of w (destroyed) by Gauss-Jordan with partial pivoting into inv
    (an approximation: only a preconditioner); False on an exact zero or non-finite
    pivot / result.  Step k reads w in the columns k .. n - 1 only: the columns before k
    are not updated (nothing reads them again; inv gets the same floats)."""
    n = w.shape[0]
    for i in range(n):
        for j in range(n):
            inv[i, j] = 0.0
        inv[i, i] = 1.0
    for k in range(n):
        p = k
        best = abs(w[k, k])
        for i in range(k + 1, n):
            v = abs(w[i, k])
            if v > best:
                best = v
                p = i
        if not (best > 0.0 and best < _INF):
            return False
        if p != k:
            for j in range(k, n):
                t = w[k, j]
                w[k, j] = w[p, j]
                w[p, j] = t
            for j in range(n):
                t = inv[k, j]
                inv[k, j] = inv[p, j]
                inv[p, j] = t
        d = 1.0 / w[k, k]
        for j in range(k + 1, n):
            w[k, j] *= d
        for j in range(n):
            inv[k, j] *= d
        for i in range(n):
            if i == k:
                continue
            f = w[i, k]
            if f != 0.0:
                for j in range(k + 1, n):
                    w[i, j] -= f * w[k, j]
                for j in range(n):
                    inv[i, j] -= f * inv[k, j]
    for i in range(n):
        for j in range(n):
            if not np.isfinite(inv[i, j]):
                return False
    return True


# ---------------------------------------------------------------- winch


@njit(cache=True)
def _exp_enclosure(x: float) -> tuple[float, float]:
    """Enclosure of exp(x), |x| <= 700 (the method of interval.exp_scalar)."""
    if not abs(x) <= 700.0:
        return 0.0, _INF
    r = x
    k = 0
    while abs(r) > 0.5:  # exact halvings until |r| <= 1/2 (the remainder bound's domain)
        r *= 0.5
        k += 1
    plo = _IFACT_LO[_EXP_DEGREE]
    phi = _IFACT_HI[_EXP_DEGREE]
    for j in range(_EXP_DEGREE - 1, -1, -1):
        a = plo * r
        b = phi * r
        lo = min(a, b)
        hi = max(a, b)
        plo = _down(_downp(lo) + _IFACT_LO[j])
        phi = _up(_upp(hi) + _IFACT_HI[j])
    plo = _down(plo - _EXP_REMAINDER)
    phi = _up(phi + _EXP_REMAINDER)
    for _ in range(k):
        plo = _downp(plo * plo) if plo > 0 else 0.0
        phi = _upp(phi * phi)
    return max(plo, 0.0), phi


@njit(cache=True)
def _decay(s: float, t_a: float) -> tuple[float, float, float, float]:
    """Enclosures of e = exp(-s/t_a) and psi(s) = s - t_a (1 - e) (winch._decay_enclosure)."""
    if s == 0.0:
        return 1.0, 1.0, 0.0, 0.0
    u = s / t_a
    u_lo = _downp(u)
    u_hi = _upp(u)
    e_lo = _exp_enclosure(-u_hi)[0]
    e_hi = _exp_enclosure(-u_lo)[1]
    a_lo = _down(s - t_a)
    a_hi = _up(s - t_a)
    p_lo = _down(a_lo + _downp(t_a * e_lo))
    p_hi = _up(a_hi + _upp(t_a * e_hi))
    return e_lo, e_hi, max(p_lo, 0.0), p_hi


@njit(cache=True)
def _point_enclosures(rho0, v0, vc, s, e_lo, e_hi, p_lo, p_hi, rlo, rhi, vlo, vhi):
    """rho(s) and V(s) from the decay enclosures at s (winch._point_enclosures)."""
    for i in range(rho0.size):
        dlo = _down(vc[i] - v0[i])
        dhi = _up(vc[i] - v0[i])
        vs = v0[i] * s
        alo = _down(rho0[i] + _downp(vs))
        ahi = _up(rho0[i] + _upp(vs))
        blo, bhi = _mul(dlo, dhi, p_lo, p_hi)
        rlo[i] = _down(alo + blo)
        rhi[i] = _up(ahi + bhi)
        clo, chi = _mul(dlo, dhi, e_lo, e_hi)
        vlo[i] = _down(vc[i] - chi)
        vhi[i] = _up(vc[i] - clo)


@njit(cache=True)
def _length_enclosure(rho0, v0, vc, t_a, s_lo, s_hi, rlo, rhi, vlo, vhi):
    """rho([s_lo, s_hi]) into rlo, rhi and V([s_lo, s_hi]) into vlo, vhi (winch.py)."""
    m = rho0.size
    e1_lo, e1_hi, p1_lo, p1_hi = _decay(s_lo, t_a)
    _point_enclosures(rho0, v0, vc, s_lo, e1_lo, e1_hi, p1_lo, p1_hi, rlo, rhi, vlo, vhi)
    if s_hi == s_lo:
        return
    r2lo = carray(_sf(m), m)
    r2hi = carray(_sf(m), m)
    v2lo = carray(_sf(m), m)
    v2hi = carray(_sf(m), m)
    e2_lo, e2_hi, p2_lo, p2_hi = _decay(s_hi, t_a)
    _point_enclosures(rho0, v0, vc, s_hi, e2_lo, e2_hi, p2_lo, p2_hi, r2lo, r2hi, v2lo, v2hi)
    p_lo = p1_lo
    p_hi = p2_hi
    for i in range(m):
        mono = (vlo[i] > 0 and v2lo[i] > 0) or (vhi[i] < 0 and v2hi[i] < 0)
        if mono:
            rlo[i] = min(rlo[i], r2lo[i])
            rhi[i] = max(rhi[i], r2hi[i])
        else:
            dlo = _down(vc[i] - v0[i])
            dhi = _up(vc[i] - v0[i])
            slo, shi = _mul(v0[i], v0[i], s_lo, s_hi)
            alo = _down(rho0[i] + slo)
            ahi = _up(rho0[i] + shi)
            blo, bhi = _mul(dlo, dhi, p_lo, p_hi)
            rlo[i] = _down(alo + blo)
            rhi[i] = _up(ahi + bhi)
        vlo[i] = min(vlo[i], v2lo[i])
        vhi[i] = max(vhi[i], v2hi[i])


# A bounded segment (winch.py, "measurement bounds"): rho0 in R0, V0 in W0, t_a in
# [t_lo, t_hi], Vc exact; rho(s) = rho0 + Vc s + (V0 - Vc) phi(s, t_a), phi = s - psi in
# [0, s] increasing in s and t_a; exp(-s/t_a) increasing in t_a, decreasing in s.


@njit(cache=True)
def _bounded_decay(s, t_lo, t_hi):
    """Enclosures of e = exp(-s/t_a) and phi(s, t_a) = s - psi(s) for every t_a in
    [t_lo, t_hi] (both increasing in t_a): (e_lo, e_hi, phi_lo, phi_hi)."""
    if s == 0.0:
        return 1.0, 1.0, 0.0, 0.0
    a_lo, _a_hi, _ap_lo, ap_hi = _decay(s, t_lo)
    _b_lo, b_hi, bp_lo, _bp_hi = _decay(s, t_hi)
    return a_lo, b_hi, max(_down(s - ap_hi), 0.0), min(_up(s - bp_lo), s)


@njit(cache=True)
def _bounded_parameters(spk, m, i):
    """(R0 lo, R0 hi, D lo, D hi) of cable i: the true rho0 (m) and V0 - Vc (m/s),
    rounded outward (an error of 0 keeps the value exact)."""
    o_r, o_v, o_c, _o_t, _size = _segment_layout(m)
    o_le, o_ve, _o_tl, _o_th, _bsize = _bounds_layout(m)
    r = spk[o_r + i]
    e = spk[o_le + i]
    r_lo = r if e == 0.0 else _down(r - e)
    r_hi = r if e == 0.0 else _up(r + e)
    v = spk[o_v + i]
    w = spk[o_ve + i]
    w_lo = v if w == 0.0 else _down(v - w)
    w_hi = v if w == 0.0 else _up(v + w)
    c = spk[o_c + i]
    return r_lo, r_hi, _down(w_lo - c), _up(w_hi - c)


@njit(cache=True)
def _bounded_point(spk, m, s, e_lo, e_hi, f_lo, f_hi, rlo, rhi, vlo, vhi):
    """rho(s) = R0 + Vc s + D phi and V(s) = Vc + D e over the bounds (winch._bounded_point_enclosures)."""
    o_c = _segment_layout(m)[2]
    for i in range(m):
        r_lo, r_hi, d_lo, d_hi = _bounded_parameters(spk, m, i)
        c = spk[o_c + i]
        cs = c * s
        alo = _down(r_lo + _downp(cs))
        ahi = _up(r_hi + _upp(cs))
        blo, bhi = _mul(d_lo, d_hi, f_lo, f_hi)
        rlo[i] = _down(alo + blo)
        rhi[i] = _up(ahi + bhi)
        clo, chi = _mul(d_lo, d_hi, e_lo, e_hi)
        vlo[i] = _down(c + clo)
        vhi[i] = _up(c + chi)


@njit(cache=True)
def _bounded_length_enclosure(spk, m, s_lo, s_hi, rlo, rhi, vlo, vhi):
    """:func:`_length_enclosure` of a bounded segment (winch._bounded_length_enclosure):
    the monotone hull of the end enclosures where V's sign is certified over the bounds,
    else R0 + Vc [s_lo, s_hi] + D phi([s_lo, s_hi] x [t_lo, t_hi])."""
    o_tl = _bounds_layout(m)[2]
    t_lo = spk[o_tl]
    t_hi = spk[o_tl + 1]
    e1_lo, e1_hi, f1_lo, f1_hi = _bounded_decay(s_lo, t_lo, t_hi)
    _bounded_point(spk, m, s_lo, e1_lo, e1_hi, f1_lo, f1_hi, rlo, rhi, vlo, vhi)
    if s_hi == s_lo:
        return
    r2lo = carray(_sf(m), m)
    r2hi = carray(_sf(m), m)
    v2lo = carray(_sf(m), m)
    v2hi = carray(_sf(m), m)
    e2_lo, e2_hi, f2_lo, f2_hi = _bounded_decay(s_hi, t_lo, t_hi)
    _bounded_point(spk, m, s_hi, e2_lo, e2_hi, f2_lo, f2_hi, r2lo, r2hi, v2lo, v2hi)
    o_c = _segment_layout(m)[2]
    for i in range(m):
        mono = (vlo[i] > 0 and v2lo[i] > 0) or (vhi[i] < 0 and v2hi[i] < 0)
        if mono:
            rlo[i] = min(rlo[i], r2lo[i])
            rhi[i] = max(rhi[i], r2hi[i])
        else:
            r_lo, r_hi, d_lo, d_hi = _bounded_parameters(spk, m, i)
            c = spk[o_c + i]
            slo, shi = _mul(c, c, s_lo, s_hi)
            alo = _down(r_lo + slo)
            ahi = _up(r_hi + shi)
            blo, bhi = _mul(d_lo, d_hi, f1_lo, f2_hi)
            rlo[i] = _down(alo + blo)
            rhi[i] = _up(ahi + bhi)
        vlo[i] = min(vlo[i], v2lo[i])
        vhi[i] = max(vhi[i], v2hi[i])


@njit(cache=True)
def _winch_enclosure(spk, m, s_lo, s_hi, rlo, rhi, vlo, vhi):
    """rho([s_lo, s_hi]) into rlo, rhi and V([s_lo, s_hi]) into vlo, vhi, exact or
    bounded segment (the packed array's size tells them apart)."""
    if spk.size > _segment_layout(m)[4]:
        _bounded_length_enclosure(spk, m, s_lo, s_hi, rlo, rhi, vlo, vhi)
    else:
        rho0, v0, vc, t_a = _unpack_segment(spk, m)
        _length_enclosure(rho0, v0, vc, t_a, s_lo, s_hi, rlo, rhi, vlo, vhi)


@njit(cache=True)
def _acceleration_factors(spk, m, s_lo, s_hi, klo, khi):
    """winch.acceleration_factors: V'(s) = K eps(s) with K = Vc - V0 into klo, khi (m,) (over
    the bounds: -D) and the enclosure of the common factor eps(s) = exp(-s/t_a) / t_a over
    [s_lo, s_hi] (x [t_lo, t_hi] over the bounds) returned as (lo, hi)."""
    if spk.size > _segment_layout(m)[4]:
        o_tl = _bounds_layout(m)[2]
        t_lo = spk[o_tl]
        t_hi = spk[o_tl + 1]
        for i in range(m):
            _r_lo, _r_hi, d_lo, d_hi = _bounded_parameters(spk, m, i)
            klo[i] = -d_hi
            khi[i] = -d_lo
    else:
        _rho0, v0, vc, t_a = _unpack_segment(spk, m)
        t_lo = t_a
        t_hi = t_a
        for i in range(m):
            klo[i] = _down(vc[i] - v0[i])
            khi[i] = _up(vc[i] - v0[i])
    e_hi = _decay(s_lo, t_hi)[1]
    e_lo = _decay(s_hi, t_lo)[0]
    return _downp(e_lo / t_hi), _upp(e_hi / t_lo)


@njit(cache=True)
def _acceleration_into(spk, m, s_lo, s_hi, aclo, achi):
    """V'([s_lo, s_hi]) = (Vc - V0) exp(-s/t_a) / t_a into aclo, achi (winch.acceleration_enclosure);
    over the bounds: -D times exp(-s/t_a) / t_a over [s_lo, s_hi] x [t_lo, t_hi], the product of
    :func:`_acceleration_factors`."""
    if spk.size > _segment_layout(m)[4]:
        klo = carray(_sf(m), m)
        khi = carray(_sf(m), m)
        elo, ehi = _acceleration_factors(spk, m, s_lo, s_hi, klo, khi)
        for i in range(m):
            aclo[i], achi[i] = _mul(klo[i], khi[i], elo, ehi)
        return
    _rho0, v0, vc, t_a = _unpack_segment(spk, m)
    e_hi = _decay(s_lo, t_a)[1]
    e_lo = _decay(s_hi, t_a)[0]
    for i in range(m):
        lo, hi = _mul(_down(vc[i] - v0[i]), _up(vc[i] - v0[i]), e_lo, e_hi)
        aclo[i], achi[i] = _div(lo, hi, t_a, t_a)


@njit(cache=True)
def _length_at(rho0, v0, vc, t_a, s):
    """Float rho(s) (WinchSegment.length_at)."""
    u = s / t_a
    psi = t_a * (u - (-np.expm1(-u)))
    return rho0 + v0 * s + (vc - v0) * psi


# ---------------------------------------------------------------- geometry


@njit(cache=True)
def _residual_float_into(mdl, taut, x, rho, f):
    """kinematics.geometric_residual (float) into f[:6 + n] (n = len(taut))."""
    aff_mid, exit_pts, d2_mid = mdl.aff_mid, mdl.exit_pts, mdl.d2_mid
    for r in range(6):
        i = _PI[r]
        j = _PJ[r]
        s = 0.0
        for c in range(3):
            d = x[3 * i + c] - x[3 * j + c]
            s += d * d
        f[r] = s - d2_mid[r]
    for r in range(taut.size):
        k = taut[r]
        s = 0.0
        for c in range(3):
            b = 0.0
            for q in range(4):
                b += aff_mid[k, q] * x[3 * q + c]
            b -= exit_pts[k, c]
            s += b * b
        f[6 + r] = s - rho[k] ** 2


@njit(cache=True)
def _jacobian_float_into(mdl, taut, x, jac):
    """kinematics.geometric_jacobian (float) into jac[:6 + n, :12] (n = len(taut));
    every other entry of jac is set to 0."""
    aff_mid, exit_pts = mdl.aff_mid, mdl.exit_pts
    jac[:, :] = 0.0
    for r in range(6):
        i = _PI[r]
        j = _PJ[r]
        for c in range(3):
            d = 2.0 * (x[3 * i + c] - x[3 * j + c])
            jac[r, 3 * i + c] = d
            jac[r, 3 * j + c] = -d
    for r in range(taut.size):
        k = taut[r]
        for c in range(3):
            b = 0.0
            for q in range(4):
                b += aff_mid[k, q] * x[3 * q + c]
            b = 2.0 * (b - exit_pts[k, c])
            for q in range(4):
                jac[6 + r, 3 * q + c] = aff_mid[k, q] * b


@njit(cache=True)
def _newton(mdl, taut, rho, z0, yprev, have_y):
    """Float solution of the system (:func:`_system_size` unknowns), as certify._newton:
    chord iterations ``z <- z - Y F(z)`` from the preconditioner Y of the previous
    certification of this configuration (a nearby pose) when ``have_y``: each step costs a
    residual and a product instead of a Jacobian and an LU, kept only if the steps shrink at
    least 100 times per iteration down to ``1e-13 scale`` (the error is then below
    ``1e-15 scale``, as Newton's); else (or then) Newton's method from z0 with
    certify._newton's stopping rules, the linear solves by LU with partial pivoting.
    (z, ok, the chord iterations converged); only the approximate point: no bearing on
    what is certified."""
    nz = z0.size
    f = carray(_sf(nz), nz)
    scale = 1.0
    for i in range(nz):
        scale = max(scale, abs(z0[i]))
    if have_y:
        z = z0.copy()
        prev = _INF
        for _ in range(8):
            _system_residual_float_into(mdl, taut, z, rho, f)
            step = 0.0
            for i in range(nz):
                d = 0.0
                for j in range(nz):
                    d += yprev[i, j] * f[j]
                z[i] -= d
                step = max(step, abs(d))
            if not step < _INF or step > 0.01 * prev:
                break
            if step <= 1e-13 * scale:
                finite = True
                for i in range(nz):
                    if not np.isfinite(z[i]):
                        finite = False
                if finite:
                    return z, True, True
                break
            prev = step
    z = z0.copy()
    jac = carray(_sf(nz * nz), (nz, nz))
    piv = carray(_si(nz), nz)
    step = _INF
    for _ in range(_NEWTON_MAX):
        _system_jacobian_float_into(mdl, taut, z, jac)
        if not _lu_into(jac, piv):
            return z, False, False
        _system_residual_float_into(mdl, taut, z, rho, f)
        _lu_solve_into(jac, piv, f)  # f = dz
        step = 0.0
        finite = True
        for i in range(nz):
            z[i] -= f[i]
            if not np.isfinite(z[i]):
                finite = False
            step = max(step, abs(f[i]))
        if not finite:
            return z0.copy(), False, False
        if step <= 1e-15 * scale:
            return z, True, False
        if step <= 1e-9 * scale:
            _system_jacobian_float_into(mdl, taut, z, jac)
            if not _lu_into(jac, piv):
                return z, True, False
            _system_residual_float_into(mdl, taut, z, rho, f)
            _lu_solve_into(jac, piv, f)
            final = z - f
            for i in range(nz):
                if not np.isfinite(final[i]):
                    return z, True, False
            return final, True, False
    return z, step <= 1e-11 * scale, False


# long: _mm's product for the attachment points, unrolled without scratch arrays (point and
# interval X); each entry's terms in _mm's order (the same floats)
@njit(cache=True)
def _attach(aff_m, aff_r, cables, xlo, xhi, xpt, exit_pts, olo, ohi, sub=True):
    """B_k(X) - A_k (k in cables; B_k(X) if not sub) into olo, ohi (len(cables), 3):
    the product affine[cables] @ X.reshape(4, 3) exactly as :func:`_mm` computes it
    (midpoint-radius, k = 4), written out without scratch arrays, each midpoint and
    radius computed once where it is reused (each entry's terms in the order of
    :func:`_mm`: the same floats).  The affine coefficients come as their midpoints and
    radii (``KernelModel.aff_m``, ``aff_r``: :func:`_mid_rad` of each, once per model)."""
    g = _gamma(4)
    g0 = g * (1.0 + 4 * _U)
    g1 = 1.0 + g + 4 * _U
    if xpt:
        # a point X needs no midpoints of its own: row by row, the cable's four
        # affine midpoints and radii computed once for its three columns
        for r in range(cables.size):
            kk = cables[r]
            a0, ar0 = aff_m[kk, 0], aff_r[kk, 0]
            a1, ar1 = aff_m[kk, 1], aff_r[kk, 1]
            a2, ar2 = aff_m[kk, 2], aff_r[kk, 2]
            a3, ar3 = aff_m[kk, 3], aff_r[kk, 3]
            aa0 = abs(a0)
            aa1 = abs(a1)
            aa2 = abs(a2)
            aa3 = abs(a3)
            for c in range(3):
                b0 = xlo[c]
                b1 = xlo[3 + c]
                b2 = xlo[6 + c]
                b3 = xlo[9 + c]
                ab0 = abs(b0)
                ab1 = abs(b1)
                ab2 = abs(b2)
                ab3 = abs(b3)
                acc = 0.0
                sab = 0.0
                sra = 0.0
                acc += a0 * b0
                sab += aa0 * ab0
                sra += ar0 * ab0
                acc += a1 * b1
                sab += aa1 * ab1
                sra += ar1 * ab1
                acc += a2 * b2
                sab += aa2 * ab2
                sra += ar2 * ab2
                acc += a3 * b3
                sab += aa3 * ab3
                sra += ar3 * ab3
                lo, hi = _finish(acc, sab, 0.0, sra, True, False, g0, g1)
                if sub:
                    e = exit_pts[kk, c]
                    lo = _down(lo - e)
                    hi = _up(hi - e)
                olo[r, c] = lo
                ohi[r, c] = hi
        return
    # an interval X: the midpoints and radii of X's entries computed once for all
    # cables, then cable by cable, the cable's four affine midpoints and radii once
    # for its three columns (each entry's terms in the order of _mm: the same floats)
    xm = carray(_sf(12), 12)
    xr = carray(_sf(12), 12)
    xa = carray(_sf(12), 12)
    xw = carray(_sf(12), 12)
    for i in range(12):
        b, rb = _mid_rad(xlo[i], xhi[i])
        ab = abs(b)
        xm[i] = b
        xr[i] = rb
        xa[i] = ab
        xw[i] = _up(ab + rb)
    for r in range(cables.size):
        kk = cables[r]
        a0, ar0 = aff_m[kk, 0], aff_r[kk, 0]
        a1, ar1 = aff_m[kk, 1], aff_r[kk, 1]
        a2, ar2 = aff_m[kk, 2], aff_r[kk, 2]
        a3, ar3 = aff_m[kk, 3], aff_r[kk, 3]
        aa0 = abs(a0)
        aa1 = abs(a1)
        aa2 = abs(a2)
        aa3 = abs(a3)
        for c in range(3):
            acc = 0.0
            sab = 0.0
            srb = 0.0
            sra = 0.0
            srb += aa0 * xr[c]
            acc += a0 * xm[c]
            sab += aa0 * xa[c]
            sra += ar0 * xw[c]
            srb += aa1 * xr[3 + c]
            acc += a1 * xm[3 + c]
            sab += aa1 * xa[3 + c]
            sra += ar1 * xw[3 + c]
            srb += aa2 * xr[6 + c]
            acc += a2 * xm[6 + c]
            sab += aa2 * xa[6 + c]
            sra += ar2 * xw[6 + c]
            srb += aa3 * xr[9 + c]
            acc += a3 * xm[9 + c]
            sab += aa3 * xa[9 + c]
            sra += ar3 * xw[9 + c]
            lo, hi = _finish(acc, sab, srb, sra, False, False, g0, g1)
            if sub:
                e = exit_pts[kk, c]
                lo = _down(lo - e)
                hi = _up(hi - e)
            olo[r, c] = lo
            ohi[r, c] = hi


@njit(cache=True)
def _distances(aff_m, aff_r, cables, xlo, xhi, xpt, exit_pts, dlo, dhi):
    """|A_k B_k(X)| (distances_interval; the affine coefficients' midpoints and radii as
    :func:`_attach` takes them); returns False if a sqrt argument is < 0."""
    k = cables.size
    blo = carray(_sf(k * 3), (k, 3))
    bhi = carray(_sf(k * 3), (k, 3))
    _attach(aff_m, aff_r, cables, xlo, xhi, xpt, exit_pts, blo, bhi)
    return _norms(blo, bhi, dlo, dhi)


@njit(cache=True)
def _norms(blo, bhi, dlo, dhi):
    """The Euclidean norms of the rows of the interval matrix [blo, bhi] (k, 3): the second
    half of :func:`_distances`, for vectors B_k(X) - A_k that :func:`_attach` gave already
    (the same floats); returns False if a sqrt argument is < 0."""
    k = blo.shape[0]
    for r in range(k):
        slo = 0.0
        shi = 0.0
        for c in range(3):
            qlo, qhi = _sqr(blo[r, c], bhi[r, c])
            slo = _down(slo + qlo)
            shi = _up(shi + qhi)
        if shi < 0.0:
            return False
        dlo[r], dhi[r] = _sqrt(slo, shi)
    return True


@njit(cache=True)
def _residual_interval(mdl, taut, z, rlo, rhi, olo, ohi, sqlo, sqhi):
    """geometric_residual_interval at the float point z for rho in [rlo, rhi], into
    olo[:6 + n], ohi[:6 + n] (n = len(taut)); the enclosures of |A_k B_k(z)|^2 of the taut
    cables into sqlo, sqhi (n,), for :func:`_residual_lengths`."""
    exit_pts, d2_lo, d2_hi = mdl.exit_pts, mdl.d2_lo, mdl.d2_hi
    for r in range(6):
        i = _PI[r]
        j = _PJ[r]
        slo = 0.0
        shi = 0.0
        for c in range(3):
            d = z[3 * i + c] - z[3 * j + c]
            qlo, qhi = _sqr(_down(d), _up(d))
            slo = _down(slo + qlo)
            shi = _up(shi + qhi)
        olo[r] = _down(slo - d2_hi[r])
        ohi[r] = _up(shi - d2_lo[r])
    nt = taut.size
    blo = carray(_sf(nt * 3), (nt, 3))
    bhi = carray(_sf(nt * 3), (nt, 3))
    _attach(mdl.aff_m, mdl.aff_r, taut, z, z, True, exit_pts, blo, bhi)
    for r in range(nt):
        slo = 0.0
        shi = 0.0
        for c in range(3):
            qlo, qhi = _sqr(blo[r, c], bhi[r, c])
            slo = _down(slo + qlo)
            shi = _up(shi + qhi)
        sqlo[r] = slo
        sqhi[r] = shi
    _residual_lengths(taut, sqlo, sqhi, rlo, rhi, olo, ohi)


@njit(cache=True)
def _residual_lengths(taut, sqlo, sqhi, rlo, rhi, olo, ohi):
    """The taut cables' rows of :func:`_residual_interval` for rho in [rlo, rhi] from the
    squared distances it gave (sqlo, sqhi): the residual at the same z for other lengths
    without the geometry again (the same floats)."""
    for r in range(taut.size):
        k = taut[r]
        plo, phi = _sqr(rlo[k], rhi[k])
        olo[6 + r] = _down(sqlo[r] - phi)
        ohi[6 + r] = _up(sqhi[r] - plo)


@njit(cache=True)
def _jacobian_interval(mdl, taut, xlo, xhi, jlo, jhi):
    """geometric_jacobian_interval over the box [xlo, xhi] into the rows 0 .. 6 + n
    and columns 0 .. 12 of jlo, jhi (n = len(taut)); every other entry is set to 0."""
    aff_lo, aff_hi, exit_pts = mdl.aff_lo, mdl.aff_hi, mdl.exit_pts
    jlo[:, :] = 0.0
    jhi[:, :] = 0.0
    for r in range(6):
        i = _PI[r]
        j = _PJ[r]
        for c in range(3):
            dlo = _down(xlo[3 * i + c] - xhi[3 * j + c])
            dhi = _up(xhi[3 * i + c] - xlo[3 * j + c])
            jlo[r, 3 * i + c] = 2.0 * dlo
            jhi[r, 3 * i + c] = 2.0 * dhi
            jlo[r, 3 * j + c] = -2.0 * dhi
            jhi[r, 3 * j + c] = -2.0 * dlo
    nt = taut.size
    blo = carray(_sf(nt * 3), (nt, 3))
    bhi = carray(_sf(nt * 3), (nt, 3))
    _attach(mdl.aff_m, mdl.aff_r, taut, xlo, xhi, False, exit_pts, blo, bhi)
    for r in range(nt):
        k = taut[r]
        for q in range(4):
            for c in range(3):
                lo, hi = _mul(aff_lo[k, q], aff_hi[k, q], 2.0 * blo[r, c], 2.0 * bhi[r, c])
                jlo[6 + r, 3 * q + c] = lo
                jhi[6 + r, 3 * q + c] = hi


@njit(cache=True)
def _contraction(y, jlo, jhi, clo, chi):
    """C = I - Y J(X)."""
    n = y.shape[0]
    _mm(y, y, True, jlo, jhi, False, clo, chi)  # Y J(X), then I - (Y J(X)) in place
    for i in range(n):
        for j in range(n):
            e = 1.0 if i == j else 0.0
            plo = clo[i, j]
            clo[i, j] = _down(e - chi[i, j])
            chi[i, j] = _up(e - plo)


@njit(cache=True)
def _contraction_geometric(y, jlo, jhi, clo, chi):
    """:func:`_contraction` for the Jacobian of the geometric system: the same
    products and order, without the structural zeros of J (rigidity row (i, j) is
    zero outside the columns of points i and j), which add nothing to any sum.
    Column by column, the twelve rows' sums side by side (the loop over the rows
    innermost, over Y transposed: the vector units take four rows at once without
    any reassociation; each entry's terms in the same order as in :func:`_mm`: the
    same floats).
    """
    g = _gamma(12)
    g0 = g * (1.0 + 4 * _U)
    g1 = 1.0 + g + 4 * _U
    mb = carray(_sf(12 * 12), (12, 12))
    ab = carray(_sf(12 * 12), (12, 12))
    rb = carray(_sf(12 * 12), (12, 12))
    for q in range(12):
        for j in range(12):
            if q < 6 and _PI[q] != j // 3 and _PJ[q] != j // 3:
                continue
            m, r = _mid_rad(jlo[q, j], jhi[q, j])
            mb[q, j] = m
            ab[q, j] = abs(m)
            rb[q, j] = r
    yt = carray(_sf(12 * 12), (12, 12))
    ya = carray(_sf(12 * 12), (12, 12))
    for i in range(12):
        for q in range(12):
            a = y[i, q]
            yt[q, i] = a
            ya[q, i] = abs(a)
    cc = carray(_sf(12), 12)
    cs = carray(_sf(12), 12)
    cr = carray(_sf(12), 12)
    for j in range(12):
        pt = j // 3
        for i in range(12):
            cc[i] = 0.0
            cs[i] = 0.0
            cr[i] = 0.0
        for t in range(9):
            q = _COL_ROWS[pt, t]
            bm = mb[q, j]
            ba = ab[q, j]
            br = rb[q, j]
            for i in range(12):
                a = yt[q, i]
                aa = ya[q, i]
                cc[i] += a * bm
                cs[i] += aa * ba
                cr[i] += aa * br
        for i in range(12):
            lo, hi = _finish(cc[i], cs[i], cr[i], 0.0, False, True, g0, g1)
            e = 1.0 if i == j else 0.0
            clo[i, j] = _down(e - hi)
            chi[i, j] = _up(e - lo)


@njit(cache=True)
def _mv_point(y, vlo, vhi, olo, ohi):
    """Y @ v for a point matrix Y and an interval vector v (n,): the point-A branch
    of :func:`_mm` with p = 1, same operations and order, without the column copies.
    """
    n = vlo.size
    sc = carray(_sf(2 * n), 2 * n)
    g = _gamma(n)
    g0 = g * (1.0 + 4 * _U)
    g1 = 1.0 + g + 4 * _U
    for q in range(n):
        sc[q], sc[n + q] = _mid_rad(vlo[q], vhi[q])
    rows = y.shape[0]
    # two rows side by side (independent sums, each in the order of _mm)
    for i in range(0, rows - 1, 2):
        c = 0.0
        sab = 0.0
        srb = 0.0
        c2 = 0.0
        sab2 = 0.0
        srb2 = 0.0
        for q in range(n):
            b = sc[q]
            ab = abs(b)
            rq = sc[n + q]
            a = y[i, q]
            aa = abs(a)
            c += a * b
            sab += aa * ab
            srb += aa * rq
            a2 = y[i + 1, q]
            aa2 = abs(a2)
            c2 += a2 * b
            sab2 += aa2 * ab
            srb2 += aa2 * rq
        olo[i], ohi[i] = _finish(c, sab, srb, 0.0, False, True, g0, g1)
        olo[i + 1], ohi[i + 1] = _finish(c2, sab2, srb2, 0.0, False, True, g0, g1)
    if rows % 2:
        i = rows - 1
        c = 0.0
        sab = 0.0
        srb = 0.0
        for q in range(n):
            a = y[i, q]
            aa = abs(a)
            b = sc[q]
            c += a * b
            sab += aa * abs(b)
            srb += aa * sc[n + q]
        olo[i], ohi[i] = _finish(c, sab, srb, 0.0, False, True, g0, g1)


@njit(cache=True)
def _mid_rad_pre(clo, chi, cpre):
    """Midpoint, radius and ``|mid| + rad`` (rounded up) of every entry of C into
    cpre[0:3] (n, k): what :func:`_mm` computes of an interval operand, once for a
    contraction that several products reuse; the midpoints and radii transposed into
    cpre[3:5] (k, n) for :func:`_cmv_pre` (square C: cpre is (5, n, n))."""
    n, k = clo.shape
    for i in range(n):
        for j in range(k):
            m, r = _mid_rad(clo[i, j], chi[i, j])
            cpre[0, i, j] = m
            cpre[1, i, j] = r
            cpre[2, i, j] = _up(abs(m) + r)
            cpre[3, j, i] = m
            cpre[4, j, i] = r


@njit(cache=True)
def _cmv_pre(cpre, wlo, whi, plo, phi):
    """C @ w for an interval matrix C given by :func:`_mid_rad_pre` and an interval
    vector w (n,): the general branch of :func:`_mm`, same operations and order.
    The n rows' sums side by side (the loop over the rows innermost, over the
    transposed midpoints and radii: the vector units take four rows at once
    without any reassociation; each entry's terms in the order of :func:`_mm`).
    """
    n = cpre.shape[1]
    k = cpre.shape[2]
    g = _gamma(k)
    g0 = g * (1.0 + 4 * _U)
    g1 = 1.0 + g + 4 * _U
    mb = carray(_sf(k), k)
    rb = carray(_sf(k), k)
    wb = carray(_sf(k), k)
    for q in range(k):
        m, r = _mid_rad(wlo[q], whi[q])
        mb[q] = m
        rb[q] = r
        wb[q] = _up(abs(m) + r)
    c = carray(_szf(n), n)
    sab = carray(_szf(n), n)
    srb = carray(_szf(n), n)
    sra = carray(_szf(n), n)
    for q in range(k):
        b = mb[q]
        ab = abs(b)
        rq = rb[q]
        wq = wb[q]
        for i in range(n):
            a = cpre[3, q, i]
            aa = abs(a)
            c[i] += a * b
            sab[i] += aa * ab
            srb[i] += aa * rq
            sra[i] += cpre[4, q, i] * wq
    for i in range(n):
        plo[i], phi[i] = _finish(c[i], sab[i], srb[i], sra[i], False, False, g0, g1)


@njit(cache=True)
def _mm_right_pre(alo, ahi, cpre, olo, ohi):
    """A @ C for interval A (n, k) and C given by :func:`_mid_rad_pre` (k, p): the
    general branch of :func:`_mm`, same operations and order."""
    n, k = alo.shape
    p = cpre.shape[2]
    g = _gamma(k)
    g0 = g * (1.0 + 4 * _U)
    g1 = 1.0 + g + 4 * _U
    ma = carray(_sf(n * k), (n, k))
    ra = carray(_sf(n * k), (n, k))
    for i in range(n):
        for q in range(k):
            ma[i, q], ra[i, q] = _mid_rad(alo[i, q], ahi[i, q])
    # a row's p sums side by side (the loop over the columns innermost: vector units,
    # no reassociation; each entry's terms in the order of _mm)
    c = carray(_sf(p), p)
    sab = carray(_sf(p), p)
    srb = carray(_sf(p), p)
    sra = carray(_sf(p), p)
    for i in range(n):
        for j in range(p):
            c[j] = 0.0
            sab[j] = 0.0
            srb[j] = 0.0
            sra[j] = 0.0
        for q in range(k):
            a = ma[i, q]
            aa = abs(a)
            rq = ra[i, q]
            for j in range(p):
                b = cpre[0, q, j]
                c[j] += a * b
                sab[j] += aa * abs(b)
                srb[j] += aa * cpre[1, q, j]
                sra[j] += rq * cpre[2, q, j]
        for j in range(p):
            olo[i, j], ohi[i, j] = _finish(c[j], sab[j], srb[j], sra[j], False, False, g0, g1)


@njit(cache=True)
def _krawczyk_image_pre(z, dlo, dhi, cpre, xlo, xhi, klo, khi):
    """K = (z - d) + C (X - z), C given by :func:`_mid_rad_pre`."""
    n = z.size
    wlo = carray(_sf(n), n)
    whi = carray(_sf(n), n)
    for i in range(n):
        wlo[i] = _down(xlo[i] - z[i])
        whi[i] = _up(xhi[i] - z[i])
    plo = carray(_sf(n), n)
    phi = carray(_sf(n), n)
    _cmv_pre(cpre, wlo, whi, plo, phi)
    for i in range(n):
        klo[i] = _down(_down(z[i] - dhi[i]) + plo[i])
        khi[i] = _up(_up(z[i] - dlo[i]) + phi[i])


# ---------------------------------------------------------------- margins


@njit(cache=True)
def _abs_row_sums(clo, chi, rows):
    """rows[i] = sum_j |C_ij| (float sums, not bounds), C = [clo, chi]; False if an entry is
    NaN (max would drop it)."""
    n, k = clo.shape
    for i in range(n):
        s = 0.0
        for j in range(k):
            a = abs(clo[i, j])
            b = abs(chi[i, j])
            if not (a <= _INF and b <= _INF):
                return False
            s += max(a, b)
        rows[i] = s
    return True


@njit(cache=True)
def _row_sums_bound(rows, k):
    """An upper bound of the largest exact sum of k non-negative terms whose float sums are rows."""
    g = _gamma(k)
    best = 0.0
    for i in range(rows.size):
        best = max(best, _upp(rows[i] * (1.0 + g) + _TINY_NORMAL))
    return best


@njit(cache=True)
def _norm_inf_upper(clo, chi):
    """An upper bound of the infinity norm of |C|, C = [clo, chi]; inf if an entry is NaN."""
    n, k = clo.shape
    rows = carray(_sf(n), n)
    if not _abs_row_sums(clo, chi, rows):
        return _INF
    return _row_sums_bound(rows, k)


@njit(cache=True)
def _neumann_bounds(clo, chi, nb):
    """The norms of C = [clo, chi] (n, n) that :func:`_linear_enclosure` bounds with, into nb
    (n + 2,): nb[0] >= the infinity norm of |C| (:func:`_norm_inf_upper`), nb[2:] the weights
    u > 0 and nb[1] >= the weighted norm max_i (|C| u)_i / u_i (interval.weighted_norm_upper)."""
    n, k = clo.shape
    nb[0] = nb[1] = _INF
    u = nb[2:]
    if not _abs_row_sums(clo, chi, u):  # (a NaN entry: no bound)
        return
    beta = _row_sums_bound(u, k)
    nb[0] = beta
    if not beta < _INF:  # (an infinite entry: no weighted bound either)
        return
    floor = 1e-3 * beta + _TINY_NORMAL
    for i in range(n):
        u[i] += floor  # u = |C| 1 + floor
    g = _gamma(k)
    best = 0.0
    for i in range(n):
        s = 0.0
        for j in range(k):
            s += max(abs(clo[i, j]), abs(chi[i, j])) * u[j]
        v = _upp(_upp(s * (1.0 + g) + _TINY_NORMAL) / u[i])
        if not v <= best:  # larger, or NaN (an overflow to inf / inf): then no bound
            best = v if v == v else _INF
    nb[1] = best


@njit(cache=True)
def _linear_enclosure(y, jlo, jhi, cpre, nb, rlo, rhi, vlo, vhi):
    """certify._linear_enclosure: solutions of J v = rhs for all J in J(X); False if
    neither Neumann bound applies.  C = I - Y J(X) by :func:`_mid_rad_pre`, its norms
    and weights nb by :func:`_neumann_bounds`."""
    n = rlo.size
    rm = carray(_sf(n), n)
    for i in range(n):
        m = 0.5 * (rlo[i] + rhi[i])
        rm[i] = min(max(m, rlo[i]), rhi[i])
    v0 = carray(_szf(n), n)
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += y[i, j] * rm[j]
        v0[i] = s
    # zres = Y (rhs - J v0)
    v0c = v0.reshape((n, 1))
    jvlo = carray(_sf(n * 1), (n, 1))
    jvhi = carray(_sf(n * 1), (n, 1))
    _mm(jlo, jhi, False, v0c, v0c, True, jvlo, jvhi)
    tlo = carray(_sf(n), n)
    thi = carray(_sf(n), n)
    for i in range(n):
        tlo[i] = _down(rlo[i] - jvhi[i, 0])
        thi[i] = _up(rhi[i] - jvlo[i, 0])
    zlo = carray(_sf(n), n)
    zhi = carray(_sf(n), n)
    _mv_point(y, tlo, thi, zlo, zhi)
    beta = nb[0]
    beta_u = nb[1]
    if not (beta < 1.0 or beta_u < 1.0):
        return False
    for i in range(n):
        if not (abs(zlo[i]) < _INF and abs(zhi[i]) < _INF):  # (overflow or NaN: no radius bounds it)
            return False
    # |v - v0| <= e (infinity norm) and |v - v0| <= e_u u (weighted norm): the smaller, entrywise
    e = _INF
    if beta < 1.0:
        zmag = 0.0
        for i in range(n):
            zmag = max(zmag, max(abs(zlo[i]), abs(zhi[i])))
        e = _upp(zmag / (1.0 - beta) * (1.0 + 1e-12))
    e_u = _INF
    if beta_u < 1.0:
        zmag = 0.0
        for i in range(n):
            zmag = max(zmag, _upp(max(abs(zlo[i]), abs(zhi[i])) / nb[2 + i]))
        e_u = _upp(zmag / (1.0 - beta_u) * (1.0 + 1e-12))
    xlo = carray(_sf(n), n)
    xhi = carray(_sf(n), n)
    for i in range(n):
        r = min(e, _upp(nb[2 + i] * e_u))
        xlo[i] = _down(v0[i] - r)
        xhi[i] = _up(v0[i] + r)
    wlo = carray(_sf(n), n)
    whi = carray(_sf(n), n)
    for i in range(n):
        wlo[i] = _down(xlo[i] - v0[i])
        whi[i] = _up(xhi[i] - v0[i])
    plo = carray(_sf(n), n)
    phi = carray(_sf(n), n)
    _cmv_pre(cpre, wlo, whi, plo, phi)
    empty = False
    for i in range(n):
        lo = _down(_down(zlo[i] + v0[i]) + plo[i])
        hi = _up(_up(zhi[i] + v0[i]) + phi[i])
        vlo[i] = max(lo, xlo[i])
        vhi[i] = min(hi, xhi[i])
        if vlo[i] > vhi[i]:
            empty = True
    if empty:  # cannot happen mathematically: keep the Neumann box
        for i in range(n):
            vlo[i] = xlo[i]
            vhi[i] = xhi[i]
    return True


@njit(cache=True)
def _first_radius(mdl, taut, y, dlo, dhi, inflation, tiny, r):
    """certify._first_radius: the radius of the first Krawczyk box, grown (floats,
    no rigour needed: it only saves failed attempts) until it covers the predicted
    image ``inflation (|d| + |Y| rad(J(z +- r)) r)``.  For the geometric system
    rad(J) r is ``2 sum_c (r_ic + r_jc)^2`` on the rigidity row (i, j) and
    ``2 sum_c (sum_q |a_kq| r_qc)^2`` on the row of cable k."""
    aff_lo = mdl.aff_lo
    e = carray(_sf(12), 12)
    for _ in range(3):
        for row in range(6):
            i = _PI[row]
            j = _PJ[row]
            acc = 0.0
            for c in range(3):
                w = r[3 * i + c] + r[3 * j + c]
                acc += w * w
            e[row] = 2.0 * acc
            k = taut[row]
            acc = 0.0
            for c in range(3):
                rb = 0.0
                for q in range(4):
                    rb += abs(aff_lo[k, q]) * r[3 * q + c]
                acc += rb * rb
            e[6 + row] = 2.0 * acc
        if not _grow_radius(y, e, dlo, dhi, inflation, tiny, r):
            break


@njit(cache=True)
def _grow_radius(y, e, dlo, dhi, inflation, tiny, r):
    """One growth of the first Krawczyk radius r (:func:`_first_radius`, the geometric or the
    combined system) to ``inflation (|d| + |Y| e) + tiny`` with e = rad(J) r predicted (floats);
    whether r grew by more than 1 %.  False too when the prediction is not finite (hopeless box
    sizes: the Krawczyk test is left to fail)."""
    n = r.size
    rn = carray(_sf(n), n)
    finite = True
    for i in range(n):
        ci = 0.0
        for j in range(n):
            ci += abs(y[i, j]) * e[j]
        rn[i] = inflation * (max(abs(dlo[i]), abs(dhi[i])) + ci) + tiny[i]
        if not rn[i] < _INF:
            finite = False
    if not finite:
        return False
    grown = False
    for i in range(n):
        if rn[i] > 1.01 * r[i]:
            grown = True
        if rn[i] > r[i]:
            r[i] = rn[i]
    return grown


@njit(cache=True)
def _contraction_over(mdl, taut, y, xlo, xhi, jlo, jhi, clo, chi, cpre):
    """J over the box [xlo, xhi] into jlo, jhi, C = I - Y J into clo, chi and C's
    midpoint-radius form (:func:`_mid_rad_pre`) into cpre."""
    _system_jacobian_interval(mdl, taut, xlo, xhi, jlo, jhi)
    _system_contraction(y, jlo, jhi, clo, chi)
    _mid_rad_pre(clo, chi, cpre)


@njit(cache=True)
def _initial_radius(z, dlo, dhi, inflation, tiny, r):
    """The epsilon-inflation's start (floats: it only picks the box): ``tiny = 1e-15 (1 + |z|)``
    and the radius ``r = inflation |d| + tiny``, in place."""
    for i in range(z.size):
        tiny[i] = 1e-15 * (1.0 + abs(z[i]))
        r[i] = inflation * max(abs(dlo[i]), abs(dhi[i])) + tiny[i]


@njit(cache=True)
def _inside_else_grow(z, klo, khi, xlo, xhi, inflation, tiny, attempt, r):
    """Whether the Krawczyk image K lies strictly inside the box X (both around z); if not, the
    epsilon-inflation of the radius r in place: ``r = max(r, inflation |K - z| + tiny)``, times
    10 from the third attempt (``attempt`` counts from 0) on."""
    n = z.size
    inside = True
    for i in range(n):
        if not (klo[i] > xlo[i] and khi[i] < xhi[i]):
            inside = False
    if inside:
        return True
    grow = 1.0 if attempt < 2 else 10.0
    for i in range(n):
        mag = max(abs(_down(klo[i] - z[i])), abs(_up(khi[i] - z[i])))
        r[i] = max(r[i], inflation * mag + tiny[i]) * grow
    return False


@njit(cache=True)
def _intersect_unless_empty(xlo, xhi, klo, khi):
    """X = X n K in place after the extra contraction step, unless that intersection is empty
    (which cannot happen mathematically: X is then kept)."""
    n = xlo.size
    for i in range(n):
        if max(xlo[i], klo[i]) > min(xhi[i], khi[i]):
            return
    for i in range(n):
        xlo[i] = max(xlo[i], klo[i])
        xhi[i] = min(xhi[i], khi[i])


@njit(cache=True)
def _krawczyk(mdl, taut, z, y, dlo, dhi, inflation, xlo, xhi, jlo, jhi, clo, chi, cpre):
    """certify.krawczyk from d (an enclosure of Y F(z, p) for all parameters p), for the
    system of nz = z.size unknowns: epsilon-inflation (the first box from the Newton step's
    size ``inflation |d|`` grown by :func:`_first_radius`, then, while K(X) is not inside X,
    ``r = max(r, inflation |K - z| + tiny)``, times 10 from the third retry on; 4 boxes at
    most), then one more contraction step on K(X) n X.  The box into xlo, xhi; J and
    C = I - Y J of the box of that step (joined with z) into jlo, jhi, clo, chi, and C's
    midpoint-radius form (:func:`_mid_rad_pre`) into cpre.  False if the test fails."""
    n = z.size
    klo = carray(_sf(n), n)
    khi = carray(_sf(n), n)
    r = carray(_sf(n), n)
    tiny = carray(_sf(n), n)
    _initial_radius(z, dlo, dhi, inflation, tiny, r)
    if n == 12:
        _first_radius(mdl, taut, y, dlo, dhi, inflation, tiny, r)
    else:
        _first_radius_combined(mdl, taut, z, y, dlo, dhi, inflation, tiny, r, xlo, xhi, jlo, jhi)
    for attempt in range(4):
        for i in range(n):
            xlo[i] = _down(z[i] - r[i])
            xhi[i] = _up(z[i] + r[i])
        _contraction_over(mdl, taut, y, xlo, xhi, jlo, jhi, clo, chi, cpre)
        _krawczyk_image_pre(z, dlo, dhi, cpre, xlo, xhi, klo, khi)
        if not _inside_else_grow(z, klo, khi, xlo, xhi, inflation, tiny, attempt, r):
            continue
        # K(X) holds the solution: one more contraction step on X' = K(X) n X, with J
        # over the hull of X' and z (the slopes in the Krawczyk operator join z to
        # the points of X'; K(X) need not hold z)
        hlo = carray(_sf(n), n)
        hhi = carray(_sf(n), n)
        for i in range(n):
            xlo[i] = max(xlo[i], klo[i])
            xhi[i] = min(xhi[i], khi[i])
            hlo[i] = min(xlo[i], z[i])
            hhi[i] = max(xhi[i], z[i])
        _contraction_over(mdl, taut, y, hlo, hhi, jlo, jhi, clo, chi, cpre)
        _krawczyk_image_pre(z, dlo, dhi, cpre, xlo, xhi, klo, khi)
        _intersect_unless_empty(xlo, xhi, klo, khi)
        return True
    return False


@njit(cache=True)
def _moving_residual(mdl, taut, z, y, rlo, rhi, vlo, vhi, resmlo, resmhi, s_lo, s_hi, v, plo, phi,
                     jlo, jhi, dlo, dhi):
    """certify.krawczyk_moving's residual over [s_lo, s_hi] (s_lo < s_hi): the float tangent
    ``v = -Y mid(dF/ds)`` into v, the path ``z + v ds`` (ds = s - s_m) into [plo, phi], and
    d = Y F(z, s_m) + (Y (J(path) v + dF/ds)) ds into dlo, dhi: an enclosure of Y F(z + v ds, s)
    for every s (the mean-value form in time; dF/ds = -2 rho_k V_k on the cable rows 6 .. 6 + n,
    0 elsewhere).  J over the path is left in jlo, jhi (scratch)."""
    nz = z.size
    s_m = 0.5 * (s_lo + s_hi)
    dslo = _down(s_lo - s_m)
    dshi = _up(s_hi - s_m)
    ratelo = carray(_szf(nz), nz)
    ratehi = carray(_szf(nz), nz)
    for r in range(taut.size):
        k = taut[r]
        lo, hi = _mul(rlo[k], rhi[k], vlo[k], vhi[k])
        ratelo[6 + r] = -2.0 * hi
        ratehi[6 + r] = -2.0 * lo
    for i in range(nz):
        acc = 0.0
        for j in range(nz):
            acc += y[i, j] * (0.5 * ratelo[j] + 0.5 * ratehi[j])
        v[i] = -acc
    for i in range(nz):
        lo, hi = _mul(v[i], v[i], dslo, dshi)
        plo[i] = _down(z[i] + lo)
        phi[i] = _up(z[i] + hi)
    _system_jacobian_interval(mdl, taut, plo, phi, jlo, jhi)
    # g' = J(path) v + dF/ds, term by term with outward rounding (v is a point)
    glo = carray(_sf(nz), nz)
    ghi = carray(_sf(nz), nz)
    for i in range(nz):
        alo = ratelo[i]
        ahi = ratehi[i]
        for j in range(nz):
            vj = v[j]
            if vj == 0.0 or (jlo[i, j] == 0.0 and jhi[i, j] == 0.0):
                continue
            if vj > 0.0:
                alo = _down(alo + _downp(jlo[i, j] * vj))
                ahi = _up(ahi + _upp(jhi[i, j] * vj))
            else:
                alo = _down(alo + _downp(jhi[i, j] * vj))
                ahi = _up(ahi + _upp(jlo[i, j] * vj))
        glo[i] = alo
        ghi[i] = ahi
    ymlo = carray(_sf(nz), nz)
    ymhi = carray(_sf(nz), nz)
    _mv_point(y, resmlo, resmhi, ymlo, ymhi)
    yglo = carray(_sf(nz), nz)
    yghi = carray(_sf(nz), nz)
    _mv_point(y, glo, ghi, yglo, yghi)
    for i in range(nz):
        lo, hi = _mul(yglo[i], yghi[i], dslo, dshi)
        dlo[i] = _down(ymlo[i] + lo)
        dhi[i] = _up(ymhi[i] + hi)


@njit(cache=True)
def _krawczyk_moving(mdl, taut, z, y, dlo, dhi, plo, phi, inflation, xlo, xhi, jlo, jhi, clo, chi, cpre):
    """certify.krawczyk_moving from :func:`_moving_residual`'s d and path [plo, phi]: the
    Krawczyk box E = [-r, r] of the deviation from the moving centre z + v ds, K = -d + C E with
    C = I - Y J over the hull path + E (epsilon-inflation as :func:`_krawczyk`, 4 boxes at
    most; no second contraction).  The box (the hull of path + (K n E) and z) into xlo, xhi;
    J, C and C's midpoint-radius form of the tested hull into jlo, jhi, clo, chi, cpre.  False
    if the test fails."""
    n = z.size
    zero = carray(_szf(n), n)
    elo = carray(_sf(n), n)
    ehi = carray(_sf(n), n)
    klo = carray(_sf(n), n)
    khi = carray(_sf(n), n)
    r = carray(_sf(n), n)
    tiny = carray(_sf(n), n)
    _initial_radius(z, dlo, dhi, inflation, tiny, r)
    for attempt in range(4):
        for i in range(n):
            elo[i] = -r[i]
            ehi[i] = r[i]
            xlo[i] = _down(plo[i] - r[i])
            xhi[i] = _up(phi[i] + r[i])
        _contraction_over(mdl, taut, y, xlo, xhi, jlo, jhi, clo, chi, cpre)
        _krawczyk_image_pre(zero, dlo, dhi, cpre, elo, ehi, klo, khi)
        if not _inside_else_grow(zero, klo, khi, elo, ehi, inflation, tiny, attempt, r):
            continue
        for i in range(n):
            xlo[i] = min(_down(plo[i] + klo[i]), z[i])
            xhi[i] = max(_up(phi[i] + khi[i]), z[i])
        return True
    return False


@njit(cache=True, inline="always")
def _system_contraction(y, jlo, jhi, clo, chi):
    """C = I - Y J(X): :func:`_contraction_geometric` for the geometric system (12
    unknowns, its structural zeros skipped), :func:`_contraction` for the combined one."""
    if y.shape[0] == 12:
        _contraction_geometric(y, jlo, jhi, clo, chi)
    else:
        _contraction(y, jlo, jhi, clo, chi)


@njit(cache=True)
def _first_radius_combined(mdl, taut, z, y, dlo, dhi, inflation, tiny, r, xlo, xhi, jlo, jhi):
    """:func:`_first_radius` for the combined system (12 + n unknowns): rad(J) r with J the
    combined Jacobian over z +- r (floats: it only picks the box); xlo .. jhi are scratch."""
    nz = z.size
    e = carray(_sf(nz), nz)
    for _ in range(3):
        for i in range(nz):
            xlo[i] = z[i] - r[i]
            xhi[i] = z[i] + r[i]
        _system_jacobian_interval(mdl, taut, xlo, xhi, jlo, jhi)
        for i in range(nz):
            s = 0.0
            for j in range(nz):
                s += 0.5 * (jhi[i, j] - jlo[i, j]) * r[j]
            e[i] = s
        if not _grow_radius(y, e, dlo, dhi, inflation, tiny, r):
            break


@njit(cache=True)
def _krawczyk_inside(z, dlo, dhi, inflation, cpre, blo, bhi, xlo, xhi):
    """certify.krawczyk_inside: the Krawczyk test at one parameter value (d encloses
    Y F(z)) on boxes inside a certified box B = [blo, bhi] that holds z, with the
    contraction C (by :func:`_mid_rad_pre`) of a box containing B (it encloses I - Y J over every
    such box; no new Jacobian).  Epsilon-inflation as in :func:`_krawczyk`, each
    box intersected with B, then one more contraction step.  The box into xlo, xhi;
    False if the test fails."""
    n = z.size
    for i in range(n):
        if not (blo[i] <= z[i] and z[i] <= bhi[i]):
            return False
    klo = carray(_sf(n), n)
    khi = carray(_sf(n), n)
    r = carray(_sf(n), n)
    tiny = carray(_sf(n), n)
    _initial_radius(z, dlo, dhi, inflation, tiny, r)
    for attempt in range(4):
        for i in range(n):
            xlo[i] = max(_down(z[i] - r[i]), blo[i])
            xhi[i] = min(_up(z[i] + r[i]), bhi[i])
        _krawczyk_image_pre(z, dlo, dhi, cpre, xlo, xhi, klo, khi)
        if not _inside_else_grow(z, klo, khi, xlo, xhi, inflation, tiny, attempt, r):
            continue
        for i in range(n):
            xlo[i] = max(xlo[i], klo[i])
            xhi[i] = min(xhi[i], khi[i])
        _krawczyk_image_pre(z, dlo, dhi, cpre, xlo, xhi, klo, khi)
        _intersect_unless_empty(xlo, xhi, klo, khi)
        return True
    return False


@njit(cache=True)
def _centered_margins(mdl, slack, z, y, xlo, xhi, cpre, reslo, reshi, rmlo, rmhi, glo, ghi):
    """rho_j - |A_j B_j(x)| at one time, |A_j B_j| by the centered form
    ``d(x~) - (G Y) F(x~) + (G C)(X - x~)`` (certify._centered_distances) of the
    Krawczyk result (X, Y, C), F(x~) in [reslo, reshi], rho in [rmlo, rmhi]; into
    glo, ghi (len(slack),).  False if not available.  z has 12 unknowns, or 12 + n
    for the combined system of II-E (G is then 0 in the lambda columns)."""
    aff_lo, aff_hi, exit_pts = mdl.aff_lo, mdl.aff_hi, mdl.exit_pts
    ns = slack.size
    nz = z.size
    dvlo = carray(_sf(ns * 3), (ns, 3))
    dvhi = carray(_sf(ns * 3), (ns, 3))
    _attach(mdl.aff_m, mdl.aff_r, slack, xlo, xhi, False, exit_pts, dvlo, dvhi)
    dlo = carray(_sf(ns), ns)
    dhi = carray(_sf(ns), ns)
    if not _norms(dvlo, dvhi, dlo, dhi):
        return False
    gl = carray(_szf(ns * nz), (ns, nz))
    gh = carray(_szf(ns * nz), (ns, nz))
    for r in range(ns):
        if dlo[r] <= 0.0:
            return False
        k = slack[r]
        for c in range(3):
            ulo, uhi = _div(dvlo[r, c], dvhi[r, c], dlo[r], dhi[r])
            for q in range(4):
                lo, hi = _mul(aff_lo[k, q], aff_hi[k, q], ulo, uhi)
                gl[r, 3 * q + c] = lo
                gh[r, 3 * q + c] = hi
    d0lo = carray(_sf(ns), ns)
    d0hi = carray(_sf(ns), ns)
    if not _distances(mdl.aff_m, mdl.aff_r, slack, z, z, True, exit_pts, d0lo, d0hi):
        return False
    gylo = carray(_sf(ns * nz), (ns, nz))
    gyhi = carray(_sf(ns * nz), (ns, nz))
    _mm(gl, gh, False, y, y, True, gylo, gyhi)
    fl = reslo.reshape((nz, 1))
    fh = reshi.reshape((nz, 1))
    t1lo = carray(_sf(ns * 1), (ns, 1))
    t1hi = carray(_sf(ns * 1), (ns, 1))
    _mm(gylo, gyhi, False, fl, fh, False, t1lo, t1hi)
    gclo = carray(_sf(ns * nz), (ns, nz))
    gchi = carray(_sf(ns * nz), (ns, nz))
    _mm_right_pre(gl, gh, cpre, gclo, gchi)
    wlo = carray(_sf(nz * 1), (nz, 1))
    whi = carray(_sf(nz * 1), (nz, 1))
    for i in range(nz):
        wlo[i, 0] = _down(xlo[i] - z[i])
        whi[i, 0] = _up(xhi[i] - z[i])
    t2lo = carray(_sf(ns * 1), (ns, 1))
    t2hi = carray(_sf(ns * 1), (ns, 1))
    _mm(gclo, gchi, False, wlo, whi, False, t2lo, t2hi)
    for r in range(ns):
        cdlo = _down(_down(d0lo[r] - t1hi[r, 0]) + t2lo[r, 0])
        cdhi = _up(_up(d0hi[r] - t1lo[r, 0]) + t2hi[r, 0])
        k = slack[r]
        glo[r] = _down(rmlo[k] - cdhi)
        ghi[r] = _up(rmhi[k] - cdlo)
    return True


@njit(cache=True)
def _slack_rates(
    mdl, taut, slack, y, xlo, xhi, jlo, jhi, cpre, nb, rlo, rhi, vlo, vhi,
    gdlo, gdhi, xdlo, xdhi, dvlo, dvhi, bdlo, bdhi, dlo, dhi, prlo, prhi, have_dv, dv_ok,
):
    """slack_rates of certify._refined_margins for one Krawczyk result (X, Y, J, C)
    and rho, V in [rlo, rhi], [vlo, vhi]: x' from J(X) x' = 2 rho_k V_k on the taut
    rows (into xdlo, xdhi), B_j - A_j over X (dv), B_j' (bd), |A_j B_j(X)| (d),
    (B_j - A_j).B_j' (pr), and g_j' = V_j - pr / d (gd).  False if not available.
    12 unknowns, or 12 + n for the combined system (x' then holds lambda' too).
    ``have_dv``: dv and d hold already B_j - A_j and |A_j B_j| over this X (by
    :func:`_attach` and :func:`_norms`, whose result was ``dv_ok``), not computed again."""
    exit_pts = mdl.exit_pts
    ns = slack.size
    nz = y.shape[0]
    nt = taut.size
    qlo = carray(_szf(nz), nz)
    qhi = carray(_szf(nz), nz)
    for r in range(nt):
        k = taut[r]
        lo, hi = _mul(rlo[k], rhi[k], vlo[k], vhi[k])
        qlo[6 + r] = lo * 2.0
        qhi[6 + r] = hi * 2.0
    if not _linear_enclosure(y, jlo, jhi, cpre, nb, qlo, qhi, xdlo, xdhi):
        return False
    if have_dv:
        if not dv_ok:
            return False
    else:
        _attach(mdl.aff_m, mdl.aff_r, slack, xlo, xhi, False, exit_pts, dvlo, dvhi)
        if not _norms(dvlo, dvhi, dlo, dhi):
            return False
    for r in range(ns):
        if not dlo[r] > 0.0:
            return False
    _slack_projections(mdl, slack, xdlo, xdhi, dvlo, dvhi, bdlo, bdhi, prlo, prhi)
    for r in range(ns):
        ddlo, ddhi = _div(prlo[r], prhi[r], dlo[r], dhi[r])
        k = slack[r]
        gdlo[r] = _down(vlo[k] - ddhi)
        gdhi[r] = _up(vhi[k] - ddlo)
    return True


@njit(cache=True)
def _pose_acceleration(mdl, taut, y, jlo, jhi, cpre, nb, xdlo, xdhi, rlo, rhi, vlo, vhi, aclo, achi, xxlo, xxhi):
    """x''(T) into xxlo, xxhi (12,) from J(X_T) x'' = q (certify._refined_margins): q =
    -2 |X_i' - X_j'|^2 on the rigidity rows, 2 (V_k^2 + rho_k V_k') - 2 |B_k'|^2 on the taut
    rows, for x'(T) in [xdlo, xdhi], rho, V, V' over T in [rlo, rhi], [vlo, vhi], [aclo,
    achi].  False if :func:`_linear_enclosure` does not apply (xxlo, xxhi unchanged)."""
    aff_lo, aff_hi = mdl.aff_lo, mdl.aff_hi
    qlo = carray(_sf(12), 12)
    qhi = carray(_sf(12), 12)
    for r in range(6):
        i = _PI[r]
        j = _PJ[r]
        slo = 0.0
        shi = 0.0
        for c in range(3):
            lo, hi = _sqr(_down(xdlo[3 * i + c] - xdhi[3 * j + c]), _up(xdhi[3 * i + c] - xdlo[3 * j + c]))
            slo = _down(slo + lo)
            shi = _up(shi + hi)
        qlo[r] = -2.0 * shi
        qhi[r] = -2.0 * slo
    btlo = carray(_sf(6 * 3), (6, 3))
    bthi = carray(_sf(6 * 3), (6, 3))
    atlo = carray(_sf(6 * 4), (6, 4))
    athi = carray(_sf(6 * 4), (6, 4))
    for r in range(6):
        for q in range(4):
            atlo[r, q] = aff_lo[taut[r], q]
            athi[r, q] = aff_hi[taut[r], q]
    _mm(atlo, athi, False, xdlo.reshape((4, 3)), xdhi.reshape((4, 3)), False, btlo, bthi)
    for r in range(6):
        k = taut[r]
        alo, ahi = _sqr(vlo[k], vhi[k])
        lo, hi = _mul(rlo[k], rhi[k], aclo[k], achi[k])
        alo = _down(alo + lo)
        ahi = _up(ahi + hi)
        for c in range(3):
            lo, hi = _sqr(btlo[r, c], bthi[r, c])
            alo = _down(alo - hi)
            ahi = _up(ahi - lo)
        qlo[6 + r] = 2.0 * alo
        qhi[6 + r] = 2.0 * ahi
    return _linear_enclosure(y, jlo, jhi, cpre, nb, qlo, qhi, xxlo, xxhi)


@njit(cache=True)
def _tightened_rates(x1lo, x1hi, xxlo, xxhi, dslo, dshi, xdlo, xdhi):
    """x'(T) in [xdlo, xdhi] intersected in place with x'(s_m) + x''(T) (T - s_m) (x'(s_m)
    in [x1lo, x1hi], x''(T) in [xxlo, xxhi], T - s_m in [dslo, dshi]); False, and x'(T)
    unchanged, if an intersection is empty (which cannot happen mathematically)."""
    n = xdlo.size
    tlo = carray(_sf(n), n)
    thi = carray(_sf(n), n)
    for i in range(n):
        lo, hi = _mul(xxlo[i], xxhi[i], dslo, dshi)
        tlo[i] = max(xdlo[i], _down(x1lo[i] + lo))
        thi[i] = min(xdhi[i], _up(x1hi[i] + hi))
        if not tlo[i] <= thi[i]:
            return False
    for i in range(n):
        xdlo[i] = tlo[i]
        xdhi[i] = thi[i]
    return True


@njit(cache=True)
def _slack_projections(mdl, slack, xdlo, xdhi, dvlo, dvhi, bdlo, bdhi, prlo, prhi):
    """B_j'(T) = a_j x'(T) (the slack cables' rows of the affine coefficients) into bdlo,
    bdhi (ns, 3) and (B_j - A_j).B_j' into prlo, prhi (ns,), as :func:`_slack_rates`."""
    aff_lo, aff_hi = mdl.aff_lo, mdl.aff_hi
    ns = slack.size
    alo = carray(_sf(ns * 4), (ns, 4))
    ahi = carray(_sf(ns * 4), (ns, 4))
    for r in range(ns):
        for q in range(4):
            alo[r, q] = aff_lo[slack[r], q]
            ahi[r, q] = aff_hi[slack[r], q]
    _mm(alo, ahi, False, xdlo[:12].reshape((4, 3)), xdhi[:12].reshape((4, 3)), False, bdlo, bdhi)
    for r in range(ns):
        slo = 0.0
        shi = 0.0
        for c in range(3):
            lo, hi = _mul(dvlo[r, c], dvhi[r, c], bdlo[r, c], bdhi[r, c])
            slo = _down(slo + lo)
            shi = _up(shi + hi)
        prlo[r] = slo
        prhi[r] = shi


# long: certify._refined_margins step by step (compiled twin, the same floats), its twenty-odd
# stack arrays shared by every step
@njit(cache=True)
def _refined_margins(
    mdl, spk, taut, slack, inflation,
    z, y, xlo, xhi, jlo, jhi, clo, chi, cpre, rlo, rhi, vlo, vhi,
    rmlo, rmhi, vmlo, vmhi, resmlo, resmhi, s_lo, s_hi, glo, ghi, dvlo, dvhi, dlo, dhi, dv_ok,
):
    """certify._refined_margins into glo, ghi (len(slack),); False if not available.
    dvlo, dvhi, dlo, dhi: B_j - A_j and |A_j B_j| over X_T (the slack cables', by
    :func:`_attach` and :func:`_norms`, whose result was ``dv_ok``).

    (xlo .. cpre) is the Krawczyk result over T = [s_lo, s_hi] (kr_t), rho and V over T
    in [rlo, rhi], [vlo, vhi]; at the point time s_m: rho, V in [rmlo, rmhi],
    [vmlo, vmhi] and the residual F(z, s_m) in [resmlo, resmhi].  Fewer than 6 taut
    cables (the combined system, 12 + n unknowns): the first-order form only, as
    certify._refined_margins."""
    aff_lo, aff_hi = mdl.aff_lo, mdl.aff_hi
    ns = slack.size
    nz = z.size
    if s_hi == s_lo:
        return _centered_margins(
            mdl, slack, z, y, xlo, xhi, cpre, resmlo, resmhi, rmlo, rmhi, glo, ghi
        )
    nb = carray(_sf(nz + 2), nz + 2)
    _neumann_bounds(clo, chi, nb)
    s_m = 0.5 * (s_lo + s_hi)
    # a Krawczyk box of its own at the point time s_m, inside X_T, with the same z, Y
    # and C_T = I - Y J(X_T) (certify.krawczyk_inside)
    dmlo = carray(_sf(nz), nz)
    dmhi = carray(_sf(nz), nz)
    _mv_point(y, resmlo, resmhi, dmlo, dmhi)
    xmlo = carray(_sf(nz), nz)
    xmhi = carray(_sf(nz), nz)
    if not _krawczyk_inside(z, dmlo, dmhi, inflation, cpre, xlo, xhi, xmlo, xmhi):
        return False
    gmlo = carray(_sf(ns), ns)
    gmhi = carray(_sf(ns), ns)
    if not _centered_margins(
        mdl, slack, z, y, xmlo, xmhi, cpre, resmlo, resmhi, rmlo, rmhi, gmlo, gmhi
    ):
        return False
    dslo = _down(s_lo - s_m)
    dshi = _up(s_hi - s_m)
    # first order: g(s_m) + g'(T) ds
    gdlo = carray(_sf(ns), ns)
    gdhi = carray(_sf(ns), ns)
    xdlo = carray(_sf(nz), nz)
    xdhi = carray(_sf(nz), nz)
    bdlo = carray(_sf(ns * 3), (ns, 3))
    bdhi = carray(_sf(ns * 3), (ns, 3))
    prlo = carray(_sf(ns), ns)
    prhi = carray(_sf(ns), ns)
    if not _slack_rates(
        mdl, taut, slack, y, xlo, xhi, jlo, jhi, cpre, nb, rlo, rhi, vlo, vhi,
        gdlo, gdhi, xdlo, xdhi, dvlo, dvhi, bdlo, bdhi, dlo, dhi, prlo, prhi, True, dv_ok,
    ):
        return False
    for r in range(ns):
        lo, hi = _mul(gdlo[r], gdhi[r], dslo, dshi)
        glo[r] = _down(gmlo[r] + lo)
        ghi[r] = _up(gmhi[r] + hi)
    if taut.size != 6:
        return True
    # second order: g(s_m) + g'(s_m) ds + g''(T) [0, max (s - s_m)^2 / 2]
    # J(X_m) for the residual of the Neumann bound of x'(s_m); C_T (a superset of
    # I - Y J(X_m)) for its contraction
    jmlo = carray(_sf(12 * 12), (12, 12))
    jmhi = carray(_sf(12 * 12), (12, 12))
    _jacobian_interval(mdl, taut, xmlo, xmhi, jmlo, jmhi)
    g1lo = carray(_sf(ns), ns)
    g1hi = carray(_sf(ns), ns)
    x1lo = carray(_sf(12), 12)
    x1hi = carray(_sf(12), 12)
    w1lo = carray(_sf(ns * 3), (ns, 3))
    w1hi = carray(_sf(ns * 3), (ns, 3))
    b1lo = carray(_sf(ns * 3), (ns, 3))
    b1hi = carray(_sf(ns * 3), (ns, 3))
    d1lo = carray(_sf(ns), ns)
    d1hi = carray(_sf(ns), ns)
    p1lo = carray(_sf(ns), ns)
    p1hi = carray(_sf(ns), ns)
    if not _slack_rates(
        mdl, taut, slack, y, xmlo, xmhi, jmlo, jmhi, cpre, nb, rmlo, rmhi, vmlo, vmhi,
        g1lo, g1hi, x1lo, x1hi, w1lo, w1hi, b1lo, b1hi, d1lo, d1hi, p1lo, p1hi, False, True,
    ):
        return True
    # V'(T) = (Vc - V0) exp(-s/t_a) / t_a
    m = vlo.size
    aclo = carray(_sf(m), m)
    achi = carray(_sf(m), m)
    _acceleration_into(spk, m, s_lo, s_hi, aclo, achi)
    xxlo = carray(_sf(12), 12)
    xxhi = carray(_sf(12), 12)
    if not _pose_acceleration(mdl, taut, y, jlo, jhi, cpre, nb, xdlo, xdhi, rlo, rhi, vlo, vhi, aclo, achi, xxlo, xxhi):
        return True
    bblo = carray(_sf(ns * 3), (ns, 3))
    bbhi = carray(_sf(ns * 3), (ns, 3))
    alo2 = carray(_sf(ns * 4), (ns, 4))
    ahi2 = carray(_sf(ns * 4), (ns, 4))
    for r in range(ns):
        for q in range(4):
            alo2[r, q] = aff_lo[slack[r], q]
            ahi2[r, q] = aff_hi[slack[r], q]
    dm = max(-dslo, dshi)
    quad = _upp(_upp(dm * dm) * 0.5)  # >= (s - s_m)^2 / 2 on T (also when s_m is rounded)
    for attempt in range(2):
        _mm(alo2, ahi2, False, xxlo.reshape((4, 3)), xxhi.reshape((4, 3)), False, bblo, bbhi)
        undecided = False
        for r in range(ns):
            k = slack[r]
            lo, hi = _second_order_margin(r, aclo[k], achi[k], bdlo, bdhi, dvlo, dvhi, bblo, bbhi, prlo, prhi, dlo,
                                          dhi, gmlo, gmhi, g1lo, g1hi, dslo, dshi, quad)
            glo[r] = max(glo[r], lo)
            ghi[r] = min(ghi[r], hi)
            if not (glo[r] > 0.0 or ghi[r] < 0.0):
                undecided = True
        # a sign left undecided: x'(T) again, tighter, x'(s_m) + x''(T) (T - s_m) (x'' is
        # continuous on the segment) intersected with the x'(T) of the linear enclosure; then
        # x''(T) and B_j'(T) from it, and the second order once more
        if attempt == 1 or not undecided or not _tightened_rates(x1lo, x1hi, xxlo, xxhi, dslo, dshi, xdlo, xdhi):
            break
        _pose_acceleration(mdl, taut, y, jlo, jhi, cpre, nb, xdlo, xdhi, rlo, rhi, vlo, vhi, aclo, achi, xxlo, xxhi)
        _slack_projections(mdl, slack, xdlo, xdhi, dvlo, dvhi, bdlo, bdhi, prlo, prhi)
    if undecided:
        _split_second_order(mdl, spk, taut, slack, y, jlo, jhi, cpre, nb, xdlo, xdhi, rlo, rhi, vlo, vhi, s_lo, s_hi,
                            alo2, ahi2, dvlo, dvhi, dlo, dhi, bdlo, bdhi, prlo, prhi, gmlo, gmhi, g1lo, g1hi, dslo,
                            dshi, quad, glo, ghi)
    return True


@njit(cache=True)
def _second_order_margin(r, alo_r, ahi_r, bdlo, bdhi, dvlo, dvhi, bblo, bbhi, prlo, prhi, dlo, dhi, gmlo, gmhi, g1lo,
                         g1hi, dslo, dshi, quad):
    """Slack cable r's second-order margin g(s_m) + g'(s_m) ds + (a - d'') [0, quad] as (lo, hi),
    with d'' = (|B'|^2 + (B - A).B'') / d - ((B - A).B')^2 / d^3 from B' in [bdlo, bdhi], B - A in
    [dvlo, dvhi], B'' (or its part without eps) in [bblo, bbhi], (B - A).B' in [prlo, prhi] and
    d in [dlo, dhi], and a = [alo_r, ahi_r] the winch's term (V_j', or the coefficient of eps
    times eps)."""
    nlo = 0.0
    nhi = 0.0
    for c in range(3):
        lo, hi = _sqr(bdlo[r, c], bdhi[r, c])
        nlo = _down(nlo + lo)
        nhi = _up(nhi + hi)
        lo, hi = _mul(dvlo[r, c], dvhi[r, c], bblo[r, c], bbhi[r, c])
        nlo = _down(nlo + lo)
        nhi = _up(nhi + hi)
    alo, ahi = _div(nlo, nhi, dlo[r], dhi[r])
    plo, phi = _sqr(prlo[r], prhi[r])
    slo, shi = _sqr(dlo[r], dhi[r])
    clo3, chi3 = _mul(dlo[r], dhi[r], slo, shi)
    blo, bhi = _div(plo, phi, clo3, chi3)
    # g'' = a - d''
    gglo = _down(alo_r - _up(ahi - blo))
    gghi = _up(ahi_r - _down(alo - bhi))
    lo1, hi1 = _mul(g1lo[r], g1hi[r], dslo, dshi)
    lo2, hi2 = _mul(gglo, gghi, 0.0, quad)
    return _down(_down(gmlo[r] + lo1) + lo2), _up(_up(gmhi[r] + hi1) + hi2)


@njit(cache=True)
def _split_second_order(mdl, spk, taut, slack, y, jlo, jhi, cpre, nb, xdlo, xdhi, rlo, rhi, vlo, vhi, s_lo, s_hi,
                        alo2, ahi2, dvlo, dvhi, dlo, dhi, bdlo, bdhi, prlo, prhi, gmlo, gmhi, g1lo, g1hi, dslo, dshi,
                        quad, glo, ghi):
    """certify._split_second_order, the last stage of :func:`_refined_margins` for the margins
    in [glo, ghi] left undecided: g(s_m) + g'(s_m) ds + g''(T) [0, quad] with g'' = (K_j -
    (B_j - A_j).B_eps / d) eps - [(|B'|^2 + (B_j - A_j).B_rest) / d - ((B_j - A_j).B')^2 / d^3]
    (V'(s) = K eps(s), :func:`_acceleration_factors`; x'' = x_rest + x_eps eps, x_rest from
    :func:`_pose_acceleration` without the V' terms, J x_eps = 2 rho_k K_k on the taut rows),
    taken only where it proves the margin positive.  alo2, ahi2: the slack cables' affine
    coefficients (ns, 4); the other arrays as in :func:`_refined_margins`."""
    ns = slack.size
    m = vlo.size
    klo = carray(_sf(m), m)
    khi = carray(_sf(m), m)
    eplo, ephi = _acceleration_factors(spk, m, s_lo, s_hi, klo, khi)
    no_acc = carray(_szf(m), m)
    xrlo = carray(_sf(12), 12)
    xrhi = carray(_sf(12), 12)
    if not _pose_acceleration(mdl, taut, y, jlo, jhi, cpre, nb, xdlo, xdhi, rlo, rhi, vlo, vhi, no_acc, no_acc,
                              xrlo, xrhi):
        return
    qelo = carray(_szf(12), 12)
    qehi = carray(_szf(12), 12)
    for r in range(6):
        k = taut[r]
        lo, hi = _mul(rlo[k], rhi[k], klo[k], khi[k])
        qelo[6 + r] = 2.0 * lo
        qehi[6 + r] = 2.0 * hi
    xelo = carray(_sf(12), 12)
    xehi = carray(_sf(12), 12)
    if not _linear_enclosure(y, jlo, jhi, cpre, nb, qelo, qehi, xelo, xehi):
        return
    belo = carray(_sf(ns * 3), (ns, 3))
    behi = carray(_sf(ns * 3), (ns, 3))
    _mm(alo2, ahi2, False, xelo.reshape((4, 3)), xehi.reshape((4, 3)), False, belo, behi)
    brlo = carray(_sf(ns * 3), (ns, 3))
    brhi = carray(_sf(ns * 3), (ns, 3))
    _mm(alo2, ahi2, False, xrlo.reshape((4, 3)), xrhi.reshape((4, 3)), False, brlo, brhi)
    for r in range(ns):
        if glo[r] > 0.0 or ghi[r] < 0.0:
            continue
        # the coefficient of eps: K_j - (B_j - A_j).B_eps / d
        nlo = 0.0
        nhi = 0.0
        for c in range(3):
            lo, hi = _mul(dvlo[r, c], dvhi[r, c], belo[r, c], behi[r, c])
            nlo = _down(nlo + lo)
            nhi = _up(nhi + hi)
        lo, hi = _div(nlo, nhi, dlo[r], dhi[r])
        k = slack[r]
        cflo, cfhi = _mul(_down(klo[k] - hi), _up(khi[k] - lo), eplo, ephi)
        # the rest of g'': (|B'|^2 + (B - A).B_rest) / d - ((B - A).B')^2 / d^3
        lo, hi = _second_order_margin(r, cflo, cfhi, bdlo, bdhi, dvlo, dvhi, brlo, brhi, prlo, prhi, dlo, dhi, gmlo,
                                      gmhi, g1lo, g1hi, dslo, dshi, quad)
        if lo > 0.0:
            glo[r] = max(glo[r], lo)
            ghi[r] = min(ghi[r], hi)


# ---------------------------------------------------------------- statics


@njit(cache=True)
def _cross_iv(alo, ahi, blo, bhi, olo, ohi):
    """Interval cross product a x b (3-vectors)."""
    for c in range(3):
        i = (c + 1) % 3
        j = (c + 2) % 3
        p_lo, p_hi = _mul(alo[i], ahi[i], blo[j], bhi[j])
        q_lo, q_hi = _mul(alo[j], ahi[j], blo[i], bhi[i])
        olo[c] = _down(p_lo - q_hi)
        ohi[c] = _up(p_hi - q_lo)


@njit(cache=True)
def _solve_tensions(
    mdl, taut, xlo, xhi, method, lam_lo, lam_hi, bt_lo, bt_hi, have_b
):
    """Enclosure of lambda solving H lambda = w for every pose of the box
    (statics.solve_tensions): method 0 is linear.gauss_elimination (the paper's
    preconditioned interval Gauss elimination), 1 linear.krawczyk_solve.
    ``have_b``: [bt_lo, bt_hi] (6, 3) holds already B_j(X) of the taut cables
    (:func:`_attach` without the subtraction), not computed again.
    Returns (code, pivot index, ||I - Y H||_inf bound)."""
    com_lo, com_hi = mdl.com_lo, mdl.com_hi
    wt_lo, wt_hi = mdl.wt_lo, mdl.wt_hi
    hlo = carray(_sf(6 * 6), (6, 6))
    hhi = carray(_sf(6 * 6), (6, 6))
    if have_b:
        _wrench_columns(mdl.exit_pts, taut, bt_lo, bt_hi, hlo, hhi)
    else:
        _wrench_into(mdl, taut, xlo, xhi, hlo, hhi)
    # w = [-M g ; (M g) x C]
    cl = carray(_sf(1 * 3), (1, 3))
    ch = carray(_sf(1 * 3), (1, 3))
    _mm(com_lo.reshape((1, 4)), com_hi.reshape((1, 4)), False, xlo.reshape((4, 3)), xhi.reshape((4, 3)), False,
        cl, ch)
    wlo = carray(_sf(6 * 1), (6, 1))
    whi = carray(_sf(6 * 1), (6, 1))
    for c in range(3):
        wlo[c, 0] = -wt_hi[c]
        whi[c, 0] = -wt_lo[c]
    cr_lo = carray(_sf(3), 3)
    cr_hi = carray(_sf(3), 3)
    _cross_iv(wt_lo, wt_hi, cl[0], ch[0], cr_lo, cr_hi)
    for c in range(3):
        wlo[3 + c, 0] = cr_lo[c]
        whi[3 + c, 0] = cr_hi[c]
    y = carray(_sf(6 * 6), (6, 6))
    if not _midpoint_inverse(hlo, hhi, y):
        return _ST_MID_SINGULAR, 0, 0.0
    if method == 1:
        return _krawczyk_linear(hlo, hhi, wlo, whi, y, lam_lo, lam_hi)
    code, pivot = _preconditioned_gauss(hlo, hhi, wlo, whi, y, lam_lo, lam_hi)
    return code, pivot, 0.0


@njit(cache=True)
def _wrench_into(mdl, taut, xlo, xhi, hlo, hhi):
    """H (6, 6) over the box of unknowns, columns [A_j - B_j ; B_j x A_j], into hlo, hhi."""
    blo = carray(_sf(6 * 3), (6, 3))
    bhi = carray(_sf(6 * 3), (6, 3))
    _attach(mdl.aff_m, mdl.aff_r, taut, xlo, xhi, False, mdl.exit_pts, blo, bhi, False)
    _wrench_columns(mdl.exit_pts, taut, blo, bhi, hlo, hhi)


@njit(cache=True)
def _wrench_columns(exit_pts, taut, blo, bhi, hlo, hhi):
    """H's columns [A_j - B_j ; B_j x A_j] from B_j(X) in [blo, bhi] (6, 3) into hlo, hhi."""
    bj_lo = carray(_sf(3), 3)
    bj_hi = carray(_sf(3), 3)
    a = carray(_sf(3), 3)
    cr_lo = carray(_sf(3), 3)
    cr_hi = carray(_sf(3), 3)
    for j in range(6):
        k = taut[j]
        for c in range(3):
            a[c] = exit_pts[k, c]
            bj_lo[c] = blo[j, c]
            bj_hi[c] = bhi[j, c]
        for c in range(3):
            hlo[c, j] = _down(a[c] - bj_hi[c])
            hhi[c, j] = _up(a[c] - bj_lo[c])
        _cross_iv(bj_lo, bj_hi, a, a, cr_lo, cr_hi)
        for c in range(3):
            hlo[3 + c, j] = cr_lo[c]
            hhi[3 + c, j] = cr_hi[c]


@njit(cache=True)
def _midpoint_inverse(hlo, hhi, y):
    """The float inverse of the midpoint of [hlo, hhi] (6, 6) into y; False if singular."""
    hm = carray(_sf(6 * 6), (6, 6))
    for i in range(6):
        for j in range(6):
            mm = 0.5 * (hlo[i, j] + hhi[i, j])
            hm[i, j] = min(max(mm, hlo[i, j]), hhi[i, j])
    return _inverse_into(hm, y)


@njit(cache=True)
def _preconditioned_gauss(hlo, hhi, wlo, whi, y, xlo, xhi):
    """linear.gauss_elimination of H x = w (6 x 6; w (6, 1)) preconditioned by y, into xlo,
    xhi (6,).  Returns (_ST_OK, 0), or (_ST_PIVOT, k) when pivot k holds 0."""
    n = 6
    mlo = carray(_sf(6 * 6), (6, 6))
    mhi = carray(_sf(6 * 6), (6, 6))
    _mm(y, y, True, hlo, hhi, False, mlo, mhi)
    rlo2 = carray(_sf(6 * 1), (6, 1))
    rhi2 = carray(_sf(6 * 1), (6, 1))
    _mm(y, y, True, wlo, whi, False, rlo2, rhi2)
    rlo = carray(_sf(6), 6)
    rhi = carray(_sf(6), 6)
    for i in range(6):
        rlo[i] = rlo2[i, 0]
        rhi[i] = rhi2[i, 0]
    for k in range(n - 1):
        plo = mlo[k, k]
        phi = mhi[k, k]
        if plo <= 0.0 and phi >= 0.0:
            return _ST_PIVOT, k
        for i in range(k + 1, n):
            flo, fhi = _div(mlo[i, k], mhi[i, k], plo, phi)
            for j in range(k + 1, n):
                lo, hi = _mul(flo, fhi, mlo[k, j], mhi[k, j])
                mlo[i, j] = _down(mlo[i, j] - hi)
                mhi[i, j] = _up(mhi[i, j] - lo)
            lo, hi = _mul(flo, fhi, rlo[k], rhi[k])
            rlo[i] = _down(rlo[i] - hi)
            rhi[i] = _up(rhi[i] - lo)
    for k in range(n - 1, -1, -1):
        plo = mlo[k, k]
        phi = mhi[k, k]
        if plo <= 0.0 and phi >= 0.0:
            return _ST_PIVOT, k
        slo = rlo[k]
        shi = rhi[k]
        for j in range(k + 1, n):
            lo, hi = _mul(mlo[k, j], mhi[k, j], xlo[j], xhi[j])
            slo = _down(slo - hi)
            shi = _up(shi - lo)
        xlo[k], xhi[k] = _div(slo, shi, plo, phi)
    return _ST_OK, 0


@njit(cache=True)
def _gauss_into(hlo, hhi, wlo, whi, xlo, xhi):
    """linear.gauss_elimination of H x = w (6 x 6, w a vector) preconditioned by the
    midpoint inverse, into xlo, xhi; False if a pivot holds 0 or the midpoint is
    singular (the elimination of :func:`_solve_tensions`, method 0)."""
    y = carray(_sf(6 * 6), (6, 6))
    if not _midpoint_inverse(hlo, hhi, y):
        return False
    return _preconditioned_gauss(hlo, hhi, wlo.reshape((6, 1)), whi.reshape((6, 1)), y, xlo, xhi)[0] == _ST_OK


# long: certify._tensions_in_time compiled: the mean-value form in time, each step on the stack
# arrays of the previous (the same floats)
@njit(cache=True)
def _tensions_in_time(
    mdl, taut, inflation,
    z, y, xlo, xhi, jlo, jhi, clo, chi, cpre, rlo, rhi, vlo, vhi, resmlo, resmhi,
    s_lo, s_hi, method, lam_lo, lam_hi,
):
    """certify._tensions_in_time: lambda (6,) over T = [s_lo, s_hi] by the mean-value
    form in time, lambda(s_m) + lambda'(T) (T - s_m), intersected into lam_lo, lam_hi
    (the enclosure over the box X_T on entry).  lambda(s_m) by :func:`_solve_tensions`
    on the Krawczyk box at the point time s_m (:func:`_krawczyk_inside`, F(z, s_m) in
    [resmlo, resmhi]); lambda' from H(X_T) lambda' = w' - H' lambda =
    [sum_j lambda_j B_j' ; (M g) x C' - sum_j lambda_j B_j' x A_j] (lambda over X_T),
    x' from J(X_T) x' = 2 rho_k V_k (rho, V over T in [rlo, rhi], [vlo, vhi]).
    False (lam untouched) if not available."""
    aff_lo, aff_hi, exit_pts, com_lo, com_hi = mdl.aff_lo, mdl.aff_hi, mdl.exit_pts, mdl.com_lo, mdl.com_hi
    wt_lo, wt_hi = mdl.wt_lo, mdl.wt_hi
    s_m = 0.5 * (s_lo + s_hi)
    dmlo = carray(_sf(12), 12)
    dmhi = carray(_sf(12), 12)
    _mv_point(y, resmlo, resmhi, dmlo, dmhi)
    xmlo = carray(_sf(12), 12)
    xmhi = carray(_sf(12), 12)
    if not _krawczyk_inside(z, dmlo, dmhi, inflation, cpre, xlo, xhi, xmlo, xmhi):
        return False
    lmlo = carray(_sf(6), 6)
    lmhi = carray(_sf(6), 6)
    unused = carray(_sf(6 * 3), (6, 3))
    st, _pivot, _beta_s = _solve_tensions(
        mdl, taut, xmlo, xmhi, method, lmlo, lmhi, unused, unused, False
    )
    if st != _ST_OK:
        return False
    # x'(T): J(X_T) x' = 2 rho_k V_k on the taut rows
    nb = carray(_sf(14), 14)
    _neumann_bounds(clo, chi, nb)
    qlo = carray(_szf(12), 12)
    qhi = carray(_szf(12), 12)
    for r in range(6):
        k = taut[r]
        lo, hi = _mul(rlo[k], rhi[k], vlo[k], vhi[k])
        qlo[6 + r] = lo * 2.0
        qhi[6 + r] = hi * 2.0
    xdlo = carray(_sf(12), 12)
    xdhi = carray(_sf(12), 12)
    if not _linear_enclosure(y, jlo, jhi, cpre, nb, qlo, qhi, xdlo, xdhi):
        return False
    atlo = carray(_sf(6 * 4), (6, 4))
    athi = carray(_sf(6 * 4), (6, 4))
    for r in range(6):
        for q in range(4):
            atlo[r, q] = aff_lo[taut[r], q]
            athi[r, q] = aff_hi[taut[r], q]
    bdlo = carray(_sf(6 * 3), (6, 3))  # B_j'
    bdhi = carray(_sf(6 * 3), (6, 3))
    _mm(atlo, athi, False, xdlo.reshape((4, 3)), xdhi.reshape((4, 3)), False, bdlo, bdhi)
    cdlo = carray(_sf(1 * 3), (1, 3))  # C'
    cdhi = carray(_sf(1 * 3), (1, 3))
    _mm(com_lo.reshape((1, 4)), com_hi.reshape((1, 4)), False, xdlo.reshape((4, 3)), xdhi.reshape((4, 3)),
        False, cdlo, cdhi)
    # the right-hand side w' - H' lambda
    wlo = carray(_sf(6), 6)
    whi = carray(_sf(6), 6)
    crlo = carray(_sf(3), 3)
    crhi = carray(_sf(3), 3)
    _cross_iv(wt_lo, wt_hi, cdlo[0], cdhi[0], crlo, crhi)
    for c in range(3):
        wlo[c] = 0.0
        whi[c] = 0.0
        wlo[3 + c] = crlo[c]
        whi[3 + c] = crhi[c]
    bj_lo = carray(_sf(3), 3)
    bj_hi = carray(_sf(3), 3)
    a = carray(_sf(3), 3)
    for j in range(6):
        k = taut[j]
        for c in range(3):
            a[c] = exit_pts[k, c]
            bj_lo[c] = bdlo[j, c]
            bj_hi[c] = bdhi[j, c]
        _cross_iv(bj_lo, bj_hi, a, a, crlo, crhi)
        for c in range(3):
            lo, hi = _mul(lam_lo[j], lam_hi[j], bj_lo[c], bj_hi[c])
            wlo[c] = _down(wlo[c] + lo)
            whi[c] = _up(whi[c] + hi)
            lo, hi = _mul(lam_lo[j], lam_hi[j], crlo[c], crhi[c])
            wlo[3 + c] = _down(wlo[3 + c] - hi)
            whi[3 + c] = _up(whi[3 + c] - lo)
    hlo = carray(_sf(6 * 6), (6, 6))
    hhi = carray(_sf(6 * 6), (6, 6))
    _wrench_into(mdl, taut, xlo, xhi, hlo, hhi)
    ldlo = carray(_sf(6), 6)
    ldhi = carray(_sf(6), 6)
    if not _gauss_into(hlo, hhi, wlo, whi, ldlo, ldhi):
        return False
    dslo = _down(s_lo - s_m)
    dshi = _up(s_hi - s_m)
    nlo = carray(_sf(6), 6)
    nhi = carray(_sf(6), 6)
    for r in range(6):
        lo, hi = _mul(ldlo[r], ldhi[r], dslo, dshi)
        nlo[r] = max(lam_lo[r], _down(lmlo[r] + lo))
        nhi[r] = min(lam_hi[r], _up(lmhi[r] + hi))
        if not nlo[r] <= nhi[r]:  # two enclosures of one value: cannot happen; keep the first
            return False
    for r in range(6):
        lam_lo[r] = nlo[r]
        lam_hi[r] = nhi[r]
    return True


@njit(cache=True)
def _krawczyk_linear(alo, ahi, blo, bhi, y, xlo, xhi):
    """linear.krawczyk_solve (2 iterations) of A x = b, b a column (n, 1), with the
    midpoint inverse y.  Returns (code, 0, beta)."""
    n = alo.shape[0]
    bm = carray(_sf(n), n)
    for i in range(n):
        bm[i] = _mid_rad(blo[i, 0], bhi[i, 0])[0]
    x0 = carray(_szf(n * 1), (n, 1))
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += y[i, j] * bm[j]
        x0[i, 0] = acc
    # z = Y (b - A x0)
    alo2 = carray(_sf(n * 1), (n, 1))
    ahi2 = carray(_sf(n * 1), (n, 1))
    _mm(alo, ahi, False, x0, x0, True, alo2, ahi2)
    tlo = carray(_sf(n * 1), (n, 1))
    thi = carray(_sf(n * 1), (n, 1))
    for i in range(n):
        tlo[i, 0] = _down(blo[i, 0] - ahi2[i, 0])
        thi[i, 0] = _up(bhi[i, 0] - alo2[i, 0])
    zlo = carray(_sf(n * 1), (n, 1))
    zhi = carray(_sf(n * 1), (n, 1))
    _mm(y, y, True, tlo, thi, False, zlo, zhi)
    clo = carray(_sf(n * n), (n, n))
    chi = carray(_sf(n * n), (n, n))
    _contraction(y, alo, ahi, clo, chi)
    beta = _norm_inf_upper(clo, chi)
    if not beta < 1.0:
        return _ST_NOT_CONTRACTING, 0, beta
    zmag = 0.0
    for i in range(n):
        zmag = max(zmag, max(abs(zlo[i, 0]), abs(zhi[i, 0])))
    e = _upp(zmag / (1.0 - beta) * (1.0 + 1e-12))
    for i in range(n):
        xlo[i] = _down(x0[i, 0] - e)
        xhi[i] = _up(x0[i, 0] + e)
    wlo = carray(_sf(n * 1), (n, 1))
    whi = carray(_sf(n * 1), (n, 1))
    plo = carray(_sf(n * 1), (n, 1))
    phi = carray(_sf(n * 1), (n, 1))
    for _ in range(2):
        for i in range(n):
            wlo[i, 0] = _down(xlo[i] - x0[i, 0])
            whi[i, 0] = _up(xhi[i] - x0[i, 0])
        _mm(clo, chi, False, wlo, whi, False, plo, phi)
        empty = False
        for i in range(n):
            lo = _down(_down(zlo[i, 0] + x0[i, 0]) + plo[i, 0])
            hi = _up(_up(zhi[i, 0] + x0[i, 0]) + phi[i, 0])
            xlo[i] = max(xlo[i], lo)
            xhi[i] = min(xhi[i], hi)
            if xlo[i] > xhi[i]:
                empty = True
        if empty:
            return _ST_EMPTY, 0, beta
    return _ST_OK, 0, beta


# ---------------------------------------------------------------- the kernel


@njit(cache=True)
def _sign_flags(lo, hi, cables, flags):
    """certify._sign_status: returns the status, sets flags[cable] = 1 (violated) /
    2 (straddling).  A NaN bound counts as straddling (never as a proof of a sign)."""
    neg = False
    strad = False
    for r in range(cables.size):
        if hi[r] < 0.0 and lo[r] == lo[r]:
            neg = True
            flags[cables[r]] = 1
        elif not lo[r] > 0.0 or hi[r] != hi[r]:
            strad = True
            flags[cables[r]] = 2
    if neg:
        return _UNF
    if strad:
        return _UNC
    return _FEAS


@njit(cache=True)
def _unpack_model(mpk, m):
    """The :class:`KernelModel` of :func:`pack_model`'s array (views, :func:`model_layout`)."""
    a_lo, a_hi, a_mid, e, d_lo, d_hi, d_mid, c_lo, c_hi, w_lo, w_hi, a_m, a_r, size = _model_layout(m)
    aff_lo = mpk[a_lo : a_lo + 4 * m].reshape((m, 4))
    aff_hi = mpk[a_hi : a_hi + 4 * m].reshape((m, 4))
    aff_mid = mpk[a_mid : a_mid + 4 * m].reshape((m, 4))
    exit_pts = mpk[e : e + 3 * m].reshape((m, 3))
    d2_lo = mpk[d_lo : d_lo + 6]
    d2_hi = mpk[d_hi : d_hi + 6]
    d2_mid = mpk[d_mid : d_mid + 6]
    com_lo = mpk[c_lo : c_lo + 4]
    com_hi = mpk[c_hi : c_hi + 4]
    wt_lo = mpk[w_lo : w_lo + 3]
    wt_hi = mpk[w_hi : a_m]
    aff_m = mpk[a_m : a_r].reshape((m, 4))
    aff_r = mpk[a_r : size].reshape((m, 4))
    return KernelModel(
        aff_lo, aff_hi, aff_mid, exit_pts, d2_lo, d2_hi, d2_mid, com_lo, com_hi, wt_lo, wt_hi, aff_m, aff_r
    )


@njit(cache=True)
def _unpack_segment(spk, m):
    """The arrays of :attr:`WinchSegment.packed` (:func:`segment_layout`): rho0, V0,
    Vc (m,) and t_a."""
    r0, v0, vc, ta, _size = _segment_layout(m)
    return spk[r0 : r0 + m], spk[v0 : v0 + m], spk[vc : vc + m], spk[ta]


@njit(cache=True)
def _slack_cables(taut, m):
    """The cables 0 .. m - 1 not in taut, increasing."""
    slack = np.empty(m - taut.size, dtype=np.int64)
    ns = 0
    for c in range(m):
        found = False
        for r in range(taut.size):
            if taut[r] == c:
                found = True
        if not found:
            slack[ns] = c
            ns += 1
    return slack[:ns]


@njit(cache=True)
def _slack_margins(
    mdl, spk, taut, slk, inflation,
    z, y, xlo, xhi, jlo, jhi, clo, chi, cpre, rlo, rhi, vlo, vhi,
    rmlo, rmhi, vmlo, vmhi, resmlo, resmhi, s_lo, s_hi, mar_lo, mar_hi, flags,
):
    """The slack margins rho_j(T) - |A_j B_j(X)| (naive), intersected with the refined
    ones (:func:`_refined_margins`) when a naive lower bound is <= 0, into mar_lo,
    mar_hi (indexed by cable), sign flags as :func:`_sign_flags`.  Returns (1 if the
    refined margins were used else 0, the geometric status)."""
    exit_pts = mdl.exit_pts
    ns = slk.size
    dsl = carray(_sf(ns), ns)
    dsh = carray(_sf(ns), ns)
    dvlo = carray(_sf(ns * 3), (ns, 3))
    dvhi = carray(_sf(ns * 3), (ns, 3))
    _attach(mdl.aff_m, mdl.aff_r, slk, xlo, xhi, False, exit_pts, dvlo, dvhi)
    dv_ok = _norms(dvlo, dvhi, dsl, dsh)  # (_distances, its vectors kept for _refined_margins)
    gl = carray(_sf(ns), ns)
    gh = carray(_sf(ns), ns)
    any_low = False
    for r in range(ns):
        k = slk[r]
        gl[r] = _down(rlo[k] - dsh[r])
        gh[r] = _up(rhi[k] - dsl[r])
        if not gl[r] > 0.0:
            any_low = True
    refined = 0
    if any_low:
        ml = carray(_sf(ns), ns)
        mh = carray(_sf(ns), ns)
        if _refined_margins(
            mdl, spk, taut, slk, inflation,
            z, y, xlo, xhi, jlo, jhi, clo, chi, cpre, rlo, rhi, vlo, vhi,
            rmlo, rmhi, vmlo, vmhi, resmlo, resmhi, s_lo, s_hi, ml, mh, dvlo, dvhi, dsl, dsh, dv_ok,
        ):
            refined = 1
            for r in range(ns):
                gl[r] = max(gl[r], ml[r])
                gh[r] = min(gh[r], mh[r])
    for r in range(ns):
        mar_lo[slk[r]] = gl[r]
        mar_hi[slk[r]] = gh[r]
    return refined, _sign_flags(gl, gh, slk, flags)


@njit(cache=True)
def _tensions_into(mdl, taut, xlo, xhi, lam_lo, lam_hi, rlo, rhi, ten_lo, ten_hi, bt_lo, bt_hi, have_b):
    """tau_j = lambda_j (|A_j B_j(X)| n rho_j) (rho_j alone if that intersection is
    empty, which cannot happen for a valid segment) into ten_lo, ten_hi (by cable).
    ``have_b``: [bt_lo, bt_hi] (n, 3) holds already B_j(X) (:func:`_attach` without the
    subtraction; B_j(X) - A_j is then its last step, the same floats)."""
    exit_pts = mdl.exit_pts
    n = taut.size
    dtl = carray(_sf(n), n)
    dth = carray(_sf(n), n)
    if have_b:
        dvl = carray(_sf(n * 3), (n, 3))
        dvh = carray(_sf(n * 3), (n, 3))
        for r in range(n):
            k = taut[r]
            for c in range(3):
                e = exit_pts[k, c]
                dvl[r, c] = _down(bt_lo[r, c] - e)
                dvh[r, c] = _up(bt_hi[r, c] - e)
        _norms(dvl, dvh, dtl, dth)
    else:
        _distances(mdl.aff_m, mdl.aff_r, taut, xlo, xhi, False, exit_pts, dtl, dth)
    empty = False
    for r in range(n):
        k = taut[r]
        if max(dtl[r], rlo[k]) > min(dth[r], rhi[k]):
            empty = True
    for r in range(n):
        k = taut[r]
        if empty:
            llo = rlo[k]
            lhi = rhi[k]
        else:
            llo = max(dtl[r], rlo[k])
            lhi = min(dth[r], rhi[k])
        ten_lo[k], ten_hi[k] = _mul(lam_lo[r], lam_hi[r], llo, lhi)


@njit(cache=True)
def _room(mar_lo, mar_hi, ten_lo, ten_hi):
    """Verdict.room (certify.decided_room), the same operations."""
    room = _INF
    for c in range(mar_lo.size):
        lo = mar_lo[c] + ten_lo[c]
        if lo > 0.0:
            w = (mar_hi[c] - mar_lo[c]) + (ten_hi[c] - ten_lo[c])
            room = min(room, lo / max(w, 1e-300))
    return room


@njit(cache=True)
def _system_size(n):
    """The number of unknowns of the system of n taut cables: the pose (12) for n = 6, the
    pose and the tensions' lambda (12 + n, the combined system of II-E) for n < 6."""
    return 12 if n == 6 else 12 + n


@njit(cache=True)
def _kernel(mpk, spk, m, taut, s_lo, s_hi, guess, inflation, method, yprev, have_y, ynext, near_taut):
    """The whole certificate of configuration ``taut`` (1 to 6 cables) over [s_lo, s_hi]:
    :func:`_certify`, compiled once with the system size nz = :func:`_system_size` (n) a
    constant (12) for 6 cables and once for fewer (12 + n).  Returns (codes (C_FLAGS + m,)
    int64, out float64)."""
    if taut.size == 6:
        return _certify(mpk, spk, m, taut, s_lo, s_hi, guess, inflation, method, yprev, have_y, ynext, near_taut, 12)
    return _certify(
        mpk, spk, m, taut, s_lo, s_hi, guess, inflation, method, yprev, have_y, ynext, near_taut, 12 + taut.size
    )


# long: the steps of the module docstring in order, each one call; split, the parts would
# pass the same twenty stack arrays to each other
@njit(cache=True, inline="always")
def _certify(mpk, spk, m, taut, s_lo, s_hi, guess, inflation, method, yprev, have_y, ynext, near_taut, nz):
    """The whole certificate of configuration ``taut`` (1 to 6 cables) over [s_lo, s_hi], for
    the system of nz = :func:`_system_size` (n) unknowns (inlined into :func:`_kernel` twice).
    Returns (codes (C_FLAGS + m,) int64, out float64).

    One sequence of steps for every system size nz = :func:`_system_size` (n): 12 unknowns
    (the pose) for 6 cables, 12 + n (pose and lambda, II-E) for fewer; the size-specific
    parts are the system's residual and Jacobian (``_system_*``), the first Krawczyk radius
    and the statics (6 cables: :func:`_solve_tensions` over the box, method 0 Gauss, 1
    Krawczyk; fewer: lambda from the certified box).

    ``guess``: nz values, or 12 (the pose; for n < 6 the least-squares lambda is appended).
    ``yprev`` (nz, nz): the preconditioner of the previous certification of this
    configuration if ``have_y`` (the chord start of Newton's method); the new one is written
    to ``ynext`` (nz, nz) when computed (codes[C_Y_WRITTEN] = 1).  ``near_taut``: the
    tolerance delta (m) of the NEAR_TAUT status (:func:`_near_taut`).

    codes: indexed by the ``C_*`` constants; out: laid out by :func:`out_layout`."""
    n = taut.size
    # the inputs borrowed (they outlive the call): their views are passed down without
    # atomic reference counting
    mpk = _borrow(mpk)
    spk = _borrow(spk)
    mdl = _unpack_model(mpk, m)
    rho0, v0, vc, t_a = _unpack_segment(spk, m)

    codes = np.zeros(C_FLAGS + m, dtype=np.int64)
    o_blo, o_bhi, o_mlo, o_mhi, o_tlo, o_thi, o_beta, o_room, o_size = _out_layout(nz, m)
    out = np.zeros(o_size)
    flags = codes[C_FLAGS:]
    z_out = out[0:nz]
    box_lo = out[o_blo : o_blo + nz]
    box_hi = out[o_bhi : o_bhi + nz]
    mar_lo = out[o_mlo : o_mlo + m]
    mar_hi = out[o_mhi : o_mhi + m]
    ten_lo = out[o_tlo : o_tlo + m]
    ten_hi = out[o_thi : o_thi + m]

    slack = _slack_cables(taut, m)
    ns = slack.size

    rlo = carray(_sf(m), m)
    rhi = carray(_sf(m), m)
    vlo = carray(_sf(m), m)
    vhi = carray(_sf(m), m)
    _winch_enclosure(spk, m, s_lo, s_hi, rlo, rhi, vlo, vhi)
    rho_mid = _length_at(rho0, v0, vc, t_a, 0.5 * (s_lo + s_hi))
    if guess.size == nz:
        z, ok, chord = _newton(mdl, taut, rho_mid, guess, yprev, have_y)
    else:
        z, ok, chord = _newton(mdl, taut, rho_mid, _tensions_guess(mdl, taut, guess), yprev, have_y)
    codes[C_CHORD] = 1 if chord else 0
    z_out[:] = z
    if not ok:
        codes[C_FAILURE] = _NEWTON_FAILED
        return codes, out
    # Krawczyk
    reslo = carray(_sf(nz), nz)
    reshi = carray(_sf(nz), nz)
    sqlo = carray(_sf(n), n)
    sqhi = carray(_sf(n), n)
    _system_residual_interval(mdl, taut, z, rlo, rhi, reslo, reshi, sqlo, sqhi)
    jz = carray(_sf(nz * nz), (nz, nz))
    _system_jacobian_float_into(mdl, taut, z, jz)
    y = carray(_sf(nz * nz), (nz, nz))
    ok = _inverse_into(jz, y)
    if not ok:
        codes[C_FAILURE] = _SINGULAR_JACOBIAN
        return codes, out
    ynext[:, :] = y
    codes[C_Y_WRITTEN] = 1
    dlo = carray(_sf(nz), nz)
    dhi = carray(_sf(nz), nz)
    if s_hi == s_lo:
        _mv_point(y, reslo, reshi, dlo, dhi)
    # the point time s_m: rho, V and the residual F(z, s_m)
    s_m = 0.5 * (s_lo + s_hi)
    rmlo = carray(_sf(m), m)
    rmhi = carray(_sf(m), m)
    vmlo = carray(_sf(m), m)
    vmhi = carray(_sf(m), m)
    _winch_enclosure(spk, m, s_m, s_m, rmlo, rmhi, vmlo, vmhi)
    resmlo = carray(_sf(nz), nz)
    resmhi = carray(_sf(nz), nz)
    # the same z: only the cable rows depend on rho (the rigidity and statics rows copied)
    for i in range(nz):
        resmlo[i] = reslo[i]
        resmhi[i] = reshi[i]
    _residual_lengths(taut, sqlo, sqhi, rmlo, rmhi, resmlo, resmhi)
    xlo = carray(_sf(nz), nz)
    xhi = carray(_sf(nz), nz)
    jlo = carray(_sf(nz * nz), (nz, nz))
    jhi = carray(_sf(nz * nz), (nz, nz))
    clo = carray(_sf(nz * nz), (nz, nz))
    chi = carray(_sf(nz * nz), (nz, nz))
    cpre = carray(_sf(5 * nz * nz), (5, nz, nz))
    if s_hi > s_lo:  # the moving centre z + v (s - s_m)
        v = carray(_sf(nz), nz)
        plo = carray(_sf(nz), nz)
        phi = carray(_sf(nz), nz)
        _moving_residual(mdl, taut, z, y, rlo, rhi, vlo, vhi, resmlo, resmhi, s_lo, s_hi, v, plo, phi,
                         jlo, jhi, dlo, dhi)
        certified = _krawczyk_moving(mdl, taut, z, y, dlo, dhi, plo, phi, inflation, xlo, xhi, jlo, jhi, clo,
                                     chi, cpre)
    else:
        certified = _krawczyk(mdl, taut, z, y, dlo, dhi, inflation, xlo, xhi, jlo, jhi, clo, chi, cpre)
    if not certified:
        codes[C_FAILURE] = _KRAWCZYK_FAILED
        return codes, out
    box_lo[:] = xlo
    box_hi[:] = xhi

    # slack margins: naive, then refined where one reaches 0
    geometric = _FEAS
    if ns > 0:
        codes[C_REFINED], geometric = _slack_margins(
            mdl, spk, taut, slack, inflation,
            z, y, xlo, xhi, jlo, jhi, clo, chi, cpre, rlo, rhi, vlo, vhi,
            rmlo, rmhi, vmlo, vmhi, resmlo, resmhi, s_lo, s_hi, mar_lo, mar_hi, flags,
        )

    # statics; tau_j = lambda_j (|A_j B_j(X)| n rho_j)
    bt_lo = carray(_sf(n * 3), (n, 3))
    bt_hi = carray(_sf(n * 3), (n, 3))
    if n == 6:
        lam_lo = carray(_sf(6), 6)
        lam_hi = carray(_sf(6), 6)
        # B_j(X) of the taut cables once, for the statics and the tensions
        _attach(mdl.aff_m, mdl.aff_r, taut, xlo, xhi, False, mdl.exit_pts, bt_lo, bt_hi, False)
        st, pivot, beta = _solve_tensions(mdl, taut, xlo, xhi, method, lam_lo, lam_hi, bt_lo, bt_hi, True)
        out[o_beta] = beta
        codes[C_STATICS] = st
        codes[C_PIVOT] = pivot
        if st == _ST_OK and s_hi > s_lo:
            low = False
            for r in range(6):
                if not lam_lo[r] > 0.0:
                    low = True
            if low:
                _tensions_in_time(
                    mdl, taut, inflation,
                    z, y, xlo, xhi, jlo, jhi, clo, chi, cpre, rlo, rhi, vlo, vhi, resmlo, resmhi,
                    s_lo, s_hi, method, lam_lo, lam_hi,
                )
        if st == _ST_OK:
            static = _sign_flags(lam_lo, lam_hi, taut, flags)
            _tensions_into(mdl, taut, xlo, xhi, lam_lo, lam_hi, rlo, rhi, ten_lo, ten_hi, bt_lo, bt_hi, True)
        else:
            static = _UNC
    else:  # lambda from the box (II-E: no separate statics)
        static = _sign_flags(xlo[12:], xhi[12:], taut, flags)
        _tensions_into(mdl, taut, xlo, xhi, xlo[12:], xhi[12:], rlo, rhi, ten_lo, ten_hi, bt_lo, bt_hi, False)
    if geometric == _FEAS and static == _FEAS:
        status = _FEAS
    elif geometric == _UNF or static == _UNF:
        status = _UNF
    else:
        status = _UNC
    if status == _UNC and static == _FEAS and _near_taut(slack, flags, mar_lo, mar_hi, near_taut):
        status = _NEAR
        geometric = _NEAR
    codes[C_GEOMETRIC] = geometric
    codes[C_STATIC] = static
    codes[C_STATUS] = status
    out[o_room] = _room(mar_lo, mar_hi, ten_lo, ten_hi)
    return codes, out


@njit(cache=True)
def _near_taut(slack, flags, mar_lo, mar_hi, near_taut):
    """The NEAR_TAUT test of the margins (``verdict.near_taut_margins``, the one the reference
    applies; the same answer, tested): some slack cable straddles (flags 2) and every
    straddling one has its margin enclosure [mar_lo, mar_hi] (by cable) inside
    [-near_taut, near_taut] (a NaN bound fails).  For the kernel's verdict that is UNCERTAIN
    with FEASIBLE statics."""
    near = False
    for r in range(slack.size):
        k = slack[r]
        if flags[k] == 2:
            near = True
            if not (-near_taut <= mar_lo[k] and mar_hi[k] <= near_taut):
                return False
    return near


# ---------------------------------------------------------------- II-E: fewer than 6 taut cables
# The combined system (statics.py) in z = (x, lambda), 12 + n unknowns:
# rows 0..6 rigidity (4), rows 6..6+n cables (5), rows 6+n..12+n  H(x) lambda - w(x).

# the non-zero entries of -skew(v) - n_q skew(M g), skew(v) = [[0, -v2, v1], [v2, 0, -v0],
# [-v1, v0, 0]]: (row, column, sign, component of v and of M g)
_SKEW = np.array(
    [[0, 1, 1, 2], [0, 2, -1, 1], [1, 0, -1, 2], [1, 2, 1, 0], [2, 0, 1, 1], [2, 1, -1, 0]], dtype=np.int64
)


@njit(cache=True)
def _model_mids(mdl, com_mid, wt_mid):
    """The float midpoints of n_q (4,) and M g (3,) for the float combined system."""
    com_lo, com_hi, wt_lo, wt_hi = mdl.com_lo, mdl.com_hi, mdl.wt_lo, mdl.wt_hi
    for q in range(4):
        com_mid[q] = 0.5 * (com_lo[q] + com_hi[q])
    for c in range(3):
        wt_mid[c] = 0.5 * (wt_lo[c] + wt_hi[c])


@njit(cache=True)
def _statics_float_into(mdl, taut, z, f):
    """statics.combined_residual's last 6 rows (float) into f[6 + n:]."""
    aff_mid, exit_pts = mdl.aff_mid, mdl.exit_pts
    n = taut.size
    com_mid = carray(_sf(4), 4)
    wt_mid = carray(_sf(3), 3)
    _model_mids(mdl, com_mid, wt_mid)
    x = z[:12]
    cc = carray(_szf(3), 3)
    for c in range(3):
        for q in range(4):
            cc[c] += com_mid[q] * x[3 * q + c]
    for c in range(3):
        f[6 + n + c] = wt_mid[c]  # - w = + M g
        i = (c + 1) % 3
        j = (c + 2) % 3
        f[9 + n + c] = -(wt_mid[i] * cc[j] - wt_mid[j] * cc[i])
    b = carray(_sf(3), 3)
    for r in range(n):
        k = taut[r]
        lam = z[12 + r]
        for c in range(3):
            s = 0.0
            for q in range(4):
                s += aff_mid[k, q] * x[3 * q + c]
            b[c] = s
        for c in range(3):
            i = (c + 1) % 3
            j = (c + 2) % 3
            f[6 + n + c] += lam * (exit_pts[k, c] - b[c])
            f[9 + n + c] += lam * (b[i] * exit_pts[k, j] - b[j] * exit_pts[k, i])


@njit(cache=True, inline="always")
def _system_residual_float_into(mdl, taut, z, rho, f):
    """The system's residual (float) into f (:func:`_system_size` (n),): the geometric rows
    (kinematics.geometric_residual), and for n < 6 the statics rows (statics.combined_residual)."""
    _residual_float_into(mdl, taut, z, rho, f)
    if taut.size < 6:
        _statics_float_into(mdl, taut, z, f)


@njit(cache=True, inline="always")
def _system_jacobian_float_into(mdl, taut, z, jac):
    """The system's Jacobian (float) into jac (nz, nz): kinematics.geometric_jacobian, and for
    n < 6 the statics rows and the lambda columns (statics.combined_jacobian)."""
    _jacobian_float_into(mdl, taut, z, jac)
    if taut.size < 6:
        _statics_jacobian_float_into(mdl, taut, z, jac)


@njit(cache=True)
def _statics_jacobian_float_into(mdl, taut, z, jac):
    """statics.combined_jacobian's statics rows (float) into jac[6 + n:] (12 + n, 12 + n;
    the geometric rows written, every other entry 0): d(H lambda - w)/dx = [-mu_q I ;
    -[Q_q]x - n_q [M g]x] per point q (mu_q = sum_j a_jq lambda_j, Q_q = sum_j a_jq lambda_j
    A_j) and d/d lambda = H(x)."""
    aff_mid, exit_pts = mdl.aff_mid, mdl.exit_pts
    n = taut.size
    com_mid = carray(_sf(4), 4)
    wt_mid = carray(_sf(3), 3)
    _model_mids(mdl, com_mid, wt_mid)
    b = carray(_sf(3), 3)
    for q in range(4):
        mu = 0.0
        qv = np.zeros(3)
        for r in range(n):
            k = taut[r]
            al = aff_mid[k, q] * z[12 + r]
            mu += al
            for c in range(3):
                qv[c] += al * exit_pts[k, c]
        for c in range(3):
            jac[6 + n + c, 3 * q + c] = -mu
        # -skew(Q) - n_q skew(M g); skew(v) = [[0, -v2, v1], [v2, 0, -v0], [-v1, v0, 0]]
        cq = com_mid[q]
        jac[9 + n, 3 * q + 1] = qv[2] + cq * wt_mid[2]
        jac[9 + n, 3 * q + 2] = -qv[1] - cq * wt_mid[1]
        jac[10 + n, 3 * q + 0] = -qv[2] - cq * wt_mid[2]
        jac[10 + n, 3 * q + 2] = qv[0] + cq * wt_mid[0]
        jac[11 + n, 3 * q + 0] = qv[1] + cq * wt_mid[1]
        jac[11 + n, 3 * q + 1] = -qv[0] - cq * wt_mid[0]
    for r in range(n):
        k = taut[r]
        for c in range(3):
            s = 0.0
            for q in range(4):
                s += aff_mid[k, q] * z[3 * q + c]
            b[c] = s
        for c in range(3):
            i = (c + 1) % 3
            j = (c + 2) % 3
            jac[6 + n + c, 12 + r] = exit_pts[k, c] - b[c]
            jac[9 + n + c, 12 + r] = b[i] * exit_pts[k, j] - b[j] * exit_pts[k, i]


@njit(cache=True)
def _tensions_guess(mdl, taut, x):
    """Float least-squares lambda (n,) at the pose x (statics.tensions_float; normal
    equations, an approximation only: Newton's starting point)."""
    n = taut.size
    z = np.zeros(12 + n)
    z[:12] = x[:12]
    jac = carray(_sf((12 + n) * (12 + n)), (12 + n, 12 + n))
    _system_jacobian_float_into(mdl, taut, z, jac)
    f = carray(_szf(12 + n), 12 + n)
    _statics_float_into(mdl, taut, z, f)  # = w at lambda = 0
    hth = carray(_sf(n * n), (n, n))
    htw = carray(_sf(n), n)
    for a in range(n):
        s = 0.0
        for r in range(6):
            s += jac[6 + n + r, 12 + a] * f[6 + n + r]
        htw[a] = -s
        for c in range(n):
            s = 0.0
            for r in range(6):
                s += jac[6 + n + r, 12 + a] * jac[6 + n + r, 12 + c]
            hth[a, c] = s
    piv = carray(_si(n), n)
    if _lu_into(hth, piv):
        _lu_solve_into(hth, piv, htw)
        for r in range(n):
            z[12 + r] = htw[r]
    return z


@njit(cache=True)
def _com_interval(mdl, xlo, xhi, clo, chi):
    """C = sum_q n_q X_q (3,), term by term with outward rounding."""
    com_lo, com_hi = mdl.com_lo, mdl.com_hi
    for c in range(3):
        slo = 0.0
        shi = 0.0
        for q in range(4):
            lo, hi = _mul(com_lo[q], com_hi[q], xlo[3 * q + c], xhi[3 * q + c])
            slo = _down(slo + lo)
            shi = _up(shi + hi)
        clo[c] = slo
        chi[c] = shi


@njit(cache=True)
def _statics_residual_interval(mdl, taut, z, olo, ohi):
    """H(x) lambda - w(x) at the float point z = (x, lambda) (affine coefficients and
    mass are intervals) into olo[6 + n:], ohi[6 + n:]."""
    exit_pts, wt_lo, wt_hi = mdl.exit_pts, mdl.wt_lo, mdl.wt_hi
    n = taut.size
    blo = carray(_sf(n * 3), (n, 3))
    bhi = carray(_sf(n * 3), (n, 3))
    _attach(mdl.aff_m, mdl.aff_r, taut, z, z, True, exit_pts, blo, bhi, False)
    cl = carray(_sf(3), 3)
    ch = carray(_sf(3), 3)
    _com_interval(mdl, z, z, cl, ch)
    mlo = carray(_sf(3), 3)
    mhi = carray(_sf(3), 3)
    _cross_iv(wt_lo, wt_hi, cl, ch, mlo, mhi)
    for c in range(3):
        olo[6 + n + c] = wt_lo[c]
        ohi[6 + n + c] = wt_hi[c]
        olo[9 + n + c] = -mhi[c]
        ohi[9 + n + c] = -mlo[c]
    a = carray(_sf(3), 3)
    crlo = carray(_sf(3), 3)
    crhi = carray(_sf(3), 3)
    for r in range(n):
        k = taut[r]
        lam = z[12 + r]
        for c in range(3):
            a[c] = exit_pts[k, c]
        _cross_iv(blo[r], bhi[r], a, a, crlo, crhi)
        for c in range(3):
            lo, hi = _mul(lam, lam, _down(a[c] - bhi[r, c]), _up(a[c] - blo[r, c]))
            olo[6 + n + c] = _down(olo[6 + n + c] + lo)
            ohi[6 + n + c] = _up(ohi[6 + n + c] + hi)
            lo, hi = _mul(lam, lam, crlo[c], crhi[c])
            olo[9 + n + c] = _down(olo[9 + n + c] + lo)
            ohi[9 + n + c] = _up(ohi[9 + n + c] + hi)


@njit(cache=True, inline="always")
def _system_residual_interval(mdl, taut, z, rlo, rhi, olo, ohi, sqlo, sqhi):
    """The system's residual at the float point z for rho in [rlo, rhi] into olo, ohi (nz,):
    geometric_residual_interval, and for n < 6 statics.combined_residual_interval's
    statics rows; sqlo, sqhi as :func:`_residual_interval`."""
    _residual_interval(mdl, taut, z, rlo, rhi, olo, ohi, sqlo, sqhi)
    if taut.size < 6:
        _statics_residual_interval(mdl, taut, z, olo, ohi)


@njit(cache=True, inline="always")
def _system_jacobian_interval(mdl, taut, zlo, zhi, jlo, jhi):
    """The system's Jacobian over the box [zlo, zhi] (nz,) into jlo, jhi (nz, nz):
    geometric_jacobian_interval, and for n < 6 statics.combined_jacobian_interval's
    statics rows and lambda columns."""
    _jacobian_interval(mdl, taut, zlo, zhi, jlo, jhi)
    if taut.size < 6:
        _statics_jacobian_interval(mdl, taut, zlo, zhi, jlo, jhi)


@njit(cache=True)
def _statics_jacobian_interval(mdl, taut, zlo, zhi, jlo, jhi):
    """statics.combined_jacobian_interval's statics rows over the box [zlo, zhi] (12 + n,)
    into jlo[6 + n:], jhi[6 + n:] (the geometric rows written, every other entry 0); the
    float version's formulas (:func:`_statics_jacobian_float_into`) in interval arithmetic,
    sums term by term with outward rounding."""
    aff_lo, aff_hi, exit_pts, com_lo, com_hi = mdl.aff_lo, mdl.aff_hi, mdl.exit_pts, mdl.com_lo, mdl.com_hi
    wt_lo, wt_hi = mdl.wt_lo, mdl.wt_hi
    n = taut.size
    qlo = carray(_sf(3), 3)
    qhi = carray(_sf(3), 3)
    for q in range(4):
        mlo = 0.0
        mhi = 0.0
        qlo[:] = 0.0
        qhi[:] = 0.0
        for r in range(n):
            k = taut[r]
            alo, ahi = _mul(aff_lo[k, q], aff_hi[k, q], zlo[12 + r], zhi[12 + r])
            mlo = _down(mlo + alo)
            mhi = _up(mhi + ahi)
            for c in range(3):
                e = exit_pts[k, c]
                lo, hi = _mul(alo, ahi, e, e)
                qlo[c] = _down(qlo[c] + lo)
                qhi[c] = _up(qhi[c] + hi)
        for c in range(3):
            jlo[6 + n + c, 3 * q + c] = -mhi
            jhi[6 + n + c, 3 * q + c] = -mlo
        # -skew(Q_q) - n_q skew(M g): entry (row, column, sign, component)
        for e6 in range(6):
            row = _SKEW[e6, 0]
            col = _SKEW[e6, 1]
            comp = _SKEW[e6, 3]
            lo, hi = _mul(com_lo[q], com_hi[q], wt_lo[comp], wt_hi[comp])
            slo = _down(qlo[comp] + lo)
            shi = _up(qhi[comp] + hi)
            if _SKEW[e6, 2] > 0:
                jlo[9 + n + row, 3 * q + col] = slo
                jhi[9 + n + row, 3 * q + col] = shi
            else:
                jlo[9 + n + row, 3 * q + col] = -shi
                jhi[9 + n + row, 3 * q + col] = -slo
    blo = carray(_sf(n * 3), (n, 3))
    bhi = carray(_sf(n * 3), (n, 3))
    _attach(mdl.aff_m, mdl.aff_r, taut, zlo, zhi, False, exit_pts, blo, bhi, False)
    a = carray(_sf(3), 3)
    crlo = carray(_sf(3), 3)
    crhi = carray(_sf(3), 3)
    for r in range(n):
        k = taut[r]
        for c in range(3):
            a[c] = exit_pts[k, c]
        _cross_iv(blo[r], bhi[r], a, a, crlo, crhi)
        for c in range(3):
            jlo[6 + n + c, 12 + r] = _down(a[c] - bhi[r, c])
            jhi[6 + n + c, 12 + r] = _up(a[c] - blo[r, c])
            jlo[9 + n + c, 12 + r] = crlo[c]
            jhi[9 + n + c, 12 + r] = crhi[c]


# ---------------------------------------------------------------- Python front end

# the kernel's codes are the values of verdict.Failure (the constants above are frozen into
# numba's cache with this file; a change of Failure alone must not go unnoticed)
for _code, _failure in (
    (_OK, Failure.NONE), (_NEWTON_FAILED, Failure.NEWTON_FAILED), (_SINGULAR_JACOBIAN, Failure.SINGULAR_JACOBIAN),
    (_KRAWCZYK_FAILED, Failure.KRAWCZYK_FAILED), (_ST_MID_SINGULAR, Failure.STATICS_SINGULAR),
    (_ST_PIVOT, Failure.STATICS_PIVOT), (_ST_NOT_CONTRACTING, Failure.STATICS_NOT_CONTRACTING),
    (_ST_EMPTY, Failure.STATICS_EMPTY),
):
    if _code != int(_failure):
        raise ImportError(f"fastcert: kernel code {_code} is not Failure.{_failure.name} = {int(_failure)}")


def pack_model(model: Model) -> np.ndarray:
    """The model's constants as one float64 array in :func:`model_layout`
    (what :class:`~cdpr_monitor.workspace.Data` keeps for the kernel)."""
    m = model.n_cables
    a_lo, a_hi, a_mid, e, d_lo, d_hi, d_mid, c_lo, c_hi, w_lo, w_hi, a_m, a_r, size = model_layout(m)
    pack = np.empty(size, dtype=np.float64)
    pack[a_lo:a_hi] = model.affine.lo.ravel()
    pack[a_hi:a_mid] = model.affine.hi.ravel()
    pack[a_mid:e] = np.asarray(model.affine_mid).ravel()
    pack[e:d_lo] = np.asarray(model.exit_points).ravel()
    pack[d_lo:d_hi] = model.d2.lo
    pack[d_hi:d_mid] = model.d2.hi
    pack[d_mid:c_lo] = np.asarray(model.d2_mid)
    pack[c_lo:c_hi] = model.com_affine.lo
    pack[c_hi:w_lo] = model.com_affine.hi
    # M g: a zero gravity component gives the exact product 0 (the reference's
    # enclosure [-2**-1074, 2**-1074] of it would only bring subnormal arithmetic)
    zero_g = np.asarray(model.gravity) == 0.0
    pack[w_lo:w_hi] = np.where(zero_g, 0.0, model.weight.lo)
    pack[w_hi:a_m] = np.where(zero_g, 0.0, model.weight.hi)
    _mid_rad_into(pack[a_lo:a_hi], pack[a_hi:a_mid], pack[a_m:a_r], pack[a_r:size])
    return pack  # writable, as the kernel was compiled for (do not modify it)


@lru_cache(maxsize=64)
def _layout(nz: int, m: int) -> OutLayout:
    return OutLayout(*out_layout(nz, m))


_EMPTY: tuple[int, ...] = ()
_STATUS = {int(s): s for s in Status}
_METHODS = {"gauss": 0, "krawczyk": 1}
_S_FEASIBLE = Status.FEASIBLE
_NO_FAILURE = Failure.NONE
_new_interval = Interval.__new__
_new_tuple = tuple.__new__
# the FEASIBLE verdict is built as a plain tuple of all its fields (namedtuple's _make,
# without the generated __new__'s frame: one per certification); its field count, checked:
if len(Verdict._fields) != 16:  # pragma: no cover (a new Verdict field needs the line below)
    raise ImportError("fastcert: Verdict has a new field; certify_configuration_fast builds it by position")


@lru_cache(maxsize=64)
def _out_slices(nz: int, m: int) -> tuple[slice, slice, slice, slice, slice, slice, int]:
    """:func:`_layout` as the slices of the box, margins and tensions bounds (lo, hi each)
    and the index of the room."""
    lay = _layout(nz, m)
    return (
        slice(lay.box_lo, lay.box_hi), slice(lay.box_hi, lay.margins_lo),
        slice(lay.margins_lo, lay.margins_hi), slice(lay.margins_hi, lay.tensions_lo),
        slice(lay.tensions_lo, lay.tensions_hi), slice(lay.tensions_hi, lay.beta), lay.room,
    )


def _interval(lo: np.ndarray, hi: np.ndarray) -> Interval:
    """An Interval of two float64 arrays of one shape (without the constructor's checks)."""
    iv = Interval.__new__(Interval)
    iv.lo = lo
    iv.hi = hi
    return iv


class Workspace(Protocol):
    """What the kernel reuses of a model from call to call (:class:`cdpr_monitor.workspace.Data`
    is the one implementation; declared here so that this module needs no import of it)."""

    model: Model
    preconditioners: dict[tuple[int, ...], np.ndarray]
    taut_arrays: dict[tuple[int, ...], np.ndarray]
    certifications: int

    @property
    def model_pack(self) -> np.ndarray:
        """The model's constants in :func:`model_layout` (:func:`pack_model`)."""


def _check_call(
    model: Model, data: Workspace, taut: tuple[int, ...], seg: WinchSegment, s_lo: float, s_hi: float,
    guess: np.ndarray, validate: bool,
) -> np.ndarray:
    """The checks that keep the compiled code inside its arrays; returns taut as int64."""
    if data.model is not model:
        raise ValueError(f"the workspace was built for model {data.model.name!r}, not for this one")
    m = model.n_cables
    if validate:
        seg.check(m)
    if seg.length.shape != (m,) or seg.velocity.shape != (m,) or seg.commanded.shape != (m,):
        raise ValueError(f"segment has {seg.length.shape[0]} cables, the model {m}")
    size = seg.packed.size
    if size != 3 * m + 1 and (size != 5 * m + 3 or not seg.bounded):
        raise ValueError(f"segment {seg.sequence}: measurement bounds for {(size - 3 * m - 3) / 2:g} cables, "
                         f"the model {m}")
    if not 0.0 <= s_lo <= s_hi <= seg.duration:
        raise ValueError(f"time offsets [{s_lo}, {s_hi}] outside [0, {seg.duration}]")
    n = len(taut)
    t = taut_array(data, taut)
    if len(guess) < 12:
        raise ValueError(f"guess has {len(guess)} values, need 12" + ("" if n == 6 else f" or {12 + n}"))
    return t


def taut_array(data: Workspace, taut: tuple[int, ...]) -> np.ndarray:
    """Configuration ``taut`` as the kernel's int64 array, kept in the workspace (built and checked
    once per configuration: ``ValueError`` unless its cables are distinct indices of the model)."""
    t = data.taut_arrays.get(taut)
    if t is None:
        m, n = data.model.n_cables, len(taut)
        if not (min(taut) >= 0 and max(taut) < m and len(set(taut)) == n):
            raise ValueError(f"configuration {taut}: cables must be {n} distinct indices in [0, {m})")
        t = np.array(taut, dtype=np.int64)
        if len(data.taut_arrays) < 4096:
            data.taut_arrays[taut] = t
    return t


def _keep_preconditioner(data: Workspace, taut: tuple[int, ...], had: bool, ynext: np.ndarray) -> None:
    prec = data.preconditioners
    if not had and len(prec) >= 512:
        prec.clear()
    prec[taut] = ynext


# long: the per-segment entry: argument checks, one kernel call and the Verdict built inline (each
# helper call is paid once per certification)
def certify_configuration_fast(
    model: Model,
    data: Workspace,
    taut: tuple[int, ...],
    seg: WinchSegment,
    s_lo: float,
    s_hi: float,
    guess: np.ndarray,
    inflation: float = TRACKER.default("krawczyk_inflation"),
    method: str = TRACKER_INTERNAL.default("method"),
    validate: bool = True,
    near_taut: float = 0.0,
) -> Verdict:
    """:func:`cdpr_monitor.certify.certify_configuration` with the compiled kernel
    (:func:`_kernel`), for configurations of 1 to 6 cables (fewer than 6: the combined
    system of 12 + n unknowns, II-E; ``method`` then has no statics to choose); more than
    6 are OVERCONSTRAINED (never certified), no cable raises ``ValueError``.

    ``data`` is the model's workspace (``Data(model)``).  ``validate=False`` skips
    :meth:`WinchSegment.check` (for callers that checked the segment already); the
    checks that keep the compiled code inside its arrays (workspace, number of
    cables, guess length, cable indices) are always made."""
    n = len(taut)
    if not 0 < n <= 6:
        if n == 0:
            raise ValueError("configuration (): no dominant cable")
        if data.model is not model:
            raise ValueError(f"the workspace was built for model {data.model.name!r}, not for this one")
        seg.check(model.n_cables)
        if not 0.0 <= s_lo <= s_hi <= seg.duration:
            raise ValueError(f"time offsets [{s_lo}, {s_hi}] outside [0, {seg.duration}]")
        data.certifications += 1
        return overconstrained_verdict(taut, s_lo, s_hi)
    meth = _METHODS.get(method)
    if meth is None:
        if n == 6:
            raise ValueError(f"unknown method {method!r}")
        meth = 0  # (no statics to choose for n < 6, as the reference)
    t = _check_call(model, data, taut, seg, s_lo, s_hi, guess, validate)
    m = model.n_cables
    nz = 12 if n == 6 else 12 + n
    data.certifications += 1
    g = guess if type(guess) is np.ndarray and guess.dtype == np.float64 else np.asarray(guess, dtype=np.float64)
    if len(g) != nz:
        g = g[:12] if n == 6 else np.ascontiguousarray(g[:12])
    yprev = data.preconditioners.get(taut)
    have_y = yprev is not None and yprev.shape[0] == nz
    ynext = np.empty((nz, nz))
    codes, out = _kernel(
        data.model_pack, seg.packed, m, t, float(s_lo), float(s_hi), g, float(inflation), meth,
        yprev if have_y else _no_preconditioner(nz), have_y, ynext, float(near_taut),
    )
    cl = codes.tolist()
    if cl[C_Y_WRITTEN]:
        _keep_preconditioner(data, taut, yprev is not None, ynext)
    return verdict_of(taut, s_lo, s_hi, cl, out, nz, m, near_taut)


def verdict_of(
    taut: tuple[int, ...], s_lo: float, s_hi: float, cl: list[int], out: np.ndarray, nz: int, m: int,
    near_taut: float,
) -> Verdict:
    """The :class:`~cdpr_monitor.verdict.Verdict` of one kernel call on [s_lo, s_hi] (s): its
    codes as a list ``cl`` and its float output ``out`` (:func:`out_layout` (nz, m); the box,
    margins and tensions are views of it, z a copy)."""
    code = cl[C_FAILURE]
    if code != _OK:
        return uncertain_verdict(taut, s_lo, s_hi, Failure(code), None if code == _NEWTON_FAILED else out[:nz].copy())
    # box, margins, tensions: Intervals of views of out (as _interval, inlined: per call)
    b_lo, b_hi, mg_lo, mg_hi, tn_lo, tn_hi, i_room = _out_slices(nz, m)
    box = _new_interval(Interval)
    box.lo = out[b_lo]
    box.hi = out[b_hi]
    margins = _new_interval(Interval)
    margins.lo = out[mg_lo]
    margins.hi = out[mg_hi]
    tensions = _new_interval(Interval)
    tensions.lo = out[tn_lo]
    tensions.hi = out[tn_hi]
    room = float(out[i_room])
    if cl[C_STATUS] == _FEAS:  # every sign decided: nothing violated or straddling, no reason
        f = _S_FEASIBLE
        return _new_tuple(Verdict, (
            f, f, f, taut, s_lo, s_hi, box, tensions, margins, _EMPTY, _EMPTY, "", out[:nz].copy(), room,
            _EMPTY, _NO_FAILURE,
        ))
    geometric = _STATUS[cl[C_GEOMETRIC]]
    static = _STATUS[cl[C_STATIC]]
    status = _STATUS[cl[C_STATUS]]
    flags = cl[C_FLAGS:]
    violated = tuple(c for c in range(m) if flags[c] == 1)
    straddling = tuple(c for c in range(m) if flags[c] == 2)
    near: tuple[int, ...] = ()
    st = cl[C_STATICS]
    if status == Status.NEAR_TAUT:
        near = straddling
        failure = Failure.NEAR_TAUT
        reason = near_taut_reason(near, near_taut)
    elif st != _ST_OK:
        failure = Failure(st)
        if st == _ST_PIVOT:
            reason = failure_reason(failure, pivot=cl[C_PIVOT])
        elif st == _ST_NOT_CONTRACTING:
            reason = failure_reason(failure, beta=float(out[_layout(nz, m).beta]))
        else:
            reason = failure_reason(failure)
    else:
        failure = Failure.SIGNS
        reason = signs_reason(geometric, static)
    return Verdict(
        status, geometric, static, taut, s_lo, s_hi, box, tensions, margins,
        violated, straddling, reason, out[:nz].copy(), room, near, failure,
    )


@lru_cache(maxsize=8)
def _no_preconditioner(nz: int) -> np.ndarray:
    """The (nz, nz) array passed as ``yprev`` when there is none (never read)."""
    return np.zeros((nz, nz))


def warm_up() -> None:
    """Compile (or load from the cache) the kernel now, on small synthetic calls (6 and 5
    cables, with and without a preconditioner: one compiled specialization)."""
    m = 8
    rng = np.random.default_rng(0)
    mpk = rng.uniform(0.1, 1.0, model_layout(m)[-1])
    r0, _, _, ta, size = segment_layout(m)
    spk = np.zeros(size)
    spk[r0 : r0 + m] = 5.0
    spk[ta] = 0.005
    spk.setflags(write=False)  # as WinchSegment.packed (numba types read-only arrays apart)
    y = np.eye(12)
    _kernel(mpk, spk, m, np.arange(6, dtype=np.int64), 0.0, 0.0, np.ones(12), 2.0, 0, y, False, y.copy(), 0.0)
    _kernel(mpk, spk, m, np.arange(6, dtype=np.int64), 0.0, 0.0, np.ones(12), 2.0, 0, y, True, y.copy(), 0.0)
    y5 = np.eye(17)
    for s_hi, have in ((0.0, False), (1e-3, True)):
        _kernel(mpk, spk, m, np.arange(5, dtype=np.int64), 0.0, s_hi, np.ones(12), 2.0, 0, y5, have, y5.copy(), 0.0)
