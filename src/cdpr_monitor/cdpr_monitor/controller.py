"""The two-loop P controller of section II-A, simulated exactly.

* Outer loop, period ``dt_h``: at ``t = l dt_h`` it reads the cable lengths
  ``rho_m`` (perfect measurement), computes ``rho_c``, the inverse-kinematics
  lengths of the desired pose at the next outer sampling time ``t + dt_h``, and
  sets the commanded actuator velocity ``Vc = K (rho_c - rho_m)``.
* Inner loop, period ``dt_i`` (``dt_h = N dt_i``): it drives the actuator
  velocity towards ``Vc`` with the first-order response of
  :mod:`cdpr_monitor.winch`; each inner period is one :class:`WinchSegment`
  whose end state (length and velocity) starts the next one.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

import numpy as np

from .kinematics import inverse_kinematics
from .model import Model
from .trajectory import Trajectory
from .winch import WinchSegment

__all__ = ["WinchController"]


class WinchController:
    """Generates the inner-loop segments of a run (cable lengths of all cables).

    ``initial_lengths`` (m,) in m and ``initial_velocity`` (m,) in m/s are the
    state at t = 0.
    """

    def __init__(
        self,
        model: Model,
        controller: Any,
        trajectory: Trajectory,
        initial_lengths: np.ndarray,
        initial_velocity: np.ndarray,
    ) -> None:
        self.model = model
        self.gain = float(controller.gain)
        self.time_constant = float(controller.actuator_time_constant)
        self.inner_period = float(controller.inner_period)
        self.inner_per_outer = int(controller.inner_per_outer)
        self.outer_period = self.inner_period * self.inner_per_outer
        self.trajectory = trajectory
        model.check_lengths(initial_lengths, "initial lengths")
        self._length = np.array(initial_lengths, dtype=np.float64)
        self._velocity = np.array(initial_velocity, dtype=np.float64)
        self._commanded = np.zeros(model.n_cables)
        self._k = 0

    def segment_start(self, k: int) -> float:
        """Start time (s) of inner segment k."""
        return k * self.inner_period

    def next_segment(self) -> WinchSegment:
        """The next inner-loop winch segment (the outer loop re-plans every ``inner_per_outer`` of them)."""
        k = self._k
        start = self.segment_start(k)
        if k % self.inner_per_outer == 0:
            p, rot = self.trajectory.pose(start + self.outer_period)
            rho_c = inverse_kinematics(self.model, p, rot)
            self._commanded = self.gain * (rho_c - self._length)
        duration = self.segment_start(k + 1) - start
        # no copies: these arrays are replaced, never modified in place
        seg = WinchSegment(
            sequence=k,
            start=start,
            duration=duration,
            time_constant=self.time_constant,
            length=self._length,
            velocity=self._velocity,
            commanded=self._commanded,
        )
        # the end state: seg.length_at(duration) and seg.velocity_at(duration) with the
        # same float operations (Vc - V0 computed once: V0 - Vc is its exact negation)
        t_a = seg.time_constant
        u = duration / t_a
        psi = t_a * (u - (-math.expm1(-u)))
        dv = seg.commanded - seg.velocity
        self._length = seg.length + seg.velocity * duration + dv * psi
        self._velocity = seg.commanded - dv * math.exp(-duration / t_a)
        self._k = k + 1
        return seg

    def segments(self, duration: float) -> Iterator[WinchSegment]:
        """Segments covering [0, duration] (s)."""
        n = round(duration / self.inner_period)
        for _ in range(n):
            yield self.next_segment()
