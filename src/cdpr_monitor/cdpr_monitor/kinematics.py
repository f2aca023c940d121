"""Kinematics in the paper's 12-unknown parametrisation (section II-B).

The unknowns ``x`` (12,) are the world coordinates of the four reference
points (attachment points or virtual points of the platform, see
:mod:`cdpr_monitor.model`), ``x = (B_r1, B_r2, B_r3, B_r4)`` stacked, in metres.  Every
attachment point is the fixed affine combination ``B_k = sum_i l_ki B_ri``, so for a
cable configuration (the zero-based indices of the dominant cables, ``taut``),
the geometric system is

* the 6 rigidity equations (4): ``|B_ri - B_rj|**2 - d_ij**2 = 0``,
* one equation (5) per dominant cable: ``|A_k - B_k(x)|**2 - rho_k**2 = 0``,

all quadratic in ``x``: the Jacobian is affine in ``x`` and the Hessian constant.
Float versions serve Newton's method (an approximate solution is all they give);
interval versions serve the certification.
"""

from __future__ import annotations

import math

import numpy as np

from .interval import Interval, as_interval, matmul
from .model import PAIRS, Model

_PI = np.array([i for i, _ in PAIRS])
_PJ = np.array([j for _, j in PAIRS])
_ROWS6 = np.arange(6)


def rotation_from_rpy(rpy: np.ndarray) -> np.ndarray:
    """Rotation matrix of roll-pitch-yaw angles (rad) about fixed x, y, z: Rz Ry Rx."""
    r, p, y = (float(v) for v in rpy)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def quaternion_of(
    m00: float, m01: float, m02: float, m10: float, m11: float, m12: float, m20: float, m21: float, m22: float
) -> tuple[float, float, float, float]:
    """Unit quaternion ``(x, y, z, w)`` (ROS order) of the rotation matrix with rows
    ``(m00, m01, m02), (m10, m11, m12), (m20, m21, m22)``, in plain Python floats (the
    branch on the largest of the trace and the diagonal keeps the division well
    conditioned; for display: the pose of a message)."""
    tr = m00 + m11 + m22
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = ((m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s, 0.25 * s)
    elif m00 > m11 and m00 > m22:
        s = 2.0 * math.sqrt(1.0 + m00 - m11 - m22)
        q = (0.25 * s, (m01 + m10) / s, (m02 + m20) / s, (m21 - m12) / s)
    elif m11 > m22:
        s = 2.0 * math.sqrt(1.0 + m11 - m00 - m22)
        q = ((m01 + m10) / s, 0.25 * s, (m12 + m21) / s, (m02 - m20) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + m22 - m00 - m11)
        q = ((m02 + m20) / s, (m12 + m21) / s, 0.25 * s, (m10 - m01) / s)
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


def quaternion_from_rotation(rot: np.ndarray) -> tuple[float, float, float, float]:
    """:func:`quaternion_of` of a (3, 3) rotation matrix."""
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = np.asarray(rot, dtype=np.float64).tolist()
    return quaternion_of(m00, m01, m02, m10, m11, m12, m20, m21, m22)


def attachment_points_world(model: Model, position: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """World coordinates ``B_i = p + R b_i`` (m, 3) of all attachment points, m."""
    points: np.ndarray = np.asarray(position)[None, :] + model.attachment_points @ np.asarray(rotation).T
    return points


def inverse_kinematics(model: Model, position: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """Cable lengths ``rho_i = |A_i B_i|`` (m,) of the pose (float, m)."""
    b = attachment_points_world(model, position, rotation)
    out: np.ndarray = np.linalg.norm(model.exit_points - b, axis=1)
    return out


def unknowns_from_pose(model: Model, position: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """The 12 unknowns ``x`` of a pose (float)."""
    b = attachment_points_world(model, position, rotation)
    cables = [r for r in model.reference if r is not None]
    if len(cables) == 4:
        return b[cables].reshape(12)
    pos, rot = np.asarray(position), np.asarray(rotation)
    out = [b[r] if r is not None else pos + rot @ model.reference_points[i]
           for i, r in enumerate(model.reference)]
    return np.concatenate(out)


def pose_from_unknowns(model: Model, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Platform frame position (3,) and rotation (3, 3) of float unknowns ``x``
    (rotation projected on SO(3); for reporting, not certified).  ``x`` may carry the
    multipliers of the combined system after the 12 unknowns (a 5-cable verdict's box)."""
    xs = np.asarray(x, dtype=np.float64)[:12].reshape(4, 3)
    position = model.origin_affine_mid @ xs
    rt = model.rotation_map @ (xs - xs.mean(axis=0))
    u, _, vt = np.linalg.svd(rt.T)
    rot = u @ vt
    if np.linalg.det(rot) < 0:
        u[:, -1] *= -1
        rot = u @ vt
    return position, rot


def position_box(model: Model, x: Interval) -> Interval:
    """Interval enclosure of the platform frame origin for the box ``x`` (m, world); the
    first 12 entries (a 5-cable verdict's box carries its multipliers after them)."""
    return matmul(model.origin_affine, x[:12].reshape(4, 3))


# -- float geometric system (Newton) ------------------------------------------------


def geometric_residual(model: Model, x: np.ndarray, rho: np.ndarray, taut: np.ndarray) -> np.ndarray:
    """Residuals of equations (4) and (5) at float ``x`` (6 + n,), m^2."""
    xs = x.reshape(4, 3)
    d = xs[_PI] - xs[_PJ]
    rig = np.einsum("ij,ij->i", d, d) - model.d2_mid
    bt = model.affine_mid[taut] @ xs - model.exit_points[taut]
    tt = np.einsum("ij,ij->i", bt, bt) - rho[taut] ** 2
    return np.concatenate([rig, tt])


def geometric_jacobian(model: Model, x: np.ndarray, taut: np.ndarray) -> np.ndarray:
    """Jacobian (6 + n, 12) of :func:`geometric_residual` at float ``x``, m."""
    xs = x.reshape(4, 3)
    n = len(taut)
    jac = np.zeros((6 + n, 4, 3))
    d = 2.0 * (xs[_PI] - xs[_PJ])
    jac[_ROWS6, _PI] = d
    jac[_ROWS6, _PJ] = -d
    bt = 2.0 * (model.affine_mid[taut] @ xs - model.exit_points[taut])
    jac[6:] = model.affine_mid[taut][:, :, None] * bt[:, None, :]
    return jac.reshape(6 + n, 12)


def geometric_hessian(model: Model, taut: np.ndarray) -> np.ndarray:
    """The constant Hessian (6 + n, 12, 12) of the geometric system (float)."""
    n = len(taut)
    hes = np.zeros((6 + n, 12, 12))
    eye3 = np.eye(3)
    for r, (i, j) in enumerate(PAIRS):
        e = np.zeros(4)
        e[i], e[j] = 1.0, -1.0
        hes[r] = 2.0 * np.kron(np.outer(e, e), eye3)
    for r, k in enumerate(taut):
        lk = model.affine_mid[k]
        hes[6 + r] = 2.0 * np.kron(np.outer(lk, lk), eye3)
    return hes


# -- interval geometric system (certification) ----------------------------------


def geometric_residual_interval(
    model: Model, x: np.ndarray, rho: Interval, taut: np.ndarray
) -> Interval:
    """Enclosure of the residuals (6 + n,) at the float point ``x`` for all lengths
    in the interval ``rho`` (m,), rounding included, m^2."""
    xs = as_interval(x.reshape(4, 3))
    d = xs[_PI] - xs[_PJ]
    rig = d.sqr().sum(axis=1) - model.d2
    bt = matmul(model.affine[taut], x.reshape(4, 3)) - model.exit_points[taut]
    tt = bt.sqr().sum(axis=1) - rho[taut].sqr()
    return Interval(np.concatenate([rig.lo, tt.lo]), np.concatenate([rig.hi, tt.hi]))


def geometric_jacobian_interval(model: Model, box: Interval, taut: np.ndarray) -> Interval:
    """Enclosure (6 + n, 12) of the Jacobian over the box of unknowns ``box`` (12,)."""
    xs = box.reshape(4, 3)
    n = len(taut)
    lo = np.zeros((6 + n, 4, 3))
    hi = np.zeros((6 + n, 4, 3))
    d = xs[_PI] - xs[_PJ]
    # scaling by 2 is exact
    lo[_ROWS6, _PI], hi[_ROWS6, _PI] = 2.0 * d.lo, 2.0 * d.hi
    lo[_ROWS6, _PJ], hi[_ROWS6, _PJ] = -2.0 * d.hi, -2.0 * d.lo
    bt = matmul(model.affine[taut], xs) - model.exit_points[taut]
    aff = model.affine[taut]
    tt = Interval(aff.lo[:, :, None], aff.hi[:, :, None]) * Interval(
        2.0 * bt.lo[:, None, :], 2.0 * bt.hi[:, None, :]
    )
    lo[6:], hi[6:] = tt.lo, tt.hi
    return Interval(lo.reshape(6 + n, 12), hi.reshape(6 + n, 12))


def distances_interval(model: Model, box: Interval, cables: np.ndarray) -> Interval:
    """Enclosure of ``|A_k B_k|`` (k in ``cables``) over the box of unknowns, m."""
    bk: Interval = model.attachment_box(box, cables) - model.exit_points[cables]
    return bk.sqr().sum(axis=1).sqrt()
