"""Accountability of a stream of winch segments (ROS-free): what may be certified, and what not.

The certifier node and ``cdpr-monitor analyze --recertify`` feed every received segment to one
:class:`StreamMonitor`, which decides, before the tracker sees it, whether the segment continues
the stream it is checking.  The rules (docs/nodes.md, "Stream rules"):

* **Validity and plausibility** (:meth:`StreamMonitor.validate`, the one segment validator):
  the structural checks of :meth:`WinchSegment.check` (cable count, finite values, positive
  duration and time constant, positive lengths), then ``segment_start >= 0``, every length in
  the robot's ``cable_length_range`` (min exclusive, max inclusive, m) and every
  ``|actuator_velocity|`` and ``|commanded_velocity|`` <= the robot's ``max_cable_speed`` (m/s).
* **Continuity** with the previous segment k-1, at the level of the proofs: segment k's start
  time, lengths and actuator velocities must equal segment k-1's model at its end (``start +
  duration``, ``rho(dt)``, ``V(dt)`` of section II-A, as exact reals) to within what rounding
  can explain (:func:`rounding_allowances`: ``ROUNDING_ULPS`` units of roundoff of the
  magnitudes of the formula's terms, the publisher's float evaluation of the same formulas,
  plus what the time's rounding moves the state), plus the settings' ``time_tolerance`` (s),
  ``length_tolerance`` (m) and ``velocity_tolerance`` (m/s) (default 0).  The model end is
  enclosed with outward rounding (:func:`cdpr_monitor.winch.length_enclosure`) where the float
  evaluation does not already decide.  For segments with measurement bounds each allowance grows
  by how far the bounds of both segments let the true values move
  (:meth:`StreamMonitor._bounded_tolerances`).  A segment that does not continue its predecessor
  also withdraws the predecessor's verdict (:attr:`Decision.withdraw`): one of the two is wrong,
  and the predecessor's commanded velocity (over its whole duration) is checked only here.
* **Sequence**: ``sequence`` must be the previous one + 1.  Higher: the segments in between are
  missing.  Lower (and not 0): a duplicate or a late segment, ignored.  0 again, or a start time
  earlier than the last accepted segment's start with a sequence that does not go back: the
  publisher restarted, a new run (a start inside the last segment is a discontinuity).

A violation never leads to a certificate: an invalid, implausible or discontinuous segment gets
status GAP itself; missing segments get GAP states; after any of them, and at a new run, the
tracker re-acquires (it certifies the configuration from the next segment's own data).  A
verdict already given on the predecessor of a discontinuous segment is withdrawn by the caller
(the certifier publishes a ``cdpr_msgs/Withdrawal``; docs/nodes.md, "Stream rules").

What a decision comes to is applied in one place, :func:`apply`, by both the node and
``--recertify``: the withdrawal, the GAP states (:class:`Gap`), re-acquiring, and the tracker's
report (a tracker exception turned into a FAILED report).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from .interval import IntervalError
from .settings import STREAM
from .verdict import SegmentReport, Status
from .winch import SegmentError, WinchSegment, length_enclosure, state_at, velocity_enclosure

if TYPE_CHECKING:
    from .tracker import Tracker

# fault kinds (Fault.kind)
BAD = "bad"  # invalid or implausible values
DISCONTINUOUS = "discontinuous"  # time, length or velocity do not continue the previous segment
MISSING = "missing"  # sequence numbers skipped
DUPLICATE = "duplicate"  # sequence below the next expected one: ignored
RESTART = "restart"  # sequence 0 again, or time went back: a new run
LATE_START = "late_start"  # the first segment is not sequence 0 at t = 0
INTERLEAVED = "interleaved"  # the sequence keeps going back: several publishers?


#: Units of roundoff (of 1.0, 2**-52) per unit of magnitude that continuity allows for rounding
#: (:func:`rounding_allowances`).  A float evaluation of ``(rho0 + V0 dt) + (Vc - V0) psi(dt)``,
#: ``psi = t_a (dt/t_a - (-expm1(-dt/t_a)))``, is within 3.5 of them times the magnitude
#: ``|rho0| + (|V0| + |Vc - V0|) dt`` of the exact value (seven roundings of at most half an
#: ulp, psi's error at most 5/2 ulp of dt, expm1 within one ulp); ``Vc - (Vc - V0) exp(-dt/t_a)``
#: within 3 of them times ``|Vc| + |V0|``.  16 allows every such publisher (winch_sim, the
#: controller, joint_input's exact pass-through) with a factor of 4 to spare; the float fast path
#: of :meth:`StreamMonitor.discontinuity` accepts within half of it.
ROUNDING_ULPS = 16.0
_EPS = 2.0**-52

#: WinchSegment field -> cdpr_msgs/WinchState field, for the messages of WinchSegment.check
MESSAGE_FIELDS = {"start": "segment_start", "duration": "segment_duration", "time_constant": "actuator_time_constant",
                  "velocity": "actuator_velocity", "commanded": "commanded_velocity"}


@dataclass(frozen=True)
class StreamSettings:
    """Tolerances of the stream checks, beyond what rounding explains (:func:`rounding_allowances`).

    The three tolerances are declared (type, default, unit, range) in
    :data:`cdpr_monitor.settings.STREAM`, also the certifier's parameters of the same names.

    Attributes:
        time_tolerance: s allowed between a segment's start and the previous segment's end,
            on top of the rounding allowance (default 0: the exact model).
        length_tolerance: m allowed between a segment's start lengths and the previous
            segment's model lengths at its end, on top of the rounding allowance and the
            measurement bounds (default 0: a -0.9 mm glitch, any glitch above about 1e-14 m,
            is a discontinuity).  For a publisher whose segments do not continue each other
            exactly (another float evaluation, single precision).
        velocity_tolerance: m/s allowed between a segment's start actuator velocities and the
            previous segment's model velocities at its end, likewise (default 0).
        interleave_count: this many sequence regressions (restart or duplicate) within the
            last ``interleave_window`` segments mean an interleaved stream (two publishers?).
        interleave_window: segments.
    """

    time_tolerance: float = STREAM.default("time_tolerance")
    length_tolerance: float = STREAM.default("length_tolerance")
    velocity_tolerance: float = STREAM.default("velocity_tolerance")
    interleave_count: int = 3
    interleave_window: int = 100

    def __post_init__(self) -> None:
        STREAM.check_object(self)  # the tolerances' declarations (SettingError, a ValueError)
        if self.interleave_count < 2 or self.interleave_window < self.interleave_count:
            raise ValueError(f"stream settings interleave_count {self.interleave_count} must be >= 2 and "
                             f"<= interleave_window {self.interleave_window}")


@dataclass(frozen=True)
class Plausibility:
    """Bounds of plausible segment values (from the robot file).

    ``length_range``: (min, max) m, a length must be > min and <= max; ``max_speed``: m/s,
    bound on |actuator velocity| and |commanded velocity|."""

    length_range: tuple[float, float] = (0.0, math.inf)
    max_speed: float = math.inf

    @classmethod
    def of_robot(cls, robot: object) -> Plausibility:
        """The bounds of a :class:`cdpr_monitor.params.RobotParams`."""
        lo, hi = robot.cable_length_range  # type: ignore[attr-defined]
        return cls((float(lo), float(hi)), float(robot.max_cable_speed))  # type: ignore[attr-defined]


class Fault(NamedTuple):
    """Something wrong with the stream at one segment."""

    kind: str  # BAD, DISCONTINUOUS, MISSING, DUPLICATE, RESTART, LATE_START, INTERLEAVED
    sequence: int  # the segment that revealed it
    t: float  # s (simulated): where it was found (a finite time)
    message: str  # names the segment and the field / the numbers
    error: bool  # severity ERROR (else WARN: restarts and late starts re-acquire, nothing is lost)


class Decision(NamedTuple):
    """What to do with one segment.

    ``certify``: give it to the tracker (after ``tracker.taut = None`` if ``reacquire``);
    otherwise, if ``gap_self``, it gets a GAP state (and is not certified), else nothing (an
    ignored duplicate: its sequence number already has its state).  ``missing`` = (first,
    stop): sequences first..stop-1 never arrived, between ``gap_times`` (s); they get GAP states.
    ``withdraw``: the sequence of the previous accepted segment (given to the tracker just
    before this one) whose verdict and configuration changes must be withdrawn, because this
    segment does not continue it (None: nothing to withdraw).
    """

    certify: bool
    reacquire: bool
    gap_self: bool
    missing: tuple[int, int] | None
    gap_times: tuple[float, float]
    faults: tuple[Fault, ...]
    withdraw: int | None = None


class _Order(NamedTuple):
    """Where a valid segment certified next stands in the stream (:meth:`StreamMonitor._order`):
    ``reacquire`` as :attr:`Decision.reacquire`, the ``missing`` sequences and their
    ``gap_times`` (s), the faults to report."""

    reacquire: bool
    missing: tuple[int, int] | None
    gap_times: tuple[float, float]
    faults: list[Fault]


def rounding_allowances(previous: WinchSegment) -> tuple[float, list[float], list[float]]:
    """What rounding can explain between ``previous``'s model end and the next segment's start:
    ``(time s, [length m per cable], [velocity m/s per cable])``.

    With ``u = ROUNDING_ULPS * 2**-52``: the time allowance ``dT = u (|start| + duration)``; per
    cable the length allowance ``u (|rho0| + (|V0| + |Vc - V0|) dt) + max(|V0|, |Vc|) dT`` and
    the velocity allowance ``u (|Vc| + |V0|) + |Vc - V0| / t_a * dT`` (the second terms: how far
    the state moves within the time allowance, for a publisher whose segment times are
    rounded otherwise, e.g. joint_input's nanosecond stamps; |V| <= max(|V0|, |Vc|) and
    |V'| <= |Vc - V0| / t_a over the segment).  Float evaluation, rounded up by a relative
    2**-40 (an allowance, not an enclosure)."""
    u = ROUNDING_ULPS * _EPS
    up = 1.0 + 2.0**-40
    dt, t_a = previous.duration, previous.time_constant
    d_t = u * (abs(previous.start) + abs(dt)) * up
    n = previous.length.size
    vals = previous.packed.tolist()
    rho, vel, cmd = vals[:n], vals[n:2 * n], vals[2 * n:3 * n]
    lengths = [(u * (abs(r) + (abs(v) + abs(c - v)) * dt) + max(abs(v), abs(c)) * d_t) * up
               for r, v, c in zip(rho, vel, cmd)]
    velocities = [(u * (abs(c) + abs(v)) + abs(c - v) / t_a * d_t) * up for v, c in zip(vel, cmd)]
    return d_t, lengths, velocities


_NO_GAP = (math.nan, math.nan)


def _finite(t: float) -> float:
    return t if math.isfinite(t) else 0.0


class StreamMonitor:
    """Sequence, time and value continuity of one winch stream (one instance per subscription).

    Counters (read freely): ``received``, ``accepted`` (given to the tracker), ``gaps`` (stretches
    of the stream across which nothing is certified), ``faults`` (faults with severity ERROR),
    ``missing`` (sequence numbers that never arrived), ``duplicates`` (ignored), ``rejected``
    (invalid, implausible or discontinuous segments), ``restarts``, ``runs``, ``withdrawn``
    (verdicts of accepted segments that the next one did not continue), ``completed`` (runs that
    ended with their last segment, :meth:`end_run`); ``interleaved`` is
    true once the sequence went back ``interleave_count`` times within ``interleave_window``.
    """

    def __init__(self, n_cables: int, plausibility: Plausibility | None = None,
                 settings: StreamSettings | None = None) -> None:
        self.n_cables = int(n_cables)
        self.plausibility = plausibility or Plausibility()
        self.settings = settings or StreamSettings()
        self.received = 0
        self.accepted = 0
        self.gaps = 0
        self.faults = 0
        self.missing = 0
        self.duplicates = 0
        self.rejected = 0
        self.restarts = 0
        self.runs = 0
        self.withdrawn = 0
        self.completed = 0  # runs that ended with their last segment (end_run)
        self.interleaved = False
        self.expected: int | None = None  # next sequence expected (None before the first segment)
        self.last_end: float | None = None  # end of the last accepted segment, s
        self._previous: WinchSegment | None = None  # last accepted segment if it is the predecessor
        self._last_start = 0.0  # start of the last accepted segment, s
        self._regressions: deque[int] = deque()  # `received` counts at which the sequence went back
        self._end_state = np.empty(3 * self.n_cables + 1)  # discontinuity(): the previous model end
        # packed.tolist() of the last segment validated and of the previous accepted one (each
        # with its segment: the floats are read once per segment, not once per rule)
        self._floats: tuple[WinchSegment | None, list[float]] = (None, [])
        self._previous_floats: tuple[WinchSegment | None, list[float]] = (None, [])

    # -- the one segment validator --------------------------------------------------------------
    def validate(self, seg: WinchSegment) -> str:
        """Why ``seg`` cannot be certified on its own ('' if it can): structure (cable count,
        finite values, positive duration / time constant / lengths), then plausibility."""
        try:
            seg.check(self.n_cables)
        except SegmentError as err:  # named as the WinchState message names the field
            return f"segment {err.sequence}: {MESSAGE_FIELDS.get(err.named, err.named)} {err.problem}"
        k = seg.sequence
        if seg.start < 0.0:
            return f"segment {k}: segment_start {seg.start!r} s is negative"
        # plain Python on the packed floats (finite: checked above): numpy calls on a few
        # values cost more than the comparisons
        n = self.n_cables
        packed = seg.packed.tolist()
        self._floats = (seg, packed)
        lo, hi = self.plausibility.length_range
        length = packed[:n]
        if min(length) <= lo or max(length) > hi:
            bad = [i + 1 for i, v in enumerate(length) if not lo < v <= hi]
            return (f"segment {k}: length of cable(s) {bad} ({', '.join(f'{length[i - 1]:.6g}' for i in bad)} m) "
                    f"outside the robot's cable_length_range ({lo:g}, {hi:g}] m")
        vmax = self.plausibility.max_speed
        speeds = packed[n:3 * n]
        if max(speeds) > vmax or -min(speeds) > vmax:
            for name, arr in (("actuator_velocity", speeds[:n]), ("commanded_velocity", speeds[n:])):
                bad = [i + 1 for i, v in enumerate(arr) if abs(v) > vmax]
                if bad:
                    return (f"segment {k}: {name} of cable(s) {bad} ({', '.join(f'{arr[i - 1]:.6g}' for i in bad)} "
                            f"m/s) above the robot's max_cable_speed {vmax:g} m/s")
        return ""

    def discontinuity(self, previous: WinchSegment, seg: WinchSegment) -> str:
        """Why ``seg`` does not continue ``previous`` ('' if it does): time, then lengths and
        velocities against ``previous``'s model at its end, to within the rounding allowances
        (:func:`rounding_allowances`) plus the settings' tolerances (and the measurement bounds).

        Exact segments: a cable whose float model end (the same float operations as the
        publishers') is within half its allowance continues (the float value is within 3.5
        units of roundoff of the magnitude of the exact one, the allowance is 16); any other
        is decided against the outward-rounded enclosure of the exact model end
        (:func:`~cdpr_monitor.winch.length_enclosure`, ``velocity_enclosure``) widened by the
        allowance.  Bounded segments: the float model end, within the allowance plus what the
        bounds let the true values move (as before)."""
        st = self.settings
        k = seg.sequence
        end = previous.end
        dt = float(previous.duration)
        t_allow = ROUNDING_ULPS * _EPS * (abs(previous.start) + abs(dt)) * (1.0 + 2.0**-40) + st.time_tolerance
        if not abs(seg.start - end) <= t_allow + abs(math.nextafter(end, math.inf) - end):
            return (f"segment {k}: starts at {seg.start:.17g} s, previous segment ended at {end:.17g} s "
                    f"(difference {seg.start - end:.3g} s > {t_allow:.3g} s allowed: rounding + "
                    f"time_tolerance {st.time_tolerance:g} s)")
        # previous's model at its end, previous.state_at(dt) (the winch model's one formula)
        n = self.n_cables
        end_state = self._end_state
        state_at(previous.packed, n, dt, end_state)
        model_end = end_state.tolist()
        now = self._floats[1] if self._floats[0] is seg else seg.packed.tolist()
        rho = (self._previous_floats[1] if self._previous_floats[0] is previous else previous.packed.tolist())[:n]
        models = (model_end[:n], model_end[n:2 * n])
        values = (now[:n], now[n:2 * n])
        diffs = [[abs(a - b) for a, b in zip(value, model)] for value, model in zip(values, models)]
        bounded = previous.bounded or seg.bounded
        # the common case first: every difference within half the smallest allowance (lengths:
        # at least u |rho0|; velocities: 0); a sum keeps NaN and inf
        if not bounded and sum(diffs[0]) <= 0.5 * (ROUNDING_ULPS * _EPS * min(rho) + st.length_tolerance) and \
                sum(diffs[1]) <= 0.5 * st.velocity_tolerance:
            return ""
        _, r_allow, v_allow = rounding_allowances(previous)
        if bounded:
            ltol, vtol = self._bounded_tolerances(previous, seg, r_allow, v_allow)
        else:
            ltol = [a + st.length_tolerance for a in r_allow]
            vtol = [a + st.velocity_tolerance for a in v_allow]
        for name, model, value, diff, tols, unit, tol in (
            ("length", models[0], values[0], diffs[0], ltol, "m", st.length_tolerance),
            ("actuator_velocity", models[1], values[1], diffs[1], vtol, "m/s", st.velocity_tolerance),
        ):
            if bounded:
                bad = [j for j, (d, t) in enumerate(zip(diff, tols)) if not d <= t]
            else:  # fast path: within half the allowance (see above), else the enclosure decides
                bad = [j for j, (d, t) in enumerate(zip(diff, tols)) if not d <= 0.5 * t]
                if bad:
                    bad = self._outside_enclosure(previous, name, value, tols, bad)
            if bad:
                # NaN first (as np.argmax), then the largest excess over the cable's allowance
                nan = [j for j in bad if diff[j] != diff[j]]
                i = nan[0] if nan else max(bad, key=lambda j: diff[j] - tols[j])
                how = "rounding + measurement bounds" if bounded else "rounding"
                return (f"segment {k}: {name} of cable {i + 1} starts at {value[i]:.17g} {unit}, the previous "
                        f"segment's model ends at {model[i]:.17g} {unit} (difference {diff[i]:.3g} {unit} > "
                        f"{tols[i]:.3g} {unit} allowed: {how} + {name.split('_')[-1]}_tolerance {tol:g} {unit})")
        return ""

    @staticmethod
    def _outside_enclosure(previous: WinchSegment, name: str, value: list[float], allow: list[float],
                           cables: list[int]) -> list[int]:
        """Of ``cables``, those whose start ``value`` lies outside the outward-rounded enclosure
        of ``previous``'s exact model end (length or actuator_velocity) widened by ``allow``
        (every one if the enclosure cannot be computed, e.g. a non-finite model end)."""
        dt = previous.duration
        try:
            with np.errstate(all="ignore"):
                enc = (length_enclosure if name == "length" else velocity_enclosure)(previous, dt, dt)
            lo, hi = enc.lo.tolist(), enc.hi.tolist()
        except (ArithmeticError, IntervalError, ValueError, OverflowError):
            return cables
        return [j for j in cables if not (lo[j] - allow[j] <= value[j] <= hi[j] + allow[j])]

    def _bounded_tolerances(self, previous: WinchSegment, seg: WinchSegment, r_allow: list[float],
                            v_allow: list[float]) -> tuple[list[float], list[float]]:
        """Per-cable length and velocity tolerances (m, m/s) between segments with measurement
        bounds: the rounding allowances ``r_allow``, ``v_allow`` plus the settings' tolerance
        plus how far the bounds let the true values move (the new segment's errors, and the
        previous segment's errors carried to its end: rho(dt) moves by at most e_rho + e_V dt
        and V(dt) by e_V, plus |Vc - V0| times the spread of psi(dt) and exp(-dt/t_a) over the
        time-constant range)."""
        st = self.settings
        dt = previous.duration
        spread_psi = spread_exp = 0.0
        t_lo, t_hi = previous.time_constant_min, previous.time_constant_max
        if t_lo != t_hi:
            def psi(t: float) -> float:
                return t * (dt / t - (-math.expm1(-dt / t)))
            spread_psi = abs(psi(t_hi) - psi(t_lo))
            spread_exp = abs(math.exp(-dt / t_hi) - math.exp(-dt / t_lo))
        rho_e, vel_e = (a.tolist() for a in previous.errors())
        now_rho_e, now_vel_e = (a.tolist() for a in seg.errors())
        dv = [abs(c - v) for v, c in zip(previous.velocity.tolist(), previous.commanded.tolist())]
        ltol = [st.length_tolerance + r + a + b * dt + d * spread_psi + c
                for a, b, c, d, r in zip(rho_e, vel_e, now_rho_e, dv, r_allow)]
        vtol = [st.velocity_tolerance + r + b + d * spread_exp + c
                for b, c, d, r in zip(vel_e, now_vel_e, dv, v_allow)]
        return ltol, vtol

    # -- the stream ------------------------------------------------------------------------------
    def accept(self, seg: WinchSegment) -> Decision:
        """Decide on the next received segment (in reception order) and update the state."""
        self.received += 1
        k = int(seg.sequence)
        why = self.validate(seg)
        if why:
            return self._bad_data(seg, k, why)
        order = self._order(seg, k)
        if isinstance(order, Decision):  # not certified: a duplicate, or a discontinuity
            return order
        self.accepted += 1
        self.expected = k + 1
        self.last_end = seg.end
        self._last_start = seg.start
        self._previous = seg
        self._previous_floats = self._floats
        return Decision(True, order.reacquire, False, order.missing, order.gap_times, tuple(order.faults))

    def _bad_data(self, seg: WinchSegment, k: int, why: str) -> Decision:
        """The decision on a segment with bad data (``why``): ignored if its sequence is past
        (a late copy), else a GAP state, with the missing sequences before it."""
        self.rejected += 1
        self.faults += 1
        expected = self.expected
        if expected is not None and 0 < k < expected:  # a late copy: its sequence has its state
            return Decision(False, False, False, None, _NO_GAP, (Fault(
                BAD, k, _finite(seg.start), f"bad data: {why} (sequence {k} already past: ignored)", True),))
        self.gaps += 1
        missing: tuple[int, int] | None = None
        gap_times = _NO_GAP
        if expected is not None and k > expected:
            self.missing += k - expected
            missing = (expected, k)
            t_prev = self.last_end if self.last_end is not None and self._previous is not None else math.nan
            gap_times = (t_prev, _finite(seg.start))
        self.expected = k + 1
        self._previous = None
        return Decision(False, False, True, missing, gap_times,
                        (Fault(BAD, k, _finite(seg.start), f"bad data: {why}", True),))

    def _order(self, seg: WinchSegment, k: int) -> _Order | Decision:
        """Where a valid segment stands in the stream: the first of a run, a restart, a
        duplicate (a Decision: ignored), after missing sequences, after a rejected one, or the
        next one, checked for continuity with its predecessor (a Decision when it does not
        continue it)."""
        expected, last_end = self.expected, self.last_end
        faults: list[Fault] = []
        if expected is None:
            self.runs += 1
            if k != 0 or seg.start != 0.0:  # segments before it are not ours to certify: a gap
                self.gaps += 1
                faults.append(Fault(LATE_START, k, seg.start, f"stream starts at segment {k} (t = "
                                    f"{seg.start:.9g} s), not at segment 0 at t = 0: re-acquiring", False))
                return _Order(True, None, _NO_GAP, faults)
            return _Order(False, None, _NO_GAP, faults)
        if (k == 0 and expected > 0) or (k >= expected and last_end is not None and seg.start < self._last_start):
            self.restarts += 1
            self.runs += 1
            self._regressed(faults, k, seg.start)
            after = f"after segment {expected - 1}" + (f" (ended at t = {last_end:.9g} s)" if last_end is not None
                                                        else "")
            faults.append(Fault(RESTART, k, seg.start, f"segment {k} at t = {seg.start:.9g} s {after}: the "
                                "publisher restarted, a new run: re-acquiring", False))
            return _Order(True, None, _NO_GAP, faults)
        if k < expected:
            self.duplicates += 1
            self.faults += 1
            self._regressed(faults, k, seg.start)
            faults.append(Fault(DUPLICATE, k, seg.start, f"segment {k}: duplicate or out of order (expected "
                                f"{expected}); ignored", True))
            return Decision(False, False, False, None, _NO_GAP, tuple(faults))
        if k > expected:
            self.missing += k - expected
            self.gaps += 1
            self.faults += 1
            t_prev = last_end if last_end is not None and self._previous is not None else math.nan
            faults.append(Fault(MISSING, k, seg.start, f"segments {expected}..{k - 1} missing (between t = "
                                f"{t_prev:.9g} s and {seg.start:.9g} s): re-acquiring", True))
            return _Order(True, (expected, k), (t_prev, seg.start), faults)
        if self._previous is None:
            return _Order(True, None, _NO_GAP, faults)  # the predecessor was rejected or lost: nothing to check
        refused = self._continues(seg, k)
        return _Order(False, None, _NO_GAP, faults) if refused is None else refused

    def _continues(self, seg: WinchSegment, k: int) -> Decision | None:
        """None if ``seg`` continues the previous accepted segment, else the decision that
        rejects it and withdraws the previous one's verdict."""
        assert self._previous is not None
        why = self.discontinuity(self._previous, seg)
        if not why:
            return None
        self.rejected += 1
        self.gaps += 1
        self.faults += 1
        self.withdrawn += 1
        self.expected = k + 1
        withdrawn = int(self._previous.sequence)
        self._previous = None
        return Decision(False, False, True, None, _NO_GAP, (Fault(
            DISCONTINUOUS, k, seg.start, f"{why}: not certified, re-acquiring; the verdict of segment "
            f"{withdrawn} is withdrawn", True),), withdrawn)

    def skip(self, first: int, stop: int) -> Decision:
        """Sequences ``first..stop-1`` will never be seen (dropped before they reached this
        monitor): a Decision whose ``missing`` is what of them is still ahead (GAP states), and
        the next segment re-acquires.  Counted in ``missing`` and ``gaps``, not in ``faults`` (the
        caller reports the drop)."""
        expected = self.expected if self.expected is not None else first
        self._previous = None
        if stop <= expected:
            return Decision(False, False, False, None, _NO_GAP, ())
        self.missing += stop - expected
        self.gaps += 1
        t_prev = self.last_end if self.last_end is not None else math.nan
        self.expected = stop
        return Decision(False, False, False, (expected, stop), (t_prev, math.nan), ())

    def end_run(self) -> None:
        """The run ended (its publisher marked its last segment): the next segment starts a new
        run, checked as the first segment of a stream (sequence 0 at t = 0 is no fault; it is
        not a restart).  Counted in ``completed``."""
        self.completed += 1
        self.expected = None
        self.last_end = None
        self._previous = None

    def break_continuity(self, sequence: int | None = None) -> None:
        """Nothing certified across this point (an internal error of the caller): the next
        segment re-acquires.  ``sequence``: the segment the caller could not handle (it gave it a
        GAP state itself): if it is the next one expected it is not reported missing again (any
        other number, read from a malformed message, is not trusted); None if unknown."""
        self._previous = None
        if sequence is not None and sequence == (self.expected if self.expected is not None else 0):
            self.expected = sequence + 1

    def _regressed(self, faults: list[Fault], k: int, t: float) -> None:
        st = self.settings
        marks = self._regressions
        marks.append(self.received)
        while marks and marks[0] <= self.received - st.interleave_window:
            marks.popleft()
        if len(marks) >= st.interleave_count and not self.interleaved:
            self.interleaved = True
            self.faults += 1
            faults.append(Fault(INTERLEAVED, k, _finite(t), f"the sequence went back {len(marks)} times within "
                                f"{st.interleave_window} segments: several publishers on one stream?", True))


def gap_sequences(decision: Decision, cap: int) -> range:
    """The missing sequences of ``decision`` that get a GAP state: at most ``cap`` (the first)."""
    if decision.missing is None:
        return range(0)
    first, stop = decision.missing
    return range(first, min(stop, first + cap))


class Gap(NamedTuple):
    """A CableState with status GAP that a :class:`Decision` calls for: nothing is certified for
    segment ``sequence`` in [t_start, t_end] s; ``reason`` says why."""

    sequence: int
    t_start: float
    t_end: float
    reason: str


class WithdrawnVerdict(NamedTuple):
    """The verdict on segment ``sequence`` withdrawn because segment ``revealed_by`` does not
    continue its data (``reason``: the stream check); ``report``: that verdict's report if it is
    the one the caller gave last (its changes are withdrawn with it), else None (not known)."""

    sequence: int
    revealed_by: int
    reason: str
    report: SegmentReport | None


class Applied(NamedTuple):
    """What one :class:`Decision` came to (:func:`apply`), in the order it is published:
    ``withdrawn`` (or None), the ``gaps`` (the missing segments', then the segment's own), the
    tracker's ``report`` (None: not certified); ``error``: what the tracker raised (the report
    is then FAILED, the tracker re-acquires); ``last``: the report a withdrawal at the next
    segment refers to (pass it as ``last`` then)."""

    withdrawn: WithdrawnVerdict | None
    gaps: tuple[Gap, ...]
    report: SegmentReport | None
    error: Exception | None
    last: SegmentReport | None


def missing_gaps(decision: Decision, cap: int) -> tuple[Gap, ...]:
    """The GAP states of the segments that never arrived (at most ``cap``, the first), between
    ``decision.gap_times``."""
    if decision.missing is None:
        return ()
    t_prev, t_next = decision.gap_times
    first, stop = decision.missing
    why = f"segments {first}..{stop - 1} missing"
    return tuple(Gap(k, t_prev, t_next, why) for k in gap_sequences(decision, cap))


def apply(decision: Decision, seg: WinchSegment, tracker: Tracker, last: SegmentReport | None,
          max_gap_states: int) -> Applied:
    """Apply the stream's decision on ``seg``, the one step of the certifier node and of
    ``analyze --recertify``: the withdrawal of ``last`` (the report of the segment given to the
    tracker before, or None) if ``seg`` does not continue it; GAP states for the missing
    segments (at most ``max_gap_states``) and for ``seg`` itself if it is not certified; else
    ``tracker.process(seg)`` (after ``tracker.taut = None`` if the decision re-acquires), a
    tracker exception turned into a FAILED report (and ``tracker.taut = None``: re-acquire)."""
    d = decision
    withdrawn = None
    if d.withdraw is not None:
        known = last if last is not None and last.sequence == d.withdraw else None
        withdrawn = WithdrawnVerdict(d.withdraw, seg.sequence, d.faults[0].message, known)
        last = None
    gaps = missing_gaps(d, max_gap_states)
    if d.gap_self:
        t = seg.start if math.isfinite(seg.start) else 0.0
        gaps += (Gap(seg.sequence, t, t + seg.duration, d.faults[0].message),)
    if not d.certify:
        return Applied(withdrawn, gaps, None, None, last)
    if d.reacquire:
        tracker.taut = None
    error = None
    try:
        rep = tracker.process(seg)
    except Exception as err:
        error = err
        tracker.taut = None
        rep = SegmentReport(seg.sequence, seg.start, seg.end, Status.FAILED, None, None, (), 0,
                            f"internal error: {err!r}")
    return Applied(withdrawn, gaps, rep, error, rep)
