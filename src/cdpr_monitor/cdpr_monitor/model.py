"""The robot model: geometry, mass and the constants of the paper's pose parametrisation.

A :class:`Model` is immutable and built once from a robot parameter file.  It
holds, besides the raw geometry, the constants of section II-B of the paper:

* the four *reference* points ``B_r1..B_r4`` (non-coplanar, rigidly attached to the
  platform) whose world coordinates are the 12 unknowns ``x`` of the pose: attachment
  points of cables, or *virtual* points (a planar platform, or cables sharing
  attachment points, has no 4 non-coplanar attachment points; the parametrisation
  only needs 4 non-coplanar points of the platform);
* the affine coefficients ``l_k`` with ``OB_k = sum_i l_ki OB_ri`` for every
  attachment point and ``n`` with ``OC = sum_i n_i OB_ri`` for the centre of mass
  (and ``o`` for the platform frame origin), as rigorous interval enclosures: they
  solve a 4x4 linear system whose solution is not exactly representable (a cable
  whose attachment point is a reference point has the exact unit row);
* the squared distances ``d_ij**2`` between reference points (equations (4)).

Frames: exit points ``A_i`` in the world frame (z up, REP 103), attachment points
``b_i`` and the centre of mass in the platform frame.  Units: m, kg, s, N.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations
from typing import Any

import numpy as np

from .interval import Interval, as_interval, matmul
from .linear import gauss_elimination

PAIRS: tuple[tuple[int, int], ...] = tuple(combinations(range(4), 2))
"""The 6 pairs of reference points of the rigidity equations (4)."""


class ModelError(ValueError):
    """The robot geometry cannot be used (e.g. coplanar reference points)."""


#: Smallest :func:`relative_volume` of the reference points a :class:`Model` accepts:
#: below it the affine coordinates (a 4x4 solve) are not computed.  Robot files are held
#: to the stricter ``params.COPLANAR_RTOL`` in the same measure (a conditioning policy:
#: the affine coefficients grow like 1 / relative volume).
MIN_RELATIVE_VOLUME = 1e-9


def volume_and_scale(points: np.ndarray) -> tuple[float, float]:
    """``(|det(p2 - p1, p3 - p1, p4 - p1)|, scale)`` of 4 points (4, 3), ``scale`` the
    largest distance between two of them (m^3, m): the coplanarity measure of the
    reference points (here and in :mod:`cdpr_monitor.params`)."""
    pts = np.asarray(points, dtype=np.float64)
    scale = float(np.max(np.linalg.norm(pts[:, None, :] - pts[None, :, :], axis=-1)))
    return abs(float(np.linalg.det(pts[1:] - pts[0]))), scale


def relative_volume(points: np.ndarray) -> float:
    """``|det| / scale^3`` of :func:`volume_and_scale` (0 if the points all coincide);
    dimensionless: 0 for coplanar points, 1/sqrt(2) for a regular tetrahedron, 5.0e-2
    for CoGiRo's b1..b4."""
    det, scale = volume_and_scale(points)
    return det / scale**3 if scale > 0.0 else 0.0


def _ro(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=np.float64)
    a.setflags(write=False)
    return a


def _ro_interval(iv: Interval) -> Interval:
    iv.lo.setflags(write=False)
    iv.hi.setflags(write=False)
    return iv


@dataclass(frozen=True)
class Model:
    """Immutable CDPR model.  Build with :meth:`from_params`."""

    name: str
    n_cables: int
    exit_points: np.ndarray  # (m, 3) A_i, world frame, m
    attachment_points: np.ndarray  # (m, 3) b_i, platform frame, m
    # per reference point: the zero-based cable whose B_i it is, or None (virtual point)
    reference: tuple[int | None, int | None, int | None, int | None]
    reference_points: np.ndarray  # (4, 3) the reference points, platform frame, m
    affine: Interval  # (m, 4) l_ki, dimensionless
    affine_mid: np.ndarray  # (m, 4) float approximation of ``affine``
    com_affine: Interval  # (4,) n_i
    com_affine_mid: np.ndarray
    origin_affine: Interval  # (4,) coefficients of the platform frame origin
    origin_affine_mid: np.ndarray
    rotation_map: np.ndarray  # (3, 4): R.T = rotation_map @ (X - mean(X)), float (reporting only)
    d2: Interval  # (6,) squared reference distances, m^2
    d2_mid: np.ndarray
    mass: float  # kg
    gravity: np.ndarray  # (3,) m/s^2, world frame
    weight: Interval  # (3,) M g, N, world frame
    tension_limits: tuple[float, float] | None
    reference_choice: str = ""  # how the reference points were chosen (params.RobotParams)

    @classmethod
    def from_params(cls, robot: Any) -> Model:
        """Build from a :class:`cdpr_monitor.params.RobotParams`."""
        a = np.asarray(robot.exit_points, dtype=np.float64)
        b = np.asarray(robot.attachment_points, dtype=np.float64)
        m = a.shape[0]
        if a.shape != (m, 3) or b.shape != (m, 3) or m < 6:
            raise ModelError(f"need m >= 6 cables with 3D points, got {a.shape} and {b.shape}")
        ref = tuple(None if i is None else int(i) for i in robot.reference_indices)
        cables = [i for i in ref if i is not None]
        if len(ref) != 4 or len(set(cables)) != len(cables):
            raise ModelError(f"need 4 distinct reference points, got {ref}")
        virtual = np.asarray(getattr(robot, "virtual_points", np.zeros((4, 3))), dtype=np.float64)
        bref = np.array([b[r] if r is not None else virtual[i] for i, r in enumerate(ref)])
        # [b_r1 .. b_r4; 1 1 1 1] l = [p; 1]: affine coordinates of any point p
        basis = np.vstack([bref.T, np.ones(4)])
        if not relative_volume(bref) >= MIN_RELATIVE_VOLUME:
            raise ModelError(
                f"reference points are coplanar (relative volume {relative_volume(bref):.3g} "
                f"< {MIN_RELATIVE_VOLUME:g})"
            )
        com = np.asarray(robot.centre_of_mass, dtype=np.float64)
        rhs = np.vstack([np.vstack([b, com[None, :], np.zeros((1, 3))]).T, np.ones(m + 2)])
        coeffs = gauss_elimination(as_interval(basis), as_interval(rhs))  # (4, m+2)
        coeffs_t = coeffs.T
        affine = coeffs_t[:m]
        # the affine coordinates of a reference point are exactly a unit vector: the rows
        # of the cables attached there (shared attachment points included)
        for i in range(4):
            same = np.flatnonzero(np.all(b == bref[i], axis=1))
            affine.lo[same] = np.eye(4)[i]
            affine.hi[same] = np.eye(4)[i]
        com_aff = coeffs_t[m]
        origin_aff = coeffs_t[m + 1]
        # X (4x3, rows B_ri) = bref @ R.T + 1 p.T ; R.T = pinv-like map of the centred basis
        centred = bref - bref.mean(axis=0)
        rot_map = np.linalg.pinv(centred)  # (3, 4): R.T = rot_map @ (X - mean)
        diffs = as_interval(bref[[i for i, _ in PAIRS]]) - as_interval(bref[[j for _, j in PAIRS]])
        d2 = diffs.sqr().sum(axis=1)
        mass = float(robot.platform_mass)
        g = np.asarray(robot.gravity, dtype=np.float64)
        weight = as_interval(g) * mass
        limits = robot.tension_limits
        return cls(
            name=str(robot.name),
            n_cables=m,
            exit_points=_ro(a),
            attachment_points=_ro(b),
            reference=ref,
            reference_points=_ro(bref),
            affine=_ro_interval(affine.copy()),
            affine_mid=_ro(affine.mid()),
            com_affine=_ro_interval(com_aff.copy()),
            com_affine_mid=_ro(com_aff.mid()),
            origin_affine=_ro_interval(origin_aff.copy()),
            origin_affine_mid=_ro(origin_aff.mid()),
            rotation_map=_ro(rot_map),
            d2=_ro_interval(d2.copy()),
            d2_mid=_ro(d2.mid()),
            mass=mass,
            gravity=_ro(g),
            weight=_ro_interval(weight.copy()),
            tension_limits=None if limits is None else (float(limits[0]), float(limits[1])),
            reference_choice=str(getattr(robot, "reference_choice", "")),
        )

    def check_lengths(self, lengths: np.ndarray, what: str = "lengths") -> None:
        """Raise ``ValueError`` unless ``lengths`` is ``(m,)`` finite and positive."""
        arr = np.asarray(lengths)
        if arr.shape != (self.n_cables,):
            raise ValueError(f"{what}: expected {self.n_cables} values, got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{what}: NaN or infinite value")
        if not np.all(arr > 0.0):
            raise ValueError(f"{what}: non-positive length")

    def attachment_box(self, x: Interval, cables: np.ndarray | None = None) -> Interval:
        """World coordinates of attachment points ``B_k`` (k in ``cables``) for the
        interval vector of unknowns ``x`` (12,): an interval ``(k, 3)``."""
        aff = self.affine if cables is None else self.affine[cables]
        return matmul(aff, x.reshape(4, 3))
