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


def _nearest_rotation(m: Rotation9) -> Rotation9 | None:
    """The rotation nearest (Frobenius) to the 3x3 matrix ``m``: the orthogonal factor of its
    polar decomposition, what ``kinematics.pose_from_unknowns`` gets from an SVD, by Newton's
    iteration ``R <- (R + R^-T) / 2`` (quadratic convergence; ``R^-T`` = cofactors / det).
    None where ``m`` is not close to a rotation (det <= 0 or no convergence): the caller then
    takes the SVD."""
    a, b, c, d, e, f, g, h, i = m
    for _ in range(_POLAR_STEPS):
        # cofactors of [[a, b, c], [d, e, f], [g, h, i]]: R^-T = cof / det
        ca, cb, cc = e * i - f * h, f * g - d * i, d * h - e * g
        cd, ce, cf = c * h - b * i, a * i - c * g, b * g - a * h
        cg, ch, ci = b * f - c * e, c * d - a * f, a * e - b * d
        det = a * ca + b * cb + c * cc
        if not det > 0.0:
            return None
        k = 0.5 / det
        na, nb, nc = 0.5 * a + k * ca, 0.5 * b + k * cb, 0.5 * c + k * cc
        nd, ne, nf = 0.5 * d + k * cd, 0.5 * e + k * ce, 0.5 * f + k * cf
        ng, nh, ni = 0.5 * g + k * cg, 0.5 * h + k * ch, 0.5 * i + k * ci
        step = max(abs(na - a), abs(nb - b), abs(nc - c), abs(nd - d), abs(ne - e), abs(nf - f),
                   abs(ng - g), abs(nh - h), abs(ni - i))
        a, b, c, d, e, f, g, h, i = na, nb, nc, nd, ne, nf, ng, nh, ni
        if step <= 1e-8:  # the error after a step is about half the square of the step before
            return (a, b, c, d, e, f, g, h, i)
    return None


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

    def summary(self, box: Any) -> BoxSummary:
        """Of the first 12 entries of ``box`` (a 5-cable verdict's box carries the multipliers
        of its combined system after them)."""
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


