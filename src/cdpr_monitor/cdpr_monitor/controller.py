"""The two-loop P controller of section II-A, simulated exactly.

* Outer loop, period ``dt_h``: at ``t = l dt_h`` it reads the cable lengths
  ``rho_m`` (perfect measurement), computes ``rho_c``, the inverse-kinematics
  lengths of the desired pose at the next outer sampling time ``t + dt_h``, and
  sets the commanded actuator velocity ``Vc = K (rho_c - rho_m)``.
  With slack offsets (``controller.slack_offsets``, the paper's open question
  "imposing voluntarily cables to be slack"), the chosen cables are commanded at
  their inverse-kinematics length plus their offset: ``rho_c = IK + offset``.
* Inner loop, period ``dt_i`` (``dt_h = N dt_i``): it drives the actuator
  velocity towards ``Vc`` with the first-order response of
  :mod:`cdpr_monitor.winch`; each inner period is one :class:`WinchSegment`
  whose end state (length and velocity) starts the next one.

The end state is computed by the winch model's one formula, compiled
(:data:`cdpr_monitor.winch.state_at`, what :meth:`WinchSegment.length_at` / ``velocity_at``
compute) straight into the next segment's packed array: eight numpy operations on (m,)
arrays and the segment's copy cost about 5 us per segment, as much as a seventh of a
certification.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

import numpy as np

from .model import Model
from .trajectory import Trajectory
from .winch import WinchSegment, state_at

__all__ = ["WinchController"]

_wrap = WinchSegment._wrap


def _offsets(pairs: Any, m: int) -> np.ndarray | None:
    """The (m,) slack offsets (m) of ``(cable, offset)`` pairs (zero-based cable, m >= 0,
    finite), None for no pairs; ``ValueError`` naming the cable otherwise."""
    pairs = tuple(pairs)
    if not pairs:
        return None
    out = np.zeros(m)
    for cable, offset in pairs:
        if not 0 <= int(cable) < m:
            raise ValueError(f"slack offset for cable {int(cable) + 1}: the robot has cables 1..{m}")
        value = float(offset)
        if not (math.isfinite(value) and value >= 0.0):
            raise ValueError(f"slack offset for cable {int(cable) + 1}: expected a finite offset >= 0 m, got {value}")
        out[int(cable)] = value
    out.setflags(write=False)
    return out


class WinchController:
    """Generates the inner-loop segments of a run (cable lengths of all cables).

    ``initial_lengths`` (m,) in m and ``initial_velocity`` (m,) in m/s are the
    state at t = 0.  ``controller.slack_offsets`` (zero-based cable, m) pairs, if the
    controller has them, are added to those cables' inverse-kinematics lengths in every
    outer-loop command (:attr:`slack_offsets`, (m,) m; None without offsets: the
    commands are then the plain inverse-kinematics ones, bit for bit).

    ``first_segment`` and ``commanded`` continue a running controller: the state given is the
    one at the start of its segment ``first_segment`` (which starts at ``first_segment *
    inner_period`` s, with the outer loop updating at the multiples of ``inner_per_outer`` as
    from 0), ``commanded`` (m,), m/s, the velocity command in force there (the last outer-loop
    update's, kept when ``first_segment`` is no update; default 0, as at t = 0): from the end
    state of a running controller's last segment the segments it generates are that
    controller's next ones, bit for bit (the same floats, the same operations).
    """

    def __init__(
        self,
        model: Model,
        controller: Any,
        trajectory: Trajectory,
        initial_lengths: np.ndarray,
        initial_velocity: np.ndarray,
        *,
        first_segment: int = 0,
        commanded: np.ndarray | None = None,
    ) -> None:
        self.model = model
        self.gain = float(controller.gain)
        self.time_constant = float(controller.actuator_time_constant)
        self.inner_period = float(controller.inner_period)
        self.inner_per_outer = int(controller.inner_per_outer)
        self.outer_period = self.inner_period * self.inner_per_outer
        self.trajectory = trajectory
        model.check_lengths(initial_lengths, "initial lengths")
        m = model.n_cables
        self._m = m
        self.slack_offsets = _offsets(getattr(controller, "slack_offsets", ()), m)
        velocity = np.asarray(initial_velocity, dtype=np.float64)
        if velocity.shape != (m,):
            raise ValueError(f"initial velocity: expected {m} values, got shape {velocity.shape}")
        # the state at the start of the next segment, packed as a segment is (WinchSegment.packed):
        # rho (m,), V (m,), the last commanded Vc (m,), t_a; it becomes that segment's packed
        # array (read-only from then on) and the next state is computed into a new one
        state = np.empty(3 * m + 1)
        state[:m] = np.asarray(initial_lengths, dtype=np.float64)
        state[m : 2 * m] = velocity
        if commanded is None:
            state[2 * m : 3 * m] = 0.0
        else:
            vc = np.asarray(commanded, dtype=np.float64)
            if vc.shape != (m,):
                raise ValueError(f"commanded velocity: expected {m} values, got shape {vc.shape}")
            state[2 * m : 3 * m] = vc
        state[3 * m] = self.time_constant
        if int(first_segment) != first_segment or first_segment < 0:
            raise ValueError(f"first segment: expected an integer >= 0, got {first_segment!r}")
        self._state = state
        self._k = int(first_segment)
        self._rotation_key = b""
        self._rotated = np.zeros((m, 3))
        # load the compiled end-state loop now (numba's cache; compiled by scripts/setup.sh),
        # with the argument types of next_segment (a read-only state), not in the first segment
        warm = state.copy()
        warm.setflags(write=False)
        state_at(warm, m, 0.0, np.empty(3 * m + 1))

    def _lengths_of(self, position: np.ndarray, rotation: np.ndarray) -> np.ndarray:
        """:func:`~cdpr_monitor.kinematics.inverse_kinematics` of the pose (m,), m, with
        its numpy operations (``np.linalg.norm(d, axis=1)`` of a real d is ``sqrt(add.reduce(d *
        d, axis=1))``), the rotated attachment points kept while the rotation's floats stay
        the same (the circle's constant orientation)."""
        rot = np.asarray(rotation, dtype=np.float64)
        key = rot.tobytes()
        if key != self._rotation_key:
            self._rotation_key = key
            self._rotated = self.model.attachment_points @ rot.T
        d = self.model.exit_points - (np.asarray(position)[None, :] + self._rotated)
        out: np.ndarray = np.sqrt(np.add.reduce(d * d, axis=1))
        return out

    def segment_start(self, k: int) -> float:
        """Start time (s) of inner segment k."""
        return k * self.inner_period

    def next_segment(self) -> WinchSegment:
        """The next inner-loop winch segment (the outer loop re-plans every ``inner_per_outer`` of them)."""
        k = self._k
        m = self._m
        period = self.inner_period
        start = k * period  # segment_start(k)
        state = self._state
        if k % self.inner_per_outer == 0:
            p, rot = self.trajectory.pose(start + self.outer_period)
            desired = self._lengths_of(p, rot)
            if self.slack_offsets is not None:
                desired = desired + self.slack_offsets  # rho_c = IK + offset (imposed slack)
            np.multiply(self.gain, desired - state[:m], out=state[2 * m : 3 * m])
        duration = (k + 1) * period - start
        t_a = self.time_constant
        state.setflags(write=False)
        # (from_packed's checks hold by construction: a read-only float64 array of 3 m + 1
        # values ending with t_a, built by __init__ or by state_at below)
        seg = _wrap(k, start, duration, t_a, state, m)
        # the end state, seg.state_at(duration): the next segment's packed array
        nxt = np.empty(3 * m + 1)
        state_at(state, m, duration, nxt)
        self._state = nxt
        self._k = k + 1
        return seg

    @property
    def next_sequence(self) -> int:
        """The sequence number of the segment :meth:`next_segment` gives next."""
        return self._k

    def period_left(self, k: int) -> int:
        """The segments from segment ``k`` (included) to the end of its outer-loop period: the
        ones that continue segment k with the same commanded velocity."""
        return self.inner_per_outer - k % self.inner_per_outer

    def resume(self, k: int, state: np.ndarray) -> None:
        """Go on at segment ``k`` from its packed start state ``state`` (3 m + 1,): the end
        state of segment k - 1 computed outside :meth:`next_segment`
        (:meth:`cdpr_monitor.tracker.Tracker.process_run`), by the same formula."""
        if state.shape != (3 * self._m + 1,) or k <= 0:
            raise ValueError(f"resume at segment {k}: expected k > 0 and {3 * self._m + 1} values, got {state.shape}")
        self._state = np.array(state, dtype=np.float64)
        self._k = int(k)

    def segments(self, duration: float) -> Iterator[WinchSegment]:
        """Segments covering [0, duration] (s)."""
        n = round(duration / self.inner_period)
        for _ in range(n):
            yield self.next_segment()
