"""Desired platform trajectories (the paper's test circle, section III).

A trajectory maps a time t (s) to the desired pose of the platform frame:
position (m, world frame) and rotation matrix (platform to world).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

from .kinematics import rotation_from_rpy

if TYPE_CHECKING:
    from .params import TrajectoryParams

__all__ = ["CircleTrajectory", "Trajectory"]


class Trajectory(Protocol):
    """What the controller needs of a desired trajectory (:class:`CircleTrajectory`, the
    sweep's random ``FourierTrajectory``)."""

    def pose(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Desired (position (3,), m, world frame; rotation (3, 3), platform to world) at
        time ``t`` (s)."""
        ...


@dataclass(frozen=True)
class CircleTrajectory:
    """Constant-speed circle in a horizontal plane with constant orientation.

    ``position(t) = centre + radius (cos a(t), sin a(t), 0)`` with
    ``a(t) = start_angle + 2 pi min(t, duration) / duration``: one full turn in
    ``duration`` seconds, then the pose stays at the end point.
    """

    centre: np.ndarray
    radius: float
    duration: float
    start_angle: float
    rotation: np.ndarray

    @classmethod
    def from_params(cls, traj: TrajectoryParams) -> CircleTrajectory:
        """The circle of a trajectory file (``kind: circle``); ``ValueError`` for another kind."""
        if traj.kind != "circle":
            raise ValueError(f"unsupported trajectory kind {traj.kind!r}")
        return cls(
            centre=np.asarray(traj.centre, dtype=np.float64),
            radius=float(traj.radius),
            duration=float(traj.duration),
            start_angle=float(traj.start_angle),
            rotation=rotation_from_rpy(traj.orientation_rpy),
        )

    def pose(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Desired (position, rotation) at time t (s)."""
        tc = min(max(t, 0.0), self.duration)
        a = self.start_angle + 2.0 * math.pi * tc / self.duration
        p = self.centre + self.radius * np.array([math.cos(a), math.sin(a), 0.0])
        return p, self.rotation
