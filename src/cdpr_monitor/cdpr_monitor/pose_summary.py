"""What a CableState publishes of a certified box of the 12 unknowns: the mid pose (display only,
not certified) and the certified half-widths of the platform origin's position.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from .interval import _ETA, _U, _gamma
from .kinematics import pose_from_unknowns
from .kinematics import quaternion_of as _quaternion_of
from .model import Model

#: Rotation matrices as 9 floats, row by row.
Rotation9 = tuple[float, float, float, float, float, float, float, float, float]

_POLAR_STEPS = 8  # Newton steps of the polar decomposition at most (3 go from 1e-3 to 1e-16)


def _polar_factor(a: float, b: float, c: float, d: float, e: float, f: float, g: float, h: float,
                  i: float) -> tuple[bool, float, float, float, float, float, float, float, float, float]:
    """The orthogonal factor of the polar decomposition of [[a, b, c], [d, e, f], [g, h, i]] by
    Newton's iteration ``R <- (R + R^-T) / 2`` (quadratic convergence; ``R^-T`` = cofactors /
    det), row by row after a True, or False (and the matrix reached) where det <= 0 or it does not
    converge in :data:`_POLAR_STEPS` steps.  Plain Python that numba also compiles (the
    compiled summary, :func:`_summary_floats`): the same floats either way."""
    for _ in range(_POLAR_STEPS):
        # cofactors of [[a, b, c], [d, e, f], [g, h, i]]: R^-T = cof / det
        ca, cb, cc = e * i - f * h, f * g - d * i, d * h - e * g
        cd, ce, cf = c * h - b * i, a * i - c * g, b * g - a * h
        cg, ch, ci = b * f - c * e, c * d - a * f, a * e - b * d
        det = a * ca + b * cb + c * cc
        if not det > 0.0:
            return False, a, b, c, d, e, f, g, h, i
        k = 0.5 / det
        na, nb, nc = 0.5 * a + k * ca, 0.5 * b + k * cb, 0.5 * c + k * cc
        nd, ne, nf = 0.5 * d + k * cd, 0.5 * e + k * ce, 0.5 * f + k * cf
        ng, nh, ni = 0.5 * g + k * cg, 0.5 * h + k * ch, 0.5 * i + k * ci
        step = abs(na - a)  # the largest change, as Python's max (the first unless a later is larger)
        for v in (abs(nb - b), abs(nc - c), abs(nd - d), abs(ne - e), abs(nf - f), abs(ng - g), abs(nh - h),
                  abs(ni - i)):
            if v > step:
                step = v
        a, b, c, d, e, f, g, h, i = na, nb, nc, nd, ne, nf, ng, nh, ni
        if step <= 1e-8:  # the error after a step is about half the square of the step before
            return True, a, b, c, d, e, f, g, h, i
    return False, a, b, c, d, e, f, g, h, i


def _nearest_rotation(m: Rotation9) -> Rotation9 | None:
    """The rotation nearest (Frobenius) to the 3x3 matrix ``m`` (9 floats, row by row): the
    orthogonal factor of its polar decomposition (:func:`_polar_factor`), what
    ``kinematics.pose_from_unknowns`` gets from an SVD.  None where ``m`` is not close to a
    rotation (det <= 0 or no convergence): the caller then takes the SVD."""
    ok, a, b, c, d, e, f, g, h, i = _polar_factor(*m)
    return (a, b, c, d, e, f, g, h, i) if ok else None


class MidPose(NamedTuple):
    """The mid pose of a certified box (reporting only, not certified): platform frame origin
    (m, world) and its rotation (9 floats, row by row) and unit quaternion (x, y, z, w)."""

    position: tuple[float, float, float]
    rotation: Rotation9
    quaternion: tuple[float, float, float, float]

    def rotation_matrix(self) -> np.ndarray:
        """The rotation (3, 3), platform to world."""
        return np.array(self.rotation, dtype=np.float64).reshape(3, 3)


class BoxSummary(NamedTuple):
    """What a CableState publishes of a certified box of the 12 unknowns (m, world)."""

    mid: MidPose  # the mid pose of the box (display)
    position_half_width: tuple[float, float, float]  # certified, m
    half_width: np.ndarray  # (12,) Interval.rad() of the box, m


_K = 4  # reference points: the length of the sums of the platform origin
_G_POINT = _gamma(_K) * (1.0 + 4 * _U)  # interval.matmul's constants for a length-4 product
_G1 = 1.0 + _gamma(_K) + 4 * _U
_G_ADD = 1.0 + 4 * _U
_K_ETA = _K * _ETA


class BoxSummarizer:
    """The mid pose, the certified half-widths of the platform origin's position and the
    half-widths of a box of unknowns, for one model, in plain Python floats.

    Same results as ``kinematics.pose_from_unknowns(model, box.mid())`` (rotation to rounding)
    and ``kinematics.position_box(model, box).rad()`` (to a few ulps: the same midpoint-radius
    enclosure of :func:`cdpr_monitor.interval.matmul` with Rump's bound, valid for any
    summation order, the sums taken left to right here), without their numpy calls and SVD on
    3- and 4-vectors (about 60 us per segment before)."""

    def __init__(self, model: Model) -> None:
        self.model = model
        om, orad = model.origin_affine.mid_rad()
        self._o = tuple(om.tolist())  # midpoints of the origin's affine coefficients
        self._o_rad = tuple(orad.tolist())
        self._o_mid = tuple(model.origin_affine_mid.tolist())  # what pose_from_unknowns uses
        self._rot_map = tuple(tuple(row) for row in model.rotation_map.tolist())
        self._mid = np.empty(12)  # summary()'s work arrays (one summarizer per thread)
        self._d = np.empty((2, 12))
        # the compiled summary's constants (_summary_floats) and output
        self._c = np.array([*self._o_mid, *self._o, *self._o_rad, *model.rotation_map.reshape(12).tolist()],
                           dtype=np.float64)
        self._out = np.empty(_OUT)

    def summary(self, box: Any) -> BoxSummary:
        """Of the first 12 entries of ``box`` (a 5-cable verdict's box carries the multipliers
        of its combined system after them): the compiled :func:`_summary_floats` where numba is
        installed (the same floats as :meth:`summary_py`, about a tenth of its cost), else
        :meth:`summary_py`."""
        f = _compiled.function()
        if f is not None and f(box.lo, box.hi, self._c, self._out):
            v = self._out.tolist()
            mid = MidPose((v[0], v[1], v[2]), (v[3], v[4], v[5], v[6], v[7], v[8], v[9], v[10], v[11]),
                          (v[12], v[13], v[14], v[15]))
            return BoxSummary(mid, (v[16], v[17], v[18]), self._out[19:31].copy())
        return self.summary_py(box)

    def summary_py(self, box: Any) -> BoxSummary:
        """:meth:`summary` in Python (the reference, and the path of a box far from a rotation)."""
        lo, hi = box.lo[:12], box.hi[:12]
        # box.mid_rad() (the same floats; np.clip costs more than the rest together), into the
        # summarizer's own arrays (no temporaries: a third of the cost of these numpy calls)
        mid, d = self._mid, self._d
        np.add(lo, hi, out=mid)
        np.multiply(mid, 0.5, out=mid)
        np.maximum(mid, lo, out=mid)
        np.minimum(mid, hi, out=mid)
        np.subtract(mid, lo, out=d[0])
        np.subtract(hi, mid, out=d[1])
        np.nextafter(d, math.inf, out=d)
        rad = np.maximum(d[0], d[1])  # a new array: the summary keeps it
        x = mid.tolist()
        r = rad.tolist()
        return BoxSummary(self.mid_pose(x), self.position_half_width(x, r), rad)

    def mid_pose(self, x: list[float]) -> MidPose:
        """The pose of the unknowns ``x`` (12 floats): origin ``origin_affine_mid . X`` and the
        rotation nearest to ``rotation_map . (X - mean X)`` transposed."""
        o0, o1, o2, o3 = self._o_mid
        x0, y0, z0, x1, y1, z1, x2, y2, z2, x3, y3, z3 = x
        position = (o0 * x0 + o1 * x1 + o2 * x2 + o3 * x3, o0 * y0 + o1 * y1 + o2 * y2 + o3 * y3,
                    o0 * z0 + o1 * z1 + o2 * z2 + o3 * z3)
        mx, my, mz = (x0 + x1 + x2 + x3) / 4.0, (y0 + y1 + y2 + y3) / 4.0, (z0 + z1 + z2 + z3) / 4.0
        cols = ((x0 - mx, x1 - mx, x2 - mx, x3 - mx), (y0 - my, y1 - my, y2 - my, y3 - my),
                (z0 - mz, z1 - mz, z2 - mz, z3 - mz))
        # R[a][b] = (rotation_map @ (X - mean))[b][a]
        m = tuple(r0 * c0 + r1 * c1 + r2 * c2 + r3 * c3 for c0, c1, c2, c3 in cols
                  for r0, r1, r2, r3 in self._rot_map)
        rot = _nearest_rotation(m)
        if rot is None:  # far from a rotation (not seen on certified boxes): the SVD
            p, rm = pose_from_unknowns(self.model, np.asarray(x, dtype=np.float64))
            rot = tuple(rm.reshape(9).tolist())
            position = tuple(p.tolist())
        assert rot is not None
        return MidPose(position, rot, _quaternion_of(*rot))

    def position_half_width(self, x: list[float], r: list[float]) -> tuple[float, float, float]:
        """``position_box(model, box).rad()`` of the box with midpoints ``x`` and radii ``r``
        (``box.mid_rad()``, 12 floats each): the radius of :meth:`position_box` about its own
        midpoint (m, per world axis)."""
        nd, inf = math.nextafter, math.inf
        lo, hi = self.position_box(x, r)
        out = []
        for j in range(3):
            mid = min(max(0.5 * (lo[j] + hi[j]), lo[j]), hi[j])
            out.append(max(nd(mid - lo[j], inf), nd(hi[j] - mid, inf)))
        return (out[0], out[1], out[2])

    def position_box(self, x: list[float], r: list[float]) -> tuple[list[float], list[float]]:
        """Lower and upper bounds (m, world axes) of the platform origin over the box with
        midpoints ``x`` and radii ``r`` (12 floats each): ``<oM xM, |oM| xR + oR (|xM| + xR)>``
        for the origin's coefficients ``<oM, oR>``, plus the rounding bound of ``oM xM``, each
        step rounded outward (:func:`cdpr_monitor.interval.matmul`)."""
        nd, inf = math.nextafter, math.inf
        o0, o1, o2, o3 = self._o
        a0, a1, a2, a3 = abs(o0), abs(o1), abs(o2), abs(o3)
        s0, s1, s2, s3 = self._o_rad
        lo: list[float] = []
        hi: list[float] = []
        for j in range(3):
            m0, m1, m2, m3 = x[j], x[3 + j], x[6 + j], x[9 + j]
            r0, r1, r2, r3 = r[j], r[3 + j], r[6 + j], r[9 + j]
            b0, b1, b2, b3 = abs(m0), abs(m1), abs(m2), abs(m3)
            c = o0 * m0 + o1 * m1 + o2 * m2 + o3 * m3
            rad = nd((a0 * b0 + a1 * b1 + a2 * b2 + a3 * b3) * _G_POINT + _K_ETA, inf)
            rad = rad + (a0 * r0 + a1 * r1 + a2 * r2 + a3 * r3) * _G1
            rad = rad + (s0 * nd(b0 + r0, inf) + s1 * nd(b1 + r1, inf) + s2 * nd(b2 + r2, inf)
                         + s3 * nd(b3 + r3, inf)) * _G1
            rad = nd(rad * _G_ADD + _K_ETA, inf)
            lo.append(nd(c - rad, -inf))
            hi.append(nd(c + rad, inf))
        return lo, hi




# --------------------------------------------------------------------------- compiled summary

_OUT = 31  # position (3), rotation (9), quaternion (4), position half-widths (3), half-widths (12)


def _summary_floats(lo: np.ndarray, hi: np.ndarray, c: np.ndarray, out: np.ndarray) -> bool:  # long: one formula
    """:meth:`BoxSummarizer.summary_py` of the box ``[lo, hi]`` (its first 12 entries) as one
    function that numba compiles, the same floating-point operations in the same order (so the
    same floats: numba compiles without fast-math, no contraction into fused multiply-adds):
    ``box.mid_rad()`` with numpy's maximum / minimum, :meth:`~BoxSummarizer.mid_pose`,
    :func:`_nearest_rotation`, ``quaternion_of``, :meth:`~BoxSummarizer.position_half_width`.
    ``c``: origin_affine_mid (4), the origin's midpoints (4) and radii (4), rotation_map (3 x 4,
    row by row).  Writes ``out`` (:data:`_OUT` floats) and returns True, or False (nothing
    usable written) where the polar iteration does not converge: the caller takes the SVD."""
    inf = np.inf
    x = np.empty(12)
    r = np.empty(12)
    for t in range(12):
        lo_i, hi_i = lo[t], hi[t]
        m = 0.5 * (lo_i + hi_i)
        m = m if (m >= lo_i or m != m) else lo_i  # np.maximum(m, lo)
        m = m if (m <= hi_i or m != m) else hi_i  # np.minimum(m, hi)
        a = np.nextafter(m - lo_i, inf)
        b = np.nextafter(hi_i - m, inf)
        x[t] = m
        r[t] = a if (a >= b or a != a) else b  # np.maximum
    # mid_pose
    o0, o1, o2, o3 = c[0], c[1], c[2], c[3]
    x0, y0, z0, x1, y1, z1, x2, y2, z2, x3, y3, z3 = x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7], x[8], x[9], \
        x[10], x[11]
    out[0] = o0 * x0 + o1 * x1 + o2 * x2 + o3 * x3
    out[1] = o0 * y0 + o1 * y1 + o2 * y2 + o3 * y3
    out[2] = o0 * z0 + o1 * z1 + o2 * z2 + o3 * z3
    mx, my, mz = (x0 + x1 + x2 + x3) / 4.0, (y0 + y1 + y2 + y3) / 4.0, (z0 + z1 + z2 + z3) / 4.0
    cols = np.empty((3, 4))
    cols[0, 0], cols[0, 1], cols[0, 2], cols[0, 3] = x0 - mx, x1 - mx, x2 - mx, x3 - mx
    cols[1, 0], cols[1, 1], cols[1, 2], cols[1, 3] = y0 - my, y1 - my, y2 - my, y3 - my
    cols[2, 0], cols[2, 1], cols[2, 2], cols[2, 3] = z0 - mz, z1 - mz, z2 - mz, z3 - mz
    mm = np.empty(9)
    for ci in range(3):
        for ri in range(3):
            at = 12 + 4 * ri
            mm[3 * ci + ri] = (c[at] * cols[ci, 0] + c[at + 1] * cols[ci, 1] + c[at + 2] * cols[ci, 2]
                               + c[at + 3] * cols[ci, 3])
    # _nearest_rotation
    done, a, b, cc, d, e, f, g, h, i = _polar_factor(mm[0], mm[1], mm[2], mm[3], mm[4], mm[5], mm[6], mm[7], mm[8])
    if not done:
        return False
    out[3], out[4], out[5], out[6], out[7], out[8], out[9], out[10], out[11] = a, b, cc, d, e, f, g, h, i
    # quaternion_of (kinematics)
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = a, b, cc, d, e, f, g, h, i
    tr = m00 + m11 + m22
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q0, q1, q2, q3 = (m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s, 0.25 * s
    elif m00 > m11 and m00 > m22:
        s = 2.0 * math.sqrt(1.0 + m00 - m11 - m22)
        q0, q1, q2, q3 = 0.25 * s, (m01 + m10) / s, (m02 + m20) / s, (m21 - m12) / s
    elif m11 > m22:
        s = 2.0 * math.sqrt(1.0 + m11 - m00 - m22)
        q0, q1, q2, q3 = (m01 + m10) / s, 0.25 * s, (m12 + m21) / s, (m02 - m20) / s
    else:
        s = 2.0 * math.sqrt(1.0 + m22 - m00 - m11)
        q0, q1, q2, q3 = (m02 + m20) / s, (m12 + m21) / s, 0.25 * s, (m10 - m01) / s
    qn = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    out[12], out[13], out[14], out[15] = q0 / qn, q1 / qn, q2 / qn, q3 / qn
    # position_box, position_half_width
    po0, po1, po2, po3 = c[4], c[5], c[6], c[7]
    a0, a1, a2, a3 = abs(po0), abs(po1), abs(po2), abs(po3)
    s0, s1, s2, s3 = c[8], c[9], c[10], c[11]
    for j in range(3):
        m0, m1, m2, m3 = x[j], x[3 + j], x[6 + j], x[9 + j]
        r0, r1, r2, r3 = r[j], r[3 + j], r[6 + j], r[9 + j]
        b0, b1, b2, b3 = abs(m0), abs(m1), abs(m2), abs(m3)
        cj = po0 * m0 + po1 * m1 + po2 * m2 + po3 * m3
        rad = np.nextafter((a0 * b0 + a1 * b1 + a2 * b2 + a3 * b3) * _G_POINT + _K_ETA, inf)
        rad = rad + (a0 * r0 + a1 * r1 + a2 * r2 + a3 * r3) * _G1
        rad = rad + (s0 * np.nextafter(b0 + r0, inf) + s1 * np.nextafter(b1 + r1, inf)
                     + s2 * np.nextafter(b2 + r2, inf) + s3 * np.nextafter(b3 + r3, inf)) * _G1
        rad = np.nextafter(rad * _G_ADD + _K_ETA, inf)
        plo = np.nextafter(cj - rad, -inf)
        phi = np.nextafter(cj + rad, inf)
        pm = 0.5 * (plo + phi)
        pm = plo if plo > pm else pm  # Python's max(pm, plo), then min(., phi)
        pm = phi if phi < pm else pm
        u = np.nextafter(pm - plo, inf)
        w = np.nextafter(phi - pm, inf)
        out[16 + j] = w if w > u else u  # Python's max(u, w)
    for t in range(12):
        out[19 + t] = r[t]
    return True


class _Compiled:
    """:func:`_summary_floats` compiled by numba (``cache=True``) on the first call; None where
    numba is not installed (the Python summary then)."""

    def __init__(self) -> None:
        self._f: Any = None
        self._tried = False

    def function(self) -> Any:
        if not self._tried:
            self._tried = True
            try:
                from numba import njit
                from numba.extending import register_jitable
            except ImportError:  # pragma: no cover
                self._f = None
            else:
                register_jitable(_polar_factor)  # callable from the compiled summary, unchanged here
                self._f = njit(cache=True)(_summary_floats)
        return self._f


_compiled = _Compiled()
