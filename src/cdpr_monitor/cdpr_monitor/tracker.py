"""Tracking the cable configuration along a trajectory (sections II-F to II-I).

:class:`Tracker` consumes winch segments in order.  Over each segment it
certifies the current configuration C with adaptive halving of the time step
(from the remaining part of the segment down to ``epsilon``).  When C cannot be
certified on a step shorter than ``epsilon`` it locates the change:

* the end point ``b`` of the short step is certified on its own; if C is
  certified UNFEASIBLE there with exactly one violated cable, the first time C
  stops holding lies in ``(a, b]`` (C is certified feasible up to ``a``): that is
  the certified event-time enclosure.  A slack cable with negative margin is a
  *gained* dominant cable (cause CABLE_BECAME_TAUT), a dominant cable with
  negative tension a *lost* one (TENSION_REACHED_ZERO);
* the successor configuration is chosen as in II-H (:meth:`Tracker._successor`):
  every candidate (C plus the gained cable, minus at most one cable, then 5-cable
  ones; or C minus the lost cable) is certified at ``t_alpha = b + probe`` and,
  while that does not decide, at later times up to ``successor_window`` after
  ``b``; the successor is UNIQUE (certified) when one candidate is FEASIBLE, every
  other is certified UNFEASIBLE or has no solution near the pose, and nothing but
  the changing cables changes in between; otherwise AMBIGUOUS (named), a
  certified QUASI_STATIC_END (every candidate unfeasible: the platform leaves
  the quasi-static regime), FAILED (none certified) or OVERCONSTRAINED (several
  cables violated at once, or several successors feasible).

Nothing is guessed: without a configuration the tracker has none until
:meth:`Tracker.acquire` certifies exactly one (a REACQUIRED change), or, at rest
(no candidate FEASIBLE), one NEAR_TAUT, the change naming the configurations that
differ from it only in near-taut cables (:mod:`cdpr_monitor.acquisition`, "At rest").  A configuration
declared at the start (:func:`initial_tracker`, or ``Tracker.taut`` set before the first
segment) is certified at the first segment's start s = 0 before the tracker goes on in it
(:attr:`Tracker.declared_start`, a :class:`~cdpr_monitor.verdict.DeclaredStart`): proved
(FEASIBLE, or NEAR_TAUT at rest), or refused, naming the certified violations, and then
acquired instead (:meth:`Tracker.acquire`).  C is *continuous* (its changes certifiable) only
from a certified start on: a proved FEASIBLE start, an acquisition, a certified successor.

Bounded work: every segment (its acquisition included) may use at most
``max_certifications`` certifications; when that bound is reached the segment is
UNCERTAIN from that time on ("work bound reached"), the tracker keeps C and goes
on with the next segment, and C is no longer *continuous*: a later change of C
is reported with ``certified=False`` (C may have changed on the uncertified part).

At rest (NEAR_TAUT, see :mod:`cdpr_monitor.certify`): a step on which C's pose
and tensions are certified and every undecided slack margin lies within
``[-delta, delta]`` is accepted without halving when it follows a near-taut
piece; the first such piece is an uncertain stretch found by the usual location
(halving to ``epsilon``, the bracket end moved while C is undecided at it) that
is certified NEAR_TAUT as a whole and ends where C is NEAR_TAUT at a point.  The
near-taut stretch is not certified FEASIBLE time: it breaks C's continuity
exactly as an uncertain stretch does (an event located after it in the same
segment has a bracket starting at the stretch; after the segment's end, events
are uncertified and their bracket starts at :attr:`Tracker.hole_since`).
"""

from __future__ import annotations

import decimal
import math
from dataclasses import dataclass, field
from itertools import combinations
from math import comb
from typing import NamedTuple

import numpy as np

from . import acquisition as _acq
from .acquisition import AcquisitionRegion, Branch
from .certify import certify_configuration, check_backend
from .fastcert import _FEAS as _FEAS_CODE
from .fastcert import (
    _METHODS,
    C_STATUS,
    C_Y_WRITTEN,
    _keep_preconditioner,
    certify_configuration_fast,
    taut_array,
    verdict_of,
)
from .fastrun import STOP_COUNT, STOP_VERDICT, run_segments
from .interval import Interval, IntervalError, format_time
from .kinematics import distances_interval
from .model import Model
from .params import TrackerParams, configuration_label
from .settings import TRACKER, TRACKER_INTERNAL
from .statics import no_equilibrium_near, stability_float
from .verdict import (
    Cause,
    ConfigurationChange,
    DeclaredStart,
    Failure,
    SegmentReport,
    Status,
    Successor,
    Verdict,
    bounds_time_range,
    segment_time_range,
    worse,
)
from .winch import WinchSegment, length_enclosure
from .workspace import Data

__all__ = [
    "Cause",
    "ConfigurationChange",
    "DeclaredStart",
    "SegmentReport",
    "StepCeiling",
    "Successor",
    "Tracker",
    "TrackerSettings",
    "WorkBoundReached",
    "bounds_time_range",
    "change_width_bound",
    "initial_tracker",
    "segment_time_range",
]


@dataclass(frozen=True)
class TrackerSettings:
    """Settings of the tracking.  Those of a tracker file are declared (type, default, unit,
    range, description) in :data:`cdpr_monitor.settings.TRACKER`, under the file's key or the
    attribute name its :attr:`~cdpr_monitor.settings.Setting.field` gives; their defaults are
    taken from it and their values checked against it
    (:class:`~cdpr_monitor.settings.SettingError`).

    ``epsilon`` (s): smallest step of the adaptive halving; ``max_depth``: most
    halvings of one step; ``max_certifications``: the per-segment work bound;
    ``near_taut`` (m): the tolerance delta of the NEAR_TAUT status; ``backend``:
    the certification backend (:data:`cdpr_monitor.certify.BACKENDS`, checked here:
    :class:`~cdpr_monitor.certify.BackendError`).  Not in a tracker file, declared in
    :data:`cdpr_monitor.settings.TRACKER_INTERNAL`: ``method``, ``successor_window``,
    ``successor_radius``, ``backend``.
    """

    epsilon: float = TRACKER.default("epsilon")
    max_depth: int = TRACKER.default("max_subdivision_depth")
    inflation: float = TRACKER.default("krawczyk_inflation")
    successor_probe: float = TRACKER.default("successor_probe")
    method: str = TRACKER_INTERNAL.default("method")
    max_certifications: int = TRACKER.default("max_certifications")
    near_taut: float = TRACKER.default("near_taut_tolerance")
    acquisition_limit: int = TRACKER.default("acquisition_limit")  # most certifications of one Tracker.acquire
    # s after the bracket where the successor may be certified
    successor_window: float = TRACKER_INTERNAL.default("successor_window")
    # m: "near the pose": a candidate without equilibrium (tensions >= 0) at every pose
    # within this distance (each coordinate of the 4 reference points) is excluded
    successor_radius: float = TRACKER_INTERNAL.default("successor_radius")
    # Tracker.acquire: "local" (from the pose guess) or "wide" (also from the guess rotated
    # about the vertical by multiples of acquisition_yaw_step degrees; cdpr_monitor.acquisition)
    acquisition_search: str = TRACKER.default("acquisition_search")
    acquisition_yaw_step: float = TRACKER.default("acquisition_yaw_step")
    # m: the local search takes a configuration only if its certified pose box lies within
    # this distance of the pose guess (each coordinate of the 4 reference points); one
    # farther away is another equilibrium branch of the same lengths, reported, not taken
    acquisition_reach: float = TRACKER.default("acquisition_reach")
    # most segments between two acquisition attempts while the track stays lost (the wait
    # doubles after each failed attempt, from 1: bounded cost per segment when nothing
    # can be certified, e.g. coarse measured inputs); 1 = an attempt on every segment
    acquisition_backoff: int = TRACKER.default("acquisition_backoff")
    backend: str = TRACKER_INTERNAL.default("backend")
    # m: a successor candidate certified FEASIBLE counts as a successor of a change only if its
    # certified pose box lies within this distance of the pose at the event (each coordinate of
    # the 4 reference points; Tracker._successor); one farther away is another equilibrium branch
    successor_reach: float = TRACKER.default("successor_reach")

    def __post_init__(self) -> None:
        check_backend(self.backend)
        TRACKER.check_object(self)
        TRACKER_INTERNAL.check_object(self)

    @classmethod
    def from_params(cls, tracker: TrackerParams, backend: str = TRACKER_INTERNAL.default("backend")) -> TrackerSettings:
        """From a tracker file's settings, with the given backend."""
        return cls(backend=backend, **{s.attribute: getattr(tracker, name) for name, s in TRACKER.items()})


# the segment's status when a change leaves the tracker without a configuration
_LOST_STATUS = {
    Successor.SIMULTANEOUS: Status.OVERCONSTRAINED,  # several cables at once
    Successor.AMBIGUOUS: Status.OVERCONSTRAINED,  # several successors feasible
    Successor.NONE_CERTIFIED: Status.FAILED,
    Successor.NO_QUASI_STATIC: Status.UNCERTAIN,  # a certified event; nothing holds after it
    Successor.UNIQUE: Status.FAILED,  # (not reached)
}


_FEASIBLE = Status.FEASIBLE
_new_tuple = tuple.__new__
if len(SegmentReport._fields) != 11:  # pragma: no cover (Tracker._advance builds it by position)
    raise ImportError("tracker: SegmentReport has a new field; Tracker._advance builds it by position")
if Verdict._fields != ("status", "geometric", "static", "taut", "s_lo", "s_hi", "box", "tensions", "margins",
                       "violated", "straddling", "reason", "z", "room", "near_taut", "failure"):  # pragma: no cover
    raise ImportError("tracker: Verdict's fields changed; _merge builds it by position")


class WorkBoundReached(Exception):
    """Raised by :meth:`Tracker._certify` when the segment's work bound is used up."""


_wrap_segment = WinchSegment._wrap


class SegmentRun(NamedTuple):
    """What :meth:`Tracker.process_run` did: ``processed`` segments (from its first on), their
    reports and segments (all of them with ``keep``, else only the last one's when it left the
    compiled path), and the packed state at the end of the last one (``None`` when only the
    first was processed, by :meth:`Tracker.process`: the controller's own end state is it)."""

    processed: int
    reports: list[SegmentReport]
    segments: list[WinchSegment]
    end_state: np.ndarray | None


class _CompiledRun(NamedTuple):
    """The output of one :func:`cdpr_monitor.fastrun.run_segments` call: segment j and its
    verdict on demand."""

    taut: tuple[int, ...]
    first: WinchSegment
    period: float  # s
    m: int
    nz: int
    near_taut: float  # m
    states: np.ndarray  # (count + 1, 3 m + 1), read-only
    codes: np.ndarray
    outs: np.ndarray

    def times(self, j: int) -> tuple[float, float]:
        """Start and duration (s) of segment j of the run, as the controller computes them."""
        if j == 0:
            return self.first.start, self.first.duration
        k = self.first.sequence + j
        start = k * self.period
        return start, (k + 1) * self.period - start

    def segment(self, j: int) -> WinchSegment:
        """Segment j of the run (0: ``first``), as the controller builds it."""
        if j == 0:
            return self.first
        start, duration = self.times(j)
        k, f, m, row = self.first.sequence + j, self.first, self.m, self.states[j]
        if not f.bounded:
            return _wrap_segment(k, start, duration, f.time_constant, row, m)
        return WinchSegment(k, start, duration, f.time_constant, row[:m], row[m : 2 * m], row[2 * m : 3 * m],
                            f.length_error, f.velocity_error, f.time_constant_range)

    def verdict(self, j: int) -> Verdict:
        """The verdict of segment j's certification over its whole length."""
        return verdict_of(self.taut, 0.0, self.times(j)[1], self.codes[j].tolist(), self.outs[j], self.nz, self.m,
                          self.near_taut)


class _PoseLost(Exception):
    """C's pose is not certified at a single time s of the segment."""

    def __init__(self, s: float, reason: str) -> None:
        super().__init__(reason)
        self.s = s
        self.reason = reason


class _Undecidable(Exception):
    """A bounded segment after an UNCERTAIN one: C is not decided at its end either."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


class _Location(NamedTuple):
    """What :meth:`Tracker._locate` found on a failed short step, and where the tracking goes on.

    ``outcome``: None (the step certified in pieces), the description of an uncertain stretch
    (C still holds at its end, the stretch is not certified), or the located change;
    ``end`` (s, segment offset): the bracket's end b' (where C was last certified at a point),
    or after a change followed into its successor, the time the successor was certified."""

    outcome: ConfigurationChange | str | None
    end: float


@dataclass(slots=True)
class _Walk:
    """The state of :meth:`Tracker._steps` along one segment: ``s`` (s, segment offset) the time
    C is followed up to, ``h`` (s) the next step, ``shortest`` (s) the failed step length that is
    located (-1: not computed yet), ``depth`` the halvings of the current step; what the report
    gathers (events, status, reasons, the merged verdict, ``subdivisions`` the steps tried); the
    hole not yet resolved (``stretch_start``, ``pending``: the descriptions of its uncertain
    parts); rest: ``near_s`` (s ends a near-taut piece), ``near_part`` (a near-taut piece not
    inside a certified event bracket) and its ``near_reason``."""

    s: float
    h: float
    shortest: float
    near_s: bool
    start: float  # s: the segment's start time (absolute)
    approach: int = -1  # the cable whose predicted crossing the steps approach (-1: none)
    events: list[ConfigurationChange] = field(default_factory=list)
    status: Status = Status.FEASIBLE
    reasons: list[str] = field(default_factory=list)
    merged: Verdict | None = None
    subdivisions: int = 0
    depth: int = 0
    stretch_start: float | None = None
    pending: list[str] = field(default_factory=list)
    near_reason: str = ""
    near_part: bool = False

class _BracketEnd(NamedTuple):
    """The end b' of a change bracket (s, segment offset) and C's verdict at that point."""

    verdict: Verdict
    b: float


class _Bracket(NamedTuple):
    """A located change of C: certified UNFEASIBLE at b (segment offset, s), certified on
    [.., lower]; [t_lo, t_hi] the enclosure of the event time (absolute, s, rounded outward);
    ``certified_before``: C certified as holding up to the bracket (else ``note`` says why not)."""

    t_lo: float
    t_hi: float
    lower: float
    b: float
    certified_before: bool
    note: str


class _Candidates(NamedTuple):
    """The successor candidates of a change of one cable (II-H, II-E): its ``cause``, the
    candidates certified first and the 5-cable ones tried ``later`` (when every first one is
    certified UNFEASIBLE)."""

    cause: Cause
    first: list[tuple[int, ...]]
    later: list[tuple[int, ...]]


class _Candidates6And5(NamedTuple):
    """What :meth:`Tracker._candidates_at` found at one time: the candidates certified FEASIBLE
    (near enough), those not decided, the distinct FEASIBLE ``branches`` (wide search), every
    candidate ``tried``, the (distance m, configuration) of FEASIBLE ones beyond the reach
    (local search), the undecided ones with a float solution (``open_``), the NEAR_TAUT ones."""

    feasible: list[Verdict]
    undecided: list[tuple[int, ...]]
    branches: list[Branch]
    tried: list[tuple[int, ...]]
    far: list[tuple[float, tuple[int, ...]]]
    open_: list[Verdict]
    near: list[Verdict]


class _SuccessorSearch(NamedTuple):
    """What :meth:`Tracker._successor` found: the ``kind`` of successor, the FEASIBLE candidate
    (or None), the candidates not certified UNFEASIBLE besides it, the segment offset ``s``
    (s) where they were certified, the descriptions of the FEASIBLE candidates set aside."""

    kind: Successor
    nxt: Verdict | None
    others: list[Verdict]
    s: float
    aside: list[str]


_POINT_CHECK_DEPTH = 4  # halvings with the pose test failing before the point s is tried
_LONGEST_MOVE = 1e-4  # s: Tracker._locate moves a bracket's end by steps below this (exact segments)


def _down(x: float) -> float:
    return float(np.nextafter(x, -np.inf))


def _up(x: float) -> float:
    return float(np.nextafter(x, np.inf))


def _growth(v: Verdict) -> float:
    """Step growth after a certified step: large when every sign was decided with
    room to spare (lower bound >= 2 widths), small when a bound was tight; this
    only saves failed attempts, it has no bearing on what is certified."""
    room = v.room
    return 2.0 if room >= 2.0 else 1.5 if room >= 1.0 else 1.2


@dataclass
class StepCeiling:
    """The step rule's memory of steps that failed (it saves failed attempts only: every step is
    certified as usual, whatever its length).

    After a step of length ``L`` (s) failed Krawczyk's test (the pose box over the step did not
    contract) or left a sign undecided, and was halved, the grown steps stay below ``L`` (at
    :data:`_BELOW` of it) until ``backoff`` certified steps later; then ``L`` is tried again (a
    probe).  A probe that fails doubles ``backoff`` (up to :data:`_BACKOFF_MAX`): a fast stretch
    of motion settles at a length that certifies, with one failed probe per ``backoff`` steps; a
    probe certified over ``L`` resets it to 2, so sporadic failures cost what they did before."""

    length: float = math.inf  # s: the shortest failed step since the last probe (inf: none)
    streak: int = 0  # certified steps since it was set
    backoff: int = 2  # certified steps before the next probe
    probe: float = 0.0  # s: the failed length a probe is trying again (0: no probe running)

    def failed(self, length: float) -> None:
        """A step of ``length`` (s) failed (:data:`_CEILING_FAILURES`) and is halved."""
        if self.probe > 0.0:
            self.backoff = min(2 * self.backoff, _BACKOFF_MAX)
            self.probe = 0.0
        self.length = min(self.length, length)
        self.streak = 0

    def grown(self, h: float, growth: float, length: float) -> float:
        """The next step (s) after a step of nominal length ``h`` (s) certified on ``length``
        (s: shorter than ``h`` at a segment's end) and its growth."""
        g = growth * h
        if self.length < math.inf:
            self.streak += 1
            if self.streak >= self.backoff:
                self.probe, self.length = self.length, math.inf
            elif g > _BELOW * self.length:
                g = max(h, _BELOW * self.length)
        elif self.probe > 0.0 and length >= self.probe:
            self.backoff, self.probe = 2, 0.0
        return g


_BACKOFF_MAX = 64  # certified steps between probes of a length that keeps failing
_BELOW = 0.75  # the grown steps' cap below a failed length (share of it)
_TAIL = 1e-6  # a step that would end this close before the segment's end (share of its duration) ends there

#: the failures that set the ceiling (not NEAR_TAUT at rest, nor a failed Newton's method)
_CEILING_FAILURES = frozenset((Failure.KRAWCZYK_FAILED, Failure.SIGNS))


_PREDICTED_SHARE = 0.9  # of the predicted time to a crossing: the step the prediction takes


def _crossing_distance(
    prev: Verdict | None, prev_start: float, last: Verdict | None, last_start: float, j: int,
    taut: tuple[int, ...], s: float,
) -> float:
    """The time (s) from the absolute time ``s`` to where cable ``j``'s sign quantity in
    configuration ``taut`` (its slack margin, m, or its tension, N) reaches 0 on the line through
    the midpoints of its enclosures on the last two steps certified FEASIBLE (``prev`` then
    ``last``: adjacent, ``last`` ending at ``s``; their segments start at ``prev_start``,
    ``last_start``); 0 when there is no such line or it does not fall towards 0.  Floats, no
    rigour needed: it only chooses where steps end (:meth:`Tracker._shorter_step`)."""
    if prev is None or last is None or prev.taut != taut or last.taut != taut:
        return 0.0
    a1, b1 = prev_start + prev.s_lo, prev_start + prev.s_hi
    a2, b2 = last_start + last.s_lo, last_start + last.s_hi
    tol = 1e-3 * (b2 - a2)
    if not (abs(b1 - a2) <= tol and abs(b2 - s) <= tol and b2 > a2 and b1 > a1):
        return 0.0
    dominant = j in taut
    e1 = prev.tensions if dominant else prev.margins
    e2 = last.tensions if dominant else last.margins
    if e1 is None or e2 is None:
        return 0.0
    g1 = 0.5 * (float(e1.lo[j]) + float(e1.hi[j]))
    g2 = 0.5 * (float(e2.lo[j]) + float(e2.hi[j]))
    if not g1 > g2 > 0.0:
        return 0.0
    m2 = 0.5 * (a2 + b2)
    d = m2 + g2 * (m2 - 0.5 * (a1 + b1)) / (g1 - g2) - s
    return d if d > 0.0 else 0.0


def _reaches_end(end: float, dur: float) -> bool:
    """A step ending at ``end`` (s, segment offset) ends the segment of ``dur`` (s): at or after its
    end, or within :data:`_TAIL` of it (the float sums of the steps fall a few ulps short of dur; a
    last step that short would cost a certification)."""
    return end >= dur - _TAIL * dur


def _hull(a: Interval, b: Interval) -> Interval:
    """:func:`~cdpr_monitor.interval.hull` of two Intervals of one shape (two numpy
    calls, no conversions: the tracker merges a verdict per certified step)."""
    out = Interval.__new__(Interval)
    out.lo = np.minimum(a.lo, b.lo)
    out.hi = np.maximum(a.hi, b.hi)
    return out


def _merge(a: Verdict | None, b: Verdict) -> Verdict:
    """Hull of two FEASIBLE or NEAR_TAUT verdicts of the same configuration on
    adjacent intervals (NEAR_TAUT if either is, with both near-taut sets)."""
    if a is None or a.taut != b.taut or a.box is None or b.box is None:
        return b
    assert a.tensions is not None and b.tensions is not None
    assert a.margins is not None and b.margins is not None
    near = tuple(sorted(set(a.near_taut) | set(b.near_taut))) if a.near_taut or b.near_taut else ()
    # b with the hulls (and the near-taut fields below), built as one tuple in the field order
    # of Verdict (what b._replace(...) builds, without its per-field bookkeeping: one merge
    # per certified step)
    status, geometric, straddling, reason, near_taut = b.status, b.geometric, b.straddling, b.reason, b.near_taut
    if near and status != Status.NEAR_TAUT:
        status, geometric, straddling, near_taut, reason = a.status, a.geometric, near, near, a.reason
    elif near:
        straddling = near_taut = near
    return _new_tuple(Verdict, (
        status, geometric, b.static, b.taut, min(a.s_lo, b.s_lo), b.s_hi, _hull(a.box, b.box),
        _hull(a.tensions, b.tensions), _hull(a.margins, b.margins), b.violated, straddling, reason, b.z,
        min(a.room, b.room), near_taut, b.failure,
    ))


@dataclass
class Tracker:
    """Online tracker of the cable configuration (one instance per run)."""

    model: Model
    settings: TrackerSettings
    taut: tuple[int, ...] | None
    guess: np.ndarray  # approximate solution (12 or 12 + n)
    data: Data = field(init=False)  # the model's workspace, Data(model)
    segments: int = 0
    last_sequence: int | None = None
    # C certified without a hole since the last change (False until a certified start: a
    # declared start proved FEASIBLE at s = 0, an acquisition, a certified successor)
    _continuous: bool = False
    _step: float = 0.0  # last certified step length (s), carried over segments
    _ceiling: StepCeiling = field(default_factory=StepCeiling)
    _work: int = 0  # certifications made for the current segment
    _limit: int | None = None  # the work bound while process() runs (direct calls are unbounded)
    _near_end: bool = False  # the last segment ended with a near-taut piece
    hole_since: float | None = None  # absolute time (s) since which C is not continuous
    acquisition: ConfigurationChange | None = None  # outcome of the last acquire()
    acquisition_region: AcquisitionRegion | None = None  # what that outcome covers
    _exclusions: dict[tuple[tuple[int, ...], bytes], bool] = field(default_factory=dict)
    # the configuration whose float solution carries the pose guess while the track is lost
    _guide: tuple[int, ...] | None = None
    _prev_uncertain: bool = False  # the last segment's status was UNCERTAIN
    _failed_acquisitions: int = 0  # consecutive failed attempts of the current loss
    _acquisition_wait: int = 0  # segments to skip before the next attempt
    _rest_taut: tuple[int, ...] | None = None  # configuration of the last NEAR_TAUT segment (acquire's preference)
    # the check of the configuration declared at the start (None: none was declared, or the
    # first segment has not come yet); made once, at the first segment
    declared_start: DeclaredStart | None = None
    _start_checked: bool = False
    # segments that reached the work bound (max_certifications) and the sequence number and
    # end time (s) of the last one (the certifier's /diagnostics name it)
    work_bound_segments: int = 0
    work_bound_last: tuple[int, float] | None = None
    _bound_hit: bool = False  # the current segment reached the work bound
    # the last two steps certified FEASIBLE and their segments' start times (s): the points of
    # the crossing prediction (:func:`_crossing_distance`)
    _last: Verdict | None = None
    _last_start: float = 0.0
    _prev: Verdict | None = None
    _prev_start: float = 0.0

    def __post_init__(self) -> None:
        self.data = Data(self.model)

    # -- public API ---------------------------------------------------------------
    @property
    def start_pending(self) -> bool:
        """A declared configuration waits for its check at the first segment (:attr:`declared_start`)."""
        return not self._start_checked and self.taut is not None

    def process(self, seg: WinchSegment) -> SegmentReport:
        """Certify one segment (segments must come in order, without gaps).

        Raises ``ValueError`` for a segment with bad data (see
        :meth:`WinchSegment.check`); the tracker's state is then unchanged.
        """
        seg.check(self.model.n_cables)
        self.segments += 1
        self.last_sequence = seg.sequence
        self._work = 0
        self._limit = self.settings.max_certifications
        self._bound_hit = False
        try:
            refused = None
            if not self._start_checked:
                self._start_checked = True
                if self.taut is not None:
                    refused = self._check_start(seg)
            rep = self._advance(seg) if self.taut is not None else self._process(seg)
            return rep if refused is None else _with_refusal(rep, refused)
        finally:
            self._limit = None

    def process_run(self, first: WinchSegment, count: int, period: float, keep: bool = False) -> SegmentRun:
        """:meth:`process` of ``first`` and of the ``count - 1`` segments that continue it inside
        one period of the controller's outer loop (sequence numbers on, start ``k period``, each
        one's state the last one's at its end: :data:`cdpr_monitor.winch.state_at`), the common
        case in compiled code (:mod:`cdpr_monitor.fastrun`): while a segment's carried step covers
        it and is certified FEASIBLE, or NEAR_TAUT after a near-taut piece (at rest, accepted as
        :meth:`_steps` accepts it), nothing returns to Python.  The first segment that leaves
        that path, if any, is processed as :meth:`process` does, from its verdict, and ends the
        run.  With measurement bounds, the next segments have ``first``'s.  Every certificate,
        report and state is the one :meth:`process` gives segment by segment.  Falls back to
        :meth:`process` of ``first`` alone where the compiled path does not apply (no
        configuration, a declared start unchecked, not the compiled backend, no work allowed).
        ``keep``: build every report and segment (else only those of the near-taut segments and of
        the segment that left the fast path)."""
        if count < 1 or not self._compiled_run_applies():
            return SegmentRun(1, [self.process(first)], [first], None)
        first.check(self.model.n_cables)
        run, stop, done, h = self._run_compiled(first, count, period)
        reports, segs = self._accepted_run(run, done, h, keep) if done else ([], [])
        processed = done
        if stop != STOP_COUNT:
            sj = run.segment(done)
            rep = self._process_from(sj, run.verdict(done)) if stop == STOP_VERDICT else self.process(sj)
            reports.append(rep)
            segs.append(sj)
            processed += 1
        return SegmentRun(processed, reports, segs, run.states[processed, : 3 * run.m + 1])

    def _compiled_run_applies(self) -> bool:
        """:meth:`process_run`'s compiled path applies: a configuration of 1 to 6 cables with its
        declared start checked, the compiled backend, work allowed."""
        taut, st = self.taut, self.settings
        if taut is None or not self._start_checked or st.backend != "compiled":
            return False
        n = len(taut)
        if not 0 < n <= 6 or (n == 6 and st.method not in _METHODS):
            return False
        if len(self.guess) != 12 + n if n < 6 else len(self.guess) < 12:
            return False
        return st.max_certifications is None or st.max_certifications >= 1

    def _run_compiled(self, first: WinchSegment, count: int, period: float) -> tuple[_CompiledRun, int, int, float]:
        """:func:`cdpr_monitor.fastrun.run_segments` from the tracker's state; the certification
        count, the preconditioner and the step ceiling updated as the calls of :meth:`_certify`
        update them.  Returns (the run, its stop reason, segments certified FEASIBLE, the step
        carried after them, s)."""
        taut, st, data = self.taut, self.settings, self.data
        assert taut is not None
        m, n = self.model.n_cables, len(taut)
        nz = 12 if n == 6 else 12 + n
        t = taut_array(data, taut)
        yprev = data.preconditioners.get(taut)
        have_y = yprev is not None and yprev.shape[0] == nz
        y = yprev.copy() if yprev is not None and have_y else np.zeros((nz, nz))
        ce = self._ceiling
        ceiling = np.array([ce.length, ce.streak, ce.backoff, ce.probe])
        h0 = self._step if self._step > 0.0 else first.duration
        stop, done, h, _, states, codes, outs = run_segments(
            data.model_pack, m, t, first.sequence, count, period, first.start, first.duration, first.packed,
            np.array(self.guess[:nz], dtype=np.float64), float(st.inflation), _METHODS.get(st.method, 0), y, have_y,
            float(st.near_taut), h0, ceiling, np.array([self._near_end, self._prev_uncertain], dtype=np.int64),
        )
        calls = done + (1 if stop == STOP_VERDICT else 0)
        data.certifications += calls
        if calls and codes[:calls, C_Y_WRITTEN].any():
            _keep_preconditioner(data, taut, yprev is not None, y)
        ce.length, ce.streak, ce.backoff, ce.probe = (
            float(ceiling[0]), int(ceiling[1]), int(ceiling[2]), float(ceiling[3])
        )
        self._work = 1
        return _CompiledRun(taut, first, period, m, nz, float(st.near_taut), states, codes, outs), stop, done, h

    def _accepted_run(
        self, run: _CompiledRun, done: int, h: float, keep: bool
    ) -> tuple[list[SegmentReport], list[WinchSegment]]:
        """The tracker's state after the first ``done`` segments of ``run`` (what :meth:`_advance`
        leaves after a segment certified FEASIBLE, :meth:`_steps` after one accepted near-taut at
        rest); returns their reports and segments: every one with ``keep``, else the near-taut
        ones (their reasons)."""
        self.segments += done
        self.last_sequence = run.first.sequence + done - 1
        self._step = h
        self._prev_uncertain = False
        feasible = run.codes[:done, C_STATUS] == _FEAS_CODE
        kept: dict[int, Verdict] = {}
        for j in np.flatnonzero(feasible)[-2:].tolist():  # the crossing prediction's two points
            kept[j] = run.verdict(j)
            self._remember(kept[j], run.times(j)[0])
        self._near_end = not feasible[done - 1]
        if not feasible.all():  # near-taut at rest (Tracker._segment_report)
            self._continuous = False
            self._rest_taut = run.taut
            if self.hole_since is None:
                self.hole_since = _down(run.times(int(np.argmin(feasible)))[0] + 0.0)
        last = kept.get(done - 1) or run.verdict(done - 1)
        kept[done - 1] = last
        assert last.z is not None
        self.guess = last.z
        reports: list[SegmentReport] = []
        segs: list[WinchSegment] = []
        for j in range(done):
            if feasible[j] and not keep:
                continue
            sj = run.segment(j)
            v = kept.get(j) or run.verdict(j)
            near = not feasible[j]
            reports.append(_new_tuple(SegmentReport, (
                sj.sequence, sj.start, sj.end, Status.NEAR_TAUT if near else _FEASIBLE, run.taut, v, (), 1,
                v.reason if near else "", 1, self.settings.near_taut if near else 0.0,
            )))
            segs.append(sj)
        return reports, segs

    def _process_from(self, seg: WinchSegment, first: Verdict) -> SegmentReport:
        """:meth:`process` of ``seg`` whose first step over the whole segment was certified
        (``first``, not FEASIBLE) already (one certification counted)."""
        self.segments += 1
        self.last_sequence = seg.sequence
        self._work = 1
        self._limit = self.settings.max_certifications
        self._bound_hit = False
        try:
            return self._steps(seg, first)
        finally:
            self._limit = None

    def _check_start(self, seg: WinchSegment) -> DeclaredStart | None:
        """Certify the declared configuration C at the single time s = 0 of the first segment
        (:attr:`declared_start`).  FEASIBLE: C holds there, continuous from here on; NEAR_TAUT
        (at rest): pose and tensions certified, the near-taut cables within delta of taut, C
        kept but not continuous (as after a near-taut stretch); UNFEASIBLE (a certified
        violation) or OVERCONSTRAINED: refused, C is dropped (the caller acquires) and the
        refusal is returned; not decided: C kept, not continuous."""
        assert self.taut is not None
        taut = self.taut
        label = configuration_label(taut)
        t = seg.start
        try:
            v = self._certify(taut, seg, 0.0, 0.0, self.guess)
        except WorkBoundReached:
            self._bound_reached(seg)
            v = None
        if v is not None and v.status in (Status.FEASIBLE, Status.NEAR_TAUT):
            if v.status == Status.FEASIBLE:
                self._continuous = True
                why = f"declared configuration {label} certified feasible at t = {t:.12g} s"
            else:
                self._continuous = False
                self.hole_since = _down(t)
                why = f"declared configuration {label} certified near-taut at t = {t:.12g} s ({v.reason})"
            self.declared_start = DeclaredStart(taut, t, True, False, v.status, (), (), why)
            return None
        cables: tuple[int, ...] = ()
        bounds: tuple[tuple[float, float], ...] = ()
        if v is None or v.status not in (Status.UNFEASIBLE, Status.OVERCONSTRAINED):
            # not decided: follow C without a certificate (not continuous: no change from it is
            # certified before C is certified on its own)
            status = Status.UNCERTAIN if v is None else v.status
            detail = (f"work bound of {self.settings.max_certifications} certifications reached" if v is None
                      else v.reason)
            why = (f"declared configuration {label} not certified at t = {t:.12g} s ({detail}): followed "
                   "without a certificate")
            self.declared_start = DeclaredStart(taut, t, False, False, status, (), (), why)
            self._continuous = False
            self.hole_since = _down(t)
            return None
        if v.status == Status.UNFEASIBLE and v.tensions is not None and v.margins is not None:
            status = v.status
            cables = tuple(v.violated)
            enc = [v.tensions if c in taut else v.margins for c in cables]
            bounds = tuple((float(e.lo[c]), float(e.hi[c])) for e, c in zip(enc, cables))
            detail = "; ".join(
                f"cable {c + 1}'s {'tension' if c in taut else 'slack margin'} is "
                f"{_enclosure(lo, hi)} {'N' if c in taut else 'm'} < 0"
                for c, (lo, hi) in zip(cables, bounds)
            )
            undecided = [c + 1 for c in v.straddling]
            if undecided:
                detail += f" (cable(s) {undecided} not decided)"
        else:
            status, detail = v.status, f"{v.reason} (never certified)"
        why = f"declared configuration {label} refused at t = {t:.12g} s: {detail}; acquiring instead"
        self.declared_start = DeclaredStart(taut, t, False, True, status, cables, bounds, why)
        self._guide = taut
        self.taut = None
        self._continuous = False
        return self.declared_start

    def _process(self, seg: WinchSegment) -> SegmentReport:
        if self.taut is None:
            if self._acquisition_wait > 0:
                self._acquisition_wait -= 1
                return SegmentReport(
                    seg.sequence, seg.start, seg.end, Status.FAILED, None, None, (), 0,
                    f"lost track: {self._failed_acquisitions} acquisition attempts failed, the next in "
                    f"{self._acquisition_wait + 1} segment(s) (acquisition_backoff "
                    f"{self.settings.acquisition_backoff})", self._work,
                )
            try:
                found = self.acquire(seg, 0.0)
            except WorkBoundReached:
                self._back_off()
                self._bound_reached(seg)
                return SegmentReport(
                    seg.sequence, seg.start, seg.end, Status.UNCERTAIN, None, None, (), 0,
                    f"work bound of {self.settings.max_certifications} certifications reached "
                    "while re-acquiring the configuration (lost track)", self._work,
                )
            acq = self.acquisition
            assert acq is not None
            if found is None:
                self._back_off()
                return SegmentReport(
                    seg.sequence, seg.start, seg.end, Status.FAILED, None, None, (), 0,
                    f"no configuration could be certified (lost track): {acq.reason}", self._work,
                )
            self._failed_acquisitions = self._acquisition_wait = 0
            # acquired NEAR_TAUT at s = 0 (at rest): the segment starts at the end of a near-taut
            # piece, its near-taut steps are accepted whole as after tracking into rest
            region = self.acquisition_region
            self._near_end = region is not None and bool(region.near_taut)
            self.hole_since = None
            rep = self._advance(seg)
            return rep._replace(events=(acq,) + rep.events)
        return self._advance(seg)

    def _bound_reached(self, seg: WinchSegment) -> None:
        """The work bound stopped the certification of ``seg`` (counted once per segment)."""
        if not self._bound_hit:
            self._bound_hit = True
            self.work_bound_segments += 1
            self.work_bound_last = (seg.sequence, seg.end)

    def _back_off(self) -> None:
        """One more failed acquisition attempt: wait 1, 2, 4, ... segments (at most
        ``acquisition_backoff``) before the next."""
        self._failed_acquisitions += 1
        self._acquisition_wait = min(2 ** (self._failed_acquisitions - 1),
                                     max(1, self.settings.acquisition_backoff)) - 1

    def acquire(self, seg: WinchSegment, s: float, search: str | None = None) -> tuple[int, ...] | None:
        """Re-acquire the configuration at segment offset s: certify the 6-cable
        configurations at that instant from the current pose guess, then, if none is
        FEASIBLE, the 5-cable ones; succeeds iff exactly one is FEASIBLE, or, when none is
        and some are NEAR_TAUT (the platform at rest), with one of those
        (:meth:`_acquire_at_rest`).

        ``search`` ("local" or "wide", default ``settings.acquisition_search``): "wide"
        also starts from the pose guess rotated about the vertical by multiples of
        ``settings.acquisition_yaw_step`` degrees, tries the 5-cable configurations too,
        and succeeds iff exactly one distinct FEASIBLE solution (a :class:`Branch`) is
        found; several are reported as ambiguity (AMBIGUOUS, nothing acquired).

        At most ``settings.acquisition_limit`` certifications (and, inside
        :meth:`process`, what is left of the segment's ``max_certifications``): with more candidates
        (many cables) only the configurations of the k cables nearest to taut at the
        pose guess (smallest float margins ``rho_i - |A_i B_i|``) are tried, k the
        largest with (C(k, 6) + C(k, 5)) x starts within the limit.  The outcome is kept in
        :attr:`acquisition` (a REACQUIRED change, ``certified`` iff every candidate
        was tried and every other one certified UNFEASIBLE), which :meth:`process`
        adds to the segment's events, and what it covers (pose box, uniqueness radius
        and orientation range, branches; :mod:`cdpr_monitor.acquisition`) in
        :attr:`acquisition_region`, also stated in the change's reason."""
        search = self.settings.acquisition_search if search is None else search
        if search not in _acq.SEARCHES:
            raise ValueError(f"acquisition search {search!r}: expected one of {', '.join(_acq.SEARCHES)}")
        m = self.model.n_cables
        starts = _acq.start_poses(self.model, self.guess, search, self.settings.acquisition_yaw_step)
        per = len(starts)
        limit = max(1, self.settings.acquisition_limit)
        if self._limit is not None:  # inside process(): within the segment's work bound too
            limit = max(1, min(limit, self._limit - self._work))
        full = (comb(m, 6) + comb(m, 5)) * per <= limit
        cables = list(range(m)) if full else self._nearest_to_taut(seg, s, per, limit)
        found = self._candidates_at(seg, s, search, cables, starts)
        scope = "" if full else (
            f" (only the {len(cables)} cables nearest to taut tried: acquisition_limit {limit}"
            f" < {(comb(m, 6) + comb(m, 5)) * per} certifications)"
        )
        if found.near and not found.feasible and not found.branches:
            # at rest: no candidate FEASIBLE, some certified NEAR_TAUT
            rest = self._acquire_at_rest(seg, s, search, found.near, found.open_, found.undecided, cables, full, per,
                                         len(found.tried), scope)
            if rest is not None:
                return rest
        if search == "local":
            one = found.feasible[0] if len(found.feasible) == 1 else None
            chosen = None if one is None or one.box is None else (one.taut, one.z, one.box[:12])
            many = False
        else:  # (a NEAR_TAUT solution at the guess besides a FEASIBLE branch: ambiguous too)
            branches, near = found.branches, found.near
            chosen = (branches[0].taut, branches[0].z, branches[0].box) if len(branches) == 1 and not near else None
            many = len(branches) > 1 or bool(branches and near)
        if chosen is not None:
            taut, z, box = chosen
            assert z is not None and box is not None
            return self._acquired(seg, s, search, taut, z, box, found, cables, full, per, scope)
        self._not_acquired(seg, s, search, found, many, per, scope)
        return None

    def _nearest_to_taut(self, seg: WinchSegment, s: float, per: int, limit: int) -> list[int]:
        """The k cables nearest to taut at the pose guess (smallest float margins
        ``rho_i - |A_i B_i|`` at segment offset s), k the largest with (C(k, 6) + C(k, 5)) x
        ``per`` certifications within ``limit``."""
        m = self.model.n_cables
        k = 6
        while k < m and (comb(k + 1, 6) + comb(k + 1, 5)) * per <= limit:
            k += 1
        rho = seg.length_at(s)
        x = np.asarray(self.guess[:12], dtype=np.float64).reshape(4, 3)
        attach = np.asarray(self.model.affine_mid) @ x
        margin = rho - np.linalg.norm(attach - np.asarray(self.model.exit_points), axis=1)
        return sorted(int(c) for c in np.argsort(margin, kind="stable")[:k])

    def _candidates_at(
        self, seg: WinchSegment, s: float, search: str, cables: list[int], starts: list[np.ndarray]
    ) -> _Candidates6And5:
        """Certify the 6-cable configurations of ``cables`` at segment offset s, then (wide
        search, or none FEASIBLE) the 5-cable ones, from the pose guess and the ``starts``
        (:class:`_Candidates6And5`)."""
        feasible: list[Verdict] = []
        undecided: list[tuple[int, ...]] = []
        branches: list[Branch] = []
        tried: list[tuple[int, ...]] = []
        far: list[tuple[float, tuple[int, ...]]] = []  # local search: FEASIBLE beyond the reach
        open_: list[Verdict] = []  # neither FEASIBLE nor UNFEASIBLE, with a float solution
        near: list[Verdict] = []  # NEAR_TAUT at s from the guess (at rest: acquisition.rest_group)
        guess12 = np.asarray(self.guess[:12], dtype=np.float64)
        reach = self.settings.acquisition_reach
        for n in (6, 5):
            for cand in combinations(cables, n):
                tried.append(cand)
                v = self._certify(cand, seg, s, s, self.guess[:12])
                if v.status == Status.FEASIBLE:
                    feasible.append(v)
                elif v.status != Status.UNFEASIBLE:
                    undecided.append(cand)
                    if v.z is not None:
                        open_.append(v)
                    if v.status == Status.NEAR_TAUT and v.box is not None:
                        near.append(v)
                for k, x0 in enumerate(starts):
                    w = v if k == 0 else self._certify(cand, seg, s, s, x0)
                    if w.status == Status.FEASIBLE and w.box is not None and w.z is not None:
                        # a mirror image of the 4 points is no pose (k = 0: the guess's own solution)
                        orientation = _acq.proper(self.model, w.box[:12])
                        if orientation is True or (k == 0 and orientation is None):
                            _acq.add_branch(branches, _acq.branch(self.model, cand, w.box[:12], w.z, self.guess))
            if search == "local" and feasible and open_:
                # another branch: a FEASIBLE pose farther from the guess than an undecided
                # candidate's float solution, by more than the reach (the robot is more
                # likely there: the continuous motion is not followed by a jump)
                nearest = min(float(np.max(np.abs(np.asarray(u.z[:12]) - guess12))) for u in open_)  # type: ignore[index]
                keep = []
                for v in feasible:
                    d = _distance(v, guess12)
                    if d > nearest + reach:
                        far.append((d, v.taut))
                    else:
                        keep.append(v)
                feasible = keep
            if len(feasible) == 1:  # a unique one needs every other excluded near the pose
                undecided = [c for c in undecided if not self._excluded(c, self.guess[:12], seg, s)]
            if feasible and search == "local":
                break
        return _Candidates6And5(feasible, undecided, branches, tried, far, open_, near)

    def _acquired(
        self, seg: WinchSegment, s: float, search: str, taut: tuple[int, ...], z: np.ndarray, box: Interval,
        found: _Candidates6And5, cables: list[int], full: bool, per: int, scope: str,
    ) -> tuple[int, ...]:
        """Take ``taut`` (its solution ``z``, certified pose box ``box``) as C from segment offset s
        (a REACQUIRED change, certified iff unique): its region is stated against every 6- and
        5-cable configuration of the cables tried."""
        t = seg.start + s
        others = [c for n in (6, 5) for c in combinations(cables, n)]
        radius = _acq.uniqueness_radius(self.model, taut, z, seg, s, others, self.settings.successor_radius)
        orient = _acq.orientation_range(self.model, radius)
        said = _acq.statement(radius, orient, len(others), search, per, self.settings.acquisition_yaw_step,
                              scope, len(taut) == 6)
        self.acquisition_region = AcquisitionRegion(search, len(found.tried), per, box, radius, orient,
                                                    tuple(found.branches), said)
        certified = full and not found.undecided and len(found.feasible) == 1
        why = "re-acquired: the only candidate certified feasible"
        if found.undecided:
            why += f"; not unique: {len(found.undecided)} candidates not decided"
        why += f"; {said}"
        if found.far:
            reach = self.settings.acquisition_reach
            why += (f"; other equilibrium branches beyond acquisition_reach {reach:g} m, not taken: "
                    + ", ".join(f"{configuration_label(c)} at {d:.3g} m" for d, c in sorted(found.far)[:4]))
        self.acquisition = ConfigurationChange(
            t, t, (), taut, Cause.REACQUIRED, -1, certified, why,
            Successor.UNIQUE if certified else Successor.AMBIGUOUS, tuple(found.undecided[:8]), t,
        )
        self.taut = taut
        self.guess = z
        # C is certified from here on (its uniqueness is the REACQUIRED event's flag)
        self._continuous = True
        return self.taut

    def _not_acquired(
        self, seg: WinchSegment, s: float, search: str, found: _Candidates6And5, many: bool, per: int, scope: str,
    ) -> None:
        """No configuration taken at segment offset s (ambiguous, several feasible, or none
        certified): the REACQUIRED change that says so; the local search carries the pose guess
        along (:meth:`_follow`)."""
        t = seg.start + s
        reach = self.settings.acquisition_reach
        branches, near, feasible = found.branches, found.near, found.feasible
        if many:
            why = (f"ambiguous: {len(branches)} feasible solutions found by the wide search: "
                   + "; ".join(b.describe() for b in sorted(branches, key=lambda b: b.rotation_deg)[:8])
                   + ("; and certified near-taut at the pose guess: "
                      + ", ".join(configuration_label(v.taut) for v in near) if near else "") + scope)
            names = tuple(b.taut for b in branches) + tuple(v.taut for v in near)
        else:
            labels = ", ".join(configuration_label(v.taut) for v in feasible)
            why = (
                f"several configurations certified feasible: {labels}" if feasible
                else f"no configuration certified feasible near the pose guess ({len(found.undecided)} not decided)"
            ) + scope
            names = tuple(v.taut for v in feasible)
        if found.far:
            why += (f"; certified feasible only farther than acquisition_reach {reach:g} m from the pose guess "
                    "(another equilibrium branch of these lengths, not taken): "
                    + ", ".join(f"{configuration_label(c)} at {d:.3g} m" for d, c in sorted(found.far)[:4]))
        if search == "local" and not feasible:
            self._follow(found.open_, np.asarray(self.guess[:12], dtype=np.float64))
        self.acquisition_region = AcquisitionRegion(search, len(found.tried), per, None, 0.0, 0.0, tuple(branches), why)
        self.acquisition = ConfigurationChange(
            t, t, (), (), Cause.REACQUIRED, -1, False, why,
            Successor.AMBIGUOUS if names else Successor.NONE_CERTIFIED,
            names, math.nan,
        )
        self.taut = None

    def _acquire_at_rest(
        self, seg: WinchSegment, s: float, search: str, near: list[Verdict], open_: list[Verdict],
        undecided: list[tuple[int, ...]], cables: list[int], full: bool, per: int, tried: int, scope: str,
    ) -> tuple[int, ...] | None:
        """The acquisition when no candidate is FEASIBLE at s and some are certified NEAR_TAUT
        (the platform at rest; :mod:`cdpr_monitor.acquisition`, "At rest"): accept one, C (the
        configuration of the last NEAR_TAUT segment if it is one of them, else the one whose
        smallest tension is largest), state the configurations indistinguishable from it
        (:func:`~cdpr_monitor.acquisition.rest_group`) and the region where every other is
        excluded.  The REACQUIRED change is certified iff C is the only NEAR_TAUT candidate,
        every candidate was tried and every other one is certified UNFEASIBLE or excluded near
        the pose.  None (nothing decided here) when every NEAR_TAUT candidate lies farther from
        the pose guess than an undecided candidate's solution by more than
        ``acquisition_reach`` (another branch: the robot does not jump)."""
        guess12 = np.asarray(self.guess[:12], dtype=np.float64)
        if search == "local":
            nearest = min(float(np.max(np.abs(np.asarray(u.z[:12]) - guess12))) for u in open_)  # type: ignore[index]
            near = [v for v in near if _distance(v, guess12) <= nearest + self.settings.acquisition_reach]
            if not near:
                return None
        pick = next((v for v in near if v.taut == self._rest_taut), None)
        if pick is None:
            pick = max(near, key=lambda v: float(np.min(v.tensions.lo[list(v.taut)])))  # type: ignore[union-attr]
        assert pick.z is not None and pick.box is not None
        group = _acq.rest_group(pick, near)
        alike = {v.taut for v in group}
        others = [c for n in (6, 5) for c in combinations(cables, n) if c not in alike]
        # Farkas candidates in closed form from every 6-cable configuration's tensions at the
        # pose (at rest the distance tests exclude little: every cable is near its length)
        radius = _acq.uniqueness_radius(self.model, pick.taut, pick.z, seg, s, others, self.settings.successor_radius,
                                        seeds=[c for c in combinations(cables, 6)])
        orient = _acq.orientation_range(self.model, radius)
        # every candidate outside the group is excluded within the radius when it is > 0; else
        # each undecided one must be excluded near the pose on its own
        rest_open = [] if radius > 0.0 else [
            c for c in undecided if c not in alike and not self._excluded(c, pick.z[:12], seg, s)]
        certified = full and len(group) == 1 and not rest_open
        said = _acq.rest_statement(group, self.settings.near_taut, radius, orient, len(others), search, per,
                                   self.settings.acquisition_yaw_step, scope)
        if rest_open:
            said += f"; not unique: {len(rest_open)} other candidates not decided"
        t = seg.start + s
        common = frozenset(pick.taut).intersection(*(v.taut for v in group[1:]))
        self.acquisition_region = AcquisitionRegion(
            search, tried, per, pick.box[:12], radius, orient, (), said, pick.near_taut,
            tuple(v.taut for v in group[1:]), tuple(sorted(common)), tuple(sorted(_acq.at_length(pick))),
        )
        self.acquisition = ConfigurationChange(
            t, t, (), pick.taut, Cause.REACQUIRED, -1, certified, said,
            Successor.UNIQUE if certified else Successor.AMBIGUOUS,
            (tuple(v.taut for v in group[1:]) + tuple(rest_open))[:8], t,
        )
        self.taut = pick.taut
        self.guess = pick.z
        self._continuous = True  # as for a FEASIBLE acquisition; the near-taut steps that follow break it
        return self.taut

    # -- internals ------------------------------------------------------------------
    def _follow(self, candidates: list[Verdict], guess12: np.ndarray) -> None:
        """Carry the pose guess along while the track is lost (an uncertified estimate: it
        only chooses where the next acquisition starts and what is "near"): the float
        solution of the configuration followed so far if it is still open (neither
        certified FEASIBLE nor UNFEASIBLE), else that of the open candidate nearest to
        the guess.  Without it a lost stretch keeps the
        guess where the track was lost, and a later acquisition from there can certify
        another equilibrium branch, far from the robot."""
        best: tuple[float, Verdict] | None = None
        for v in candidates:
            assert v.z is not None
            d = float(np.max(np.abs(np.asarray(v.z[:12]) - guess12)))
            if v.taut == self._guide:
                best = (-1.0, v)
                break
            if best is None or d < best[0]:
                best = (d, v)
        if best is not None:
            self.guess = best[1].z  # type: ignore[assignment]
            self._guide = best[1].taut

    def _certify(
        self, taut: tuple[int, ...], seg: WinchSegment, s_lo: float, s_hi: float, guess: np.ndarray
    ) -> Verdict:
        """One certification, counted against the segment's work bound (inside
        :meth:`process`: raises :class:`WorkBoundReached` once ``max_certifications``
        were made)."""
        if self._limit is not None and self._work >= self._limit:
            raise WorkBoundReached
        self._work += 1
        st = self.settings
        if st.backend == "compiled" and 0 < len(taut) <= 6:
            # certify_configuration's choice for this backend, without its layer (one
            # call per step: its argument passing is a few percent of a certification)
            return certify_configuration_fast(
                self.model, self.data, taut, seg, s_lo, s_hi, guess, st.inflation, st.method, False, st.near_taut
            )
        return certify_configuration(
            self.model, self.data, taut, seg, s_lo, s_hi, guess,
            st.inflation, st.method, validate=False, near_taut=st.near_taut, backend=st.backend,
        )

    def _epsilon(self, seg: WinchSegment) -> float:
        """The smallest step of the halving and of the bracket's moves in ``seg``: the
        settings' epsilon, or for a segment with measurement bounds the time in which the
        fastest cable moves by the length width the bounds leave at the segment's end
        (shorter steps cannot shrink the enclosures further: the bounds' share does not
        depend on the step).  It only saves work: every certificate is checked as usual
        whatever the step."""
        eps = self.settings.epsilon
        if not seg.bounded:
            return eps
        rho = length_enclosure(seg, seg.duration, seg.duration)
        width = float(np.max(rho.hi - rho.lo))
        speed = float(np.max(np.abs(seg.velocity) + np.abs(seg.commanded) + seg.errors()[1]))
        if not (width > 0.0 and speed > 0.0):
            return eps
        return min(max(eps, width / speed), 1e-2 * seg.duration)

    def _advance(self, seg: WinchSegment) -> SegmentReport:
        dur = seg.duration
        h = self._step if self._step > 0.0 else dur
        assert self.taut is not None
        if _reaches_end(h, dur) and (self._limit is None or self._work < self._limit):
            # the common case ahead of the general loop's bookkeeping: the first step
            # covers the segment and is certified FEASIBLE (what _steps would conclude)
            v = self._certify(self.taut, seg, 0.0, dur, self.guess)
            if v.status != _FEASIBLE:
                return self._steps(seg, v)
            assert v.z is not None
            self.guess = v.z
            self._remember(v, seg.start)
            self._step = self._ceiling.grown(h, _growth(v), dur)
            self._near_end = False
            self._prev_uncertain = False
            # SegmentReport(...) with every field, as a plain tuple (namedtuple's _make)
            return _new_tuple(SegmentReport, (
                seg.sequence, seg.start, seg.end, _FEASIBLE, self.taut, v, (), 1, "", self._work, 0.0
            ))
        return self._steps(seg, None)

    def _steps(self, seg: WinchSegment, first: Verdict | None) -> SegmentReport:
        """The segment's steps (adaptive halving, change location); ``first``: the
        verdict of the first step [0, min(duration, step)] if it was certified already."""
        dur = seg.duration
        walk = self._walk_start(seg)
        assert self.taut is not None
        try:
            while walk.s < dur:
                end = walk.s + walk.h
                if _reaches_end(end, dur):
                    end = dur
                if first is None:
                    v = self._certify(self.taut, seg, walk.s, end, self.guess)
                else:
                    v, first = first, None
                walk.subdivisions += 1
                if v.status == Status.FEASIBLE:
                    self._certified_step(walk, v, end)
                    continue
                if v.status == Status.OVERCONSTRAINED:
                    return self._lost(seg, walk.s, Status.OVERCONSTRAINED, v.reason, walk.events, walk.subdivisions)
                if seg.bounded and walk.s == 0.0 and end == dur and self._prev_uncertain:
                    self._check_decidable(seg)
                if walk.shortest < 0.0:
                    walk.shortest = 16.0 * self._epsilon(seg)
                short = end - walk.s <= walk.shortest or walk.depth >= self.settings.max_depth
                if v.status == Status.NEAR_TAUT and walk.near_s:
                    self._near_taut_step(walk, v, end)
                    continue
                if walk.depth == _POINT_CHECK_DEPTH and v.box is None:
                    self._check_pose_at(seg, walk.s)
                if not short:
                    if v.failure in _CEILING_FAILURES:
                        self._ceiling.failed(end - walk.s)
                    walk.h = self._shorter_step(walk, v, end)
                    walk.depth += 1
                    continue
                # [s, end] is shorter than epsilon (or halved max_depth times) and
                # not certified: locate the change
                walk.depth = 0
                lost = self._located(seg, walk, end)
                if lost is not None:
                    return lost
        except (WorkBoundReached, _PoseLost, _Undecidable) as stop:
            self._stopped(seg, walk, stop)
        return self._segment_report(seg, walk)

    def _walk_start(self, seg: WinchSegment) -> _Walk:
        """The walk along ``seg`` from s = 0, with the step carried over from the last segment."""
        dur = seg.duration
        h = self._step if self._step > 0.0 else dur
        if seg.bounded and h < 1e-2 * dur:
            h = dur  # (a step left tiny by an undecidable stretch: halving down is cheaper than growing)
        # a failed step this short is located; with measurement bounds from 16 epsilon on (the
        # certified steps shrink geometrically towards an undecidable stretch: stop early),
        # computed on the first failure (-1: not yet)
        shortest = self.settings.epsilon if not seg.bounded else -1.0
        return _Walk(s=0.0, h=h, shortest=shortest, near_s=self._near_end, start=seg.start)

    def _certified_step(self, walk: _Walk, v: Verdict, end: float) -> None:
        """C certified FEASIBLE on [s, end]: go on from end with a grown step."""
        assert v.z is not None
        self.guess = v.z
        self._remember(v, walk.start)
        walk.merged = _merge(walk.merged, v)
        walk.h = self._ceiling.grown(walk.h, _growth(v), end - walk.s)
        walk.s = end
        if walk.approach >= 0:
            self._approach(walk, v.taut)
        self._step = walk.h  # the next segment starts with the grown step
        walk.near_s = False
        walk.depth = 0

    def _remember(self, v: Verdict, start: float) -> None:
        """The step certified FEASIBLE in ``v`` (its segment starting at ``start``, s) becomes the
        last of the two the crossing prediction draws its line through."""
        self._prev, self._prev_start, self._last, self._last_start = self._last, self._last_start, v, start

    def _time_to_crossing(self, walk: _Walk, j: int, taut: tuple[int, ...]) -> float:
        """:func:`_crossing_distance` of cable ``j`` in ``taut`` from where the walk is (s)."""
        return _crossing_distance(self._prev, self._prev_start, self._last, self._last_start, j, taut,
                                  walk.start + walk.s)

    def _shorter_step(self, walk: _Walk, v: Verdict, end: float) -> float:
        """The step after the failed step ``v`` on [s, end]: half of it, or, when one cable's sign
        was left undecided (nothing violated) and its predicted crossing
        (:func:`_crossing_distance`) is nearer, :data:`_PREDICTED_SHARE` of the time to it (the
        walk then approaches that crossing: :meth:`_approach`).  It only chooses where the next
        step ends: a crossing is reached in fewer steps than by halving."""
        half = 0.5 * (end - walk.s)
        if len(v.straddling) != 1 or v.violated:
            return half
        j = v.straddling[0]
        h = _PREDICTED_SHARE * self._time_to_crossing(walk, j, v.taut)
        if not 0.0 < h < half:
            return half
        if not walk.s + h > walk.s:  # (below the time's resolution)
            h = self._floor(walk)
        walk.approach = j
        return h

    def _floor(self, walk: _Walk) -> float:
        """The shortest step (s) a prediction takes: half the located length (``walk.shortest``,
        or epsilon before that is known), so that the walk always moves on."""
        return 0.5 * (walk.shortest if walk.shortest > 0.0 else self.settings.epsilon)

    def _approach(self, walk: _Walk, taut: tuple[int, ...]) -> None:
        """After a certified step towards a predicted crossing: the next step at most
        :data:`_PREDICTED_SHARE` of the time to it as predicted again, and once that is below
        :meth:`_floor`, one step of that length (across the crossing: short enough to be located);
        the approach ends where no crossing is predicted."""
        d = self._time_to_crossing(walk, walk.approach, taut)
        if d <= 0.0:
            walk.approach = -1
            return
        walk.h = min(walk.h, max(_PREDICTED_SHARE * d, self._floor(walk)))

    def _near_taut_step(self, walk: _Walk, v: Verdict, end: float) -> None:
        """At rest (after a near-taut piece): accept [s, end] as near-taut, one certification
        per step as in motion.  A margin that really crosses 0 leaves [-delta, delta] and is
        located as usual; the bracket of that change starts at the near-taut stretch in any case."""
        assert v.z is not None
        if walk.stretch_start is None:
            walk.stretch_start = walk.s
        walk.merged = _merge(walk.merged, v)
        walk.near_reason = v.reason
        walk.near_part = True
        self.guess = v.z
        walk.s = end
        walk.h = 2.0 * walk.h
        self._step = walk.h
        walk.depth = 0

    def _check_decidable(self, seg: WinchSegment) -> None:
        """Measured input after an UNCERTAIN segment (an undecided stretch): if C is not
        decided at the segment's end either (neither certified nor violated), the stretch goes
        on; halving cannot decide more than the bounds allow, so the segment is reported
        UNCERTAIN at once (raises :class:`_Undecidable`)."""
        assert self.taut is not None
        pt = self._certify(self.taut, seg, seg.duration, seg.duration, self.guess)
        if pt.status not in (Status.FEASIBLE, Status.NEAR_TAUT, Status.UNFEASIBLE, Status.OVERCONSTRAINED):
            raise _Undecidable(
                f"not decided at t = {format_time(seg.end)} s either under the measurement bounds ({pt.reason})")

    def _check_pose_at(self, seg: WinchSegment, s: float) -> None:
        """After repeated failures of the pose test: if C's pose cannot be certified even at
        the single time s, no shorter step can certify it (hostile data: absurd lengths or
        velocities); stop here (raises :class:`_PoseLost`)."""
        assert self.taut is not None
        pt = self._certify(self.taut, seg, s, s, self.guess)
        if pt.box is None:
            raise _PoseLost(s, pt.reason)

    def _located(self, seg: WinchSegment, walk: _Walk, end: float) -> SegmentReport | None:
        """Locate the change on the failed short step [s, end] (:meth:`_locate`) and go on after
        it; the segment's report when the change leaves the tracker without a configuration."""
        outcome, after = self._locate(seg, walk.s, end, walk.stretch_start)
        if outcome is None:  # [s, end] certified in pieces
            walk.merged = None
            walk.s = end
            return None
        if isinstance(outcome, ConfigurationChange):
            return self._after_change(seg, walk, outcome, after)
        self._after_stretch(seg, walk, outcome, after)
        return None

    def _after_change(
        self, seg: WinchSegment, walk: _Walk, change: ConfigurationChange, after: float
    ) -> SegmentReport | None:
        """A located change: the walk goes on at ``after`` in the successor (set by
        :meth:`_locate`), or, without one, the segment ends there (its report)."""
        walk.events.append(change)
        if change.certified:
            walk.pending.clear()  # the uncertain stretch lies inside the certified bracket
            walk.near_part = False  # so does a near-taut one
        else:
            walk.status = worse(walk.status, Status.UNCERTAIN)
            walk.reasons += walk.pending + [change.reason]
            walk.pending.clear()
        walk.stretch_start = None
        walk.near_s = False
        if not change.after:
            return self._lost(seg, after, _LOST_STATUS[change.successor], change.reason, walk.events,
                              walk.subdivisions)
        if self._continuous:  # set by _locate with the successor
            self.hole_since = None
        walk.merged = None
        walk.s = after
        walk.h = seg.duration - after
        walk.approach = -1
        self._ceiling = StepCeiling()  # the failed lengths were the former configuration's
        return None

    def _after_stretch(self, seg: WinchSegment, walk: _Walk, reason: str, b: float) -> None:
        """Tangential contact or rounding limit: C still holds at the stretch end b, but the
        stretch is not certified.  If a change follows in this segment, its bracket starts at
        the stretch (and stays certified); otherwise the stretch is reported UNCERTAIN, or
        NEAR_TAUT when it is near-taut as a whole."""
        assert self.taut is not None
        if walk.stretch_start is None:
            walk.stretch_start = walk.s
        w = self._certify(self.taut, seg, walk.s, b, self.guess)
        if w.status == Status.NEAR_TAUT:
            # the stretch is near-taut as a whole; it enters rest or is a tangential contact
            walk.merged = _merge(walk.merged, w)
            walk.near_reason = w.reason
            walk.near_s = self._enters_rest(seg, b, walk.near_part)
            walk.near_part = True
        else:
            walk.pending.append(reason)
            walk.merged = None  # the verdict covers only certified time after the stretch
            walk.near_s = False
        walk.s = b
        walk.h = seg.duration - b
        walk.approach = -1

    def _enters_rest(self, seg: WinchSegment, b: float, again: bool) -> bool:
        """After a stretch certified NEAR_TAUT as a whole that ends at b: whether the walk goes on
        at rest (accepting near-taut steps whole) rather than after a tangential contact.  At rest
        if C is near-taut at b itself, or, for a stretch that is not the segment's first near-taut
        one (``again``), at the segment's end: a margin settling inside [-delta, delta] (a hold
        being reached) gives stretch after stretch, each ending at an instant where it happens to
        be certified positive."""
        assert self.taut is not None
        if self._certify(self.taut, seg, b, b, self.guess).status == Status.NEAR_TAUT:
            return True
        end = seg.duration
        return again and b < end and self._certify(self.taut, seg, end, end, self.guess).status == Status.NEAR_TAUT

    def _stopped(self, seg: WinchSegment, walk: _Walk, stop: Exception) -> None:
        """Nothing is certified from s on (work bound, pose lost, undecidable): report it, keep
        C (not continuous any more)."""
        walk.status = worse(walk.status, Status.UNCERTAIN)
        if walk.stretch_start is None:
            walk.stretch_start = walk.s
        assert self.taut is not None
        if isinstance(stop, WorkBoundReached):
            self._bound_reached(seg)
            why = f"work bound of {self.settings.max_certifications} certifications reached"
        elif isinstance(stop, _PoseLost):
            why = f"pose not certified at t = {format_time(seg.start + stop.s)} s itself ({stop.reason})"
        else:
            assert isinstance(stop, _Undecidable)
            why = stop.reason
        walk.reasons += walk.pending + [
            f"{why}: configuration {configuration_label(self.taut)} not certified on "
            f"[{format_time(_down(seg.start + walk.s))}, {format_time(seg.end)}] s"
        ]
        walk.pending.clear()
        walk.near_s = False
        self._step = 0.0
        self._ceiling = StepCeiling()

    def _segment_report(self, seg: WinchSegment, walk: _Walk) -> SegmentReport:
        """The report of a segment walked to its end; C's continuity and rest carried over."""
        status, reasons = walk.status, walk.reasons
        if walk.pending:
            status = worse(status, Status.UNCERTAIN)
            reasons += walk.pending
        if walk.near_part:
            status = worse(status, Status.NEAR_TAUT)
        if walk.stretch_start is not None:
            self._continuous = False
            if self.hole_since is None:
                self.hole_since = _down(seg.start + walk.stretch_start)
        self._near_end = walk.near_s
        if status == Status.NEAR_TAUT:
            self._rest_taut = self.taut
        self._prev_uncertain = status == Status.UNCERTAIN
        if status == Status.NEAR_TAUT and not reasons:
            reasons.append(walk.near_reason)
        return SegmentReport(
            seg.sequence, seg.start, seg.end, status, self.taut, walk.merged, tuple(walk.events),
            walk.subdivisions, "; ".join(reasons), self._work,
            self.settings.near_taut if status == Status.NEAR_TAUT else 0.0,
        )

    def _lost(
        self, seg: WinchSegment, s: float, status: Status, reason: str,
        events: list[ConfigurationChange], subdivisions: int,
    ) -> SegmentReport:
        self._guide = self.taut
        self.taut = None
        return SegmentReport(
            seg.sequence, seg.start, seg.end, status, None, None, tuple(events), subdivisions,
            f"at t = {format_time(seg.start + s)} s: {reason}", self._work,
        )

    def _certify_pieces(self, seg: WinchSegment, a: float, b: float, depth: int) -> bool:
        """Certify the current configuration on [a, b] by bisection down to ``depth``."""
        assert self.taut is not None
        v = self._certify(self.taut, seg, a, b, self.guess)
        if v.status == Status.FEASIBLE:
            return True
        m = 0.5 * (a + b)
        if depth == 0 or not a < m < b:
            return False
        return self._certify_pieces(seg, a, m, depth - 1) and self._certify_pieces(seg, m, b, depth - 1)

    def _locate(self, seg: WinchSegment, a: float, b: float, since: float | None = None) -> _Location:
        """C holds on [.., a] (certified) but is not certified on [a, b], b - a <= eps.

        The end of the bracket moves forward (steps eps, 2 eps, 4 eps, ...) while C
        is uncertain at it (the crossing is within the rounding resolution of the
        point); it stops where C is certified UNFEASIBLE (a change in (a, b']) or
        FEASIBLE (no change located: an uncertain stretch [a, b']).  The steps stop growing
        at 1e-4 s, or for a segment with measurement bounds (whose uncertain stretches can
        last long) at the segment's duration.  Returns what was found and where the tracking
        goes on (:class:`_Location`).
        """
        assert self.taut is not None
        taut = self.taut
        lower = a if since is None else since  # C certified on [.., lower]
        t_lo = _down(seg.start + lower)
        if not self._continuous and self.hole_since is not None:
            # C was not certified on a hole since the last change: the change may lie in it
            t_lo = min(t_lo, self.hole_since)
        p, b = self._bracket_end(seg, b)
        t_hi = _up(seg.start + b)
        if p.status == Status.FEASIBLE and self._certify_pieces(seg, a, b, 12):
            # near a crossing just after b the margin's enclosure over [a, b] can
            # straddle 0 while both ends are certified: shorter pieces certify it
            return _Location(None, b)
        if p.status == Status.FEASIBLE:
            return _Location(
                f"[{format_time(t_lo)}, {format_time(t_hi)}] s: configuration {configuration_label(taut)} not "
                "certified (tangential contact or rounding limit), feasible at both ends", b,
            )
        if p.status != Status.UNFEASIBLE:
            return _Location(
                f"[{format_time(t_lo)}, {format_time(t_hi)}] s: configuration {configuration_label(taut)} "
                f"uncertain ({p.reason})", b,
            )
        return self._change(seg, p, _Bracket(t_lo, t_hi, lower, b, *self._certified_before(seg, p, lower, b)))

    def _bracket_end(self, seg: WinchSegment, b: float) -> _BracketEnd:
        """C at the point b, and, while it is uncertain (or near-taut) there, at points moved on by
        eps, 2 eps, 4 eps, ... (up to 1e-4 s, or the segment's duration for a bounded segment)."""
        assert self.taut is not None
        taut = self.taut
        step = self._epsilon(seg)
        longest = seg.duration if seg.bounded else _LONGEST_MOVE
        p = self._certify(taut, seg, b, b, self.guess)
        while p.status in (Status.UNCERTAIN, Status.NEAR_TAUT) and b < seg.duration and step < longest:
            b = min(seg.duration, b + step)
            step *= 2.0
            p = self._certify(taut, seg, b, b, self.guess)
        return _BracketEnd(p, b)

    def _certified_before(self, seg: WinchSegment, p: Verdict, lower: float, b: float) -> tuple[bool, str]:
        """Whether the change C certified UNFEASIBLE at b (``p``) is certified as the first one
        after ``lower``, and the note when it is not: C continuous up to ``lower``, and, with one
        violated cable, every other cable's sign certified over the whole bracket [lower, b]."""
        assert self.taut is not None
        if not self._continuous:
            return False, "configuration not certified on a stretch before the change"
        if len(p.violated) == 1:
            # every other cable must keep its certified sign over the whole bracket,
            # or the cable named as the cause might not be the first to change
            w = self._certify(self.taut, seg, lower, b, self.guess)
            undecided = set(w.violated) | set(w.straddling)
            if w.box is None or not undecided <= set(p.violated):
                return False, "other cables not decided over the event bracket"
        return True, ""

    def _change(self, seg: WinchSegment, p: Verdict, br: _Bracket) -> _Location:
        """The change of C located in the bracket ``br`` (C certified UNFEASIBLE at its end,
        ``p``): simultaneous (several cables violated), or the change of the one violated cable
        to the successor :meth:`_successor` finds (II-H)."""
        assert self.taut is not None
        taut = self.taut
        if len(p.violated) != 1:
            return _Location(ConfigurationChange(
                br.t_lo, br.t_hi, taut, (), Cause.UNKNOWN, -1, False,
                f"simultaneous changes of cables {[c + 1 for c in p.violated]} within "
                f"[{format_time(br.t_lo)}, {format_time(br.t_hi)}] s (overconstrained time interval)",
                Successor.SIMULTANEOUS,
            ), br.b)
        j = p.violated[0]
        cause, cands, later = _successor_candidates(taut, j)
        assert p.z is not None
        found = self._successor(taut, j, cands, later, seg, br.b, p.z[:12])
        aside_note = "not counted as successors: " + "; ".join(found.aside) if found.aside else ""
        note = br.note
        if found.aside:
            note = (note + "; " if note else "") + aside_note
        if found.kind == Successor.UNIQUE or (found.kind == Successor.AMBIGUOUS and found.nxt is not None):
            return self._follow_successor(found, taut, j, cause, br, note, aside_note, seg.start)
        return _Location(_no_successor(found, taut, j, cause, cands + later, br, note, aside_note, seg.start), br.b)

    def _follow_successor(
        self, found: _SuccessorSearch, taut: tuple[int, ...], j: int, cause: Cause, br: _Bracket, note: str,
        aside_note: str, start: float,
    ) -> _Location:
        """Go on in the successor C' certified FEASIBLE at ``found.s`` (UNIQUE: the certified
        change; AMBIGUOUS: others not excluded, followed uncertified): C' is certified from
        there on (the ambiguity is the event's)."""
        nxt = found.nxt
        assert nxt is not None and nxt.z is not None
        self.taut = nxt.taut
        self.guess = nxt.z
        self._continuous = True
        s_succ = found.s
        t_succ = start + s_succ
        if found.kind == Successor.UNIQUE:
            if s_succ > br.b:
                note = (note + "; " if note else "") + (
                    f"successor certified at t = {format_time(t_succ)} s, cable {j + 1} alone undecided "
                    "in between (II-H)"
                )
            return _Location(ConfigurationChange(
                br.t_lo, br.t_hi, taut, nxt.taut, cause, j, br.certified_before, note, found.kind, (), t_succ,
            ), s_succ)
        names = tuple(v.taut for v in found.others)
        labels = ", ".join(configuration_label(c) for c in names)
        return _Location(ConfigurationChange(
            br.t_lo, br.t_hi, taut, nxt.taut, cause, j, False,
            f"successor ambiguous: {configuration_label(nxt.taut)} certified feasible at "
            f"t = {format_time(t_succ)} s, "
            + (f"not excluded: {labels}" if labels else "other cables not certified in between")
            + (f"; {aside_note}" if found.aside else ""),
            found.kind, names, t_succ,
        ), s_succ)


    def _successor(
        self, taut: tuple[int, ...], j: int, cands: list[tuple[int, ...]], later: list[tuple[int, ...]],
        seg: WinchSegment, b: float, guess: np.ndarray,
    ) -> _SuccessorSearch:
        """The successor of C = ``taut`` after the change of cable j located in (a, b].

        Every candidate is certified at the single time s = b + successor_probe, then,
        while that does not decide, at s = b + 4^k epsilon (up to ``successor_window``
        after b, within the segment): just after the crossing the changing cable's
        tension (or the leaving cable's margin) is enclosed around 0.  UNIQUE: one
        candidate C' FEASIBLE at s, every other certified UNFEASIBLE there, and, for
        s > b, C' certified on [b, s] for every cable outside C' xor C and j (pose box
        and signs): no other cable changes in between, so (II-H: a change lasts
        until the next event) C' is the configuration just after the change.
        ``later`` candidates (5 cables) are tried at an s where every one of
        ``cands`` is certified UNFEASIBLE.

        A FEASIBLE candidate counts as a successor only if it is *near and stable*
        (:meth:`_set_aside`): its certified pose box within ``successor_reach`` of the pose at
        the event (``guess``), and, with fewer than 6 cables, its equilibrium not unstable by
        the float second-order test (:func:`~cdpr_monitor.statics.stability_float`).  One set
        aside is named (``aside``), neither counted as a competing successor nor followed;
        it still prevents a NO_QUASI_STATIC outcome (it is then an undecided candidate).
        Returns (:class:`_SuccessorSearch`) the kind, the feasible candidate or None, the
        candidates not certified UNFEASIBLE besides it, s, the descriptions of those set aside."""
        eps = self.settings.epsilon
        end = min(seg.duration, b + max(self.settings.successor_window, self.settings.successor_probe))
        s = min(seg.duration, b + self.settings.successor_probe)
        step = 4.0 * eps
        kind, nxt, others = Successor.NONE_CERTIFIED, None, []
        aside: list[str] = []
        while True:
            vs = [self._certify(c, seg, s, s, guess) for c in cands]
            if later and all(v.status == Status.UNFEASIBLE for v in vs):
                vs += [self._certify(c, seg, s, s, guess) for c in later]
            feas = []
            far: list[Verdict] = []
            aside = []
            for v in vs:
                if v.status == Status.FEASIBLE:
                    why = self._set_aside(v, guess)
                    if why:
                        far.append(v)
                        aside.append(why)
                    else:
                        feas.append(v)
            open_ = [
                v for v in vs
                if v.status not in (Status.FEASIBLE, Status.UNFEASIBLE) and not self._excluded(v.taut, guess, seg, s)
            ]
            if len(feas) == 1 and not open_:
                changed = (set(taut) ^ set(feas[0].taut)) | {j}
                if s == b or self._unchanged(feas[0].taut, seg, b, s, changed, guess, 6):
                    return _SuccessorSearch(Successor.UNIQUE, feas[0], [], s, aside)
            if len(feas) > 1:
                return _SuccessorSearch(Successor.AMBIGUOUS, None, feas + open_, s, aside)
            if not feas and not open_ and not far:
                return _SuccessorSearch(Successor.NO_QUASI_STATIC, None, [], s, aside)
            kind = Successor.AMBIGUOUS if feas else Successor.NONE_CERTIFIED
            nxt = feas[0] if feas else None
            others = open_ if feas else open_ + far
            if s >= end:
                return _SuccessorSearch(kind, nxt, others, s, aside)
            s = min(end, b + step)
            step *= 4.0

    def _set_aside(self, v: Verdict, pose: np.ndarray) -> str:
        """Why the FEASIBLE candidate ``v`` does not count as a successor at the pose ``pose``
        (12 unknowns, the float pose of C at the event), or "" when it counts: its certified
        box farther than ``successor_reach`` from the pose (another equilibrium branch: the
        quasi-static platform moves continuously, micrometres within the successor window),
        or, with fewer than 6 cables, its equilibrium unstable by the float second-order test
        (:func:`~cdpr_monitor.statics.stability_float`, a negative value; not certified)."""
        d = _distance(v, np.asarray(pose[:12], dtype=np.float64))
        label = configuration_label(v.taut)
        why = []
        if d > self.settings.successor_reach:
            why.append(f"{d:.3g} m from the pose (successor_reach {self.settings.successor_reach:g} m)")
        if len(v.taut) < 6 and v.z is not None:
            lam = stability_float(self.model, v.z[:12], np.asarray(v.taut, dtype=np.intp))
            if lam < 0.0:
                why.append(f"its equilibrium unstable (float second-order test {lam:.3g})")
        return f"{label} certified feasible but " + " and ".join(why) if why else ""

    def _excluded(self, taut: tuple[int, ...], x: np.ndarray, seg: WinchSegment, s: float) -> bool:
        """``taut`` proven to have no solution at any pose within ``successor_radius``
        of x (each of the 12 coordinates) at segment offset s: some cable of it cannot
        be at its length there (its distance enclosure over that box excludes its
        length enclosure), or no tensions >= 0 balance the weight there
        (:func:`~cdpr_monitor.statics.no_equilibrium_near`, valid at every time)."""
        r = self.settings.successor_radius
        t = np.asarray(taut, dtype=np.intp)
        x = np.asarray(x[:12], dtype=np.float64)
        box = Interval(np.nextafter(x - r, -np.inf), np.nextafter(x + r, np.inf))
        rho = length_enclosure(seg, s, s)[t]
        try:
            dist = distances_interval(self.model, box, t)
        except IntervalError:
            dist = None
        if dist is not None and bool(np.any(dist.hi < rho.lo) or np.any(dist.lo > rho.hi)):
            return True
        key = (taut, x.tobytes())
        hit = self._exclusions.get(key)
        if hit is None:
            hit = no_equilibrium_near(self.model, x, r, t)
            if len(self._exclusions) > 256:
                self._exclusions.clear()
            self._exclusions[key] = hit
        return hit

    def _unchanged(
        self, taut: tuple[int, ...], seg: WinchSegment, lo: float, hi: float, changed: set[int],
        guess: np.ndarray, depth: int,
    ) -> bool:
        """``taut``'s pose certified on [lo, hi] and every cable's sign certified there
        except those of ``changed`` (bisection down to ``depth``)."""
        v = self._certify(taut, seg, lo, hi, guess)
        if v.box is not None and set(v.violated) | set(v.straddling) <= changed:
            return True
        mid = 0.5 * (lo + hi)
        if depth == 0 or not lo < mid < hi:
            return False
        return self._unchanged(taut, seg, lo, mid, changed, guess, depth - 1) and self._unchanged(
            taut, seg, mid, hi, changed, guess, depth - 1
        )


def _enclosure(lo: float, hi: float, digits: int = 6) -> str:
    """``[lo, hi]`` to ``digits`` significant digits, rounded outward from the floats' exact
    decimal values (the printed range contains the certified one)."""
    a = decimal.Context(prec=digits, rounding=decimal.ROUND_FLOOR).create_decimal(lo)
    b = decimal.Context(prec=digits, rounding=decimal.ROUND_CEILING).create_decimal(hi)
    return f"[{a:g}, {b:g}]"


def _with_refusal(rep: SegmentReport, refused: DeclaredStart) -> SegmentReport:
    """The first segment's report after a refused declared start: the refusal heads the reason
    of its REACQUIRED change, or, without one (the acquisition failed), the report's reason."""
    if rep.events and rep.events[0].cause == Cause.REACQUIRED:
        first = rep.events[0]
        return rep._replace(events=(first._replace(reason=f"{refused.reason}; {first.reason}"),) + rep.events[1:])
    return rep._replace(reason=f"{refused.reason}; {rep.reason}" if rep.reason else refused.reason)


def _distance(v: Verdict, x: np.ndarray) -> float:
    """Largest distance (m) from the 12 values ``x`` to the verdict's pose box (or its float
    solution where it has no box), over the coordinates of the 4 reference points."""
    if v.box is not None:
        b = v.box[:12]
        return float(np.max(np.maximum(np.abs(np.asarray(b.lo) - x), np.abs(np.asarray(b.hi) - x))))
    assert v.z is not None
    return float(np.max(np.abs(np.asarray(v.z[:12]) - x)))


def _successor_candidates(taut: tuple[int, ...], j: int) -> _Candidates:
    """The candidates for the configuration after cable j changed in C = ``taut`` (II-H): a
    gained cable (j slack in C: CABLE_BECAME_TAUT): C plus j if it has at most 6 cables, then C
    plus j minus each cable of C, and, when C has 6 cables, the 5-cable ones with j, tried later
    (II-E); a lost cable (TENSION_REACHED_ZERO): C minus j."""
    if j not in taut:
        base = tuple(sorted(taut + (j,)))
        cands = [tuple(c for c in base if c != k) for k in taut]
        if len(base) <= 6:
            cands.insert(0, base)
        # II-E: then 5-cable successors, when every 6-cable one is certified UNFEASIBLE
        later: list[tuple[int, ...]] = [c for c in combinations(base, 5) if j in c] if len(taut) == 6 else []
        return _Candidates(Cause.CABLE_BECAME_TAUT, cands, later)
    return _Candidates(Cause.TENSION_REACHED_ZERO, [tuple(c for c in taut if c != j)], [])


def _no_successor(
    found: _SuccessorSearch, taut: tuple[int, ...], j: int, cause: Cause, tried: list[tuple[int, ...]],
    br: _Bracket, note: str, aside_note: str, start: float,
) -> ConfigurationChange:
    """The change of cable j of C = ``taut`` when no successor is followed: no quasi-static
    successor (a certified QUASI_STATIC_END if C was certified up to the bracket, else nothing
    claimed), several feasible (AMBIGUOUS) or none certified; ``tried``: every candidate,
    ``start`` (s): the segment's start."""
    t_succ = start + found.s
    names = tuple(v.taut for v in found.others)
    labels = ", ".join(configuration_label(c) for c in names)
    if found.kind == Successor.NO_QUASI_STATIC and not br.certified_before:
        # C not certified up to the bracket: other changes may have happened in the
        # hole, the candidates of C need not hold the successor: nothing is claimed
        return ConfigurationChange(
            br.t_lo, br.t_hi, taut, (), cause, j, False,
            f"no successor among the candidates of {configuration_label(taut)} (all certified "
            f"unfeasible at t = {format_time(t_succ)} s), but {note}: not a certified end of the "
            "quasi-static regime",
            Successor.NONE_CERTIFIED,
        )
    if found.kind == Successor.NO_QUASI_STATIC:
        listed = ", ".join(configuration_label(c) for c in tried)
        return ConfigurationChange(
            br.t_lo, br.t_hi, taut, (), Cause.QUASI_STATIC_END, j, True,
            f"no quasi-static successor near the pose: every candidate ({listed}) certified "
            f"unfeasible at t = {format_time(t_succ)} s; the platform leaves the quasi-static regime",
            found.kind,
        )
    if found.kind == Successor.AMBIGUOUS:
        why = f"successor ambiguous: several configurations certified feasible: {labels}"
    else:
        why = (
            f"no successor configuration certified feasible up to t = {format_time(t_succ)} s"
            + (f" (not decided: {labels})" if labels else "")
        )
    if found.aside:
        why += f"; {aside_note}"
    return ConfigurationChange(br.t_lo, br.t_hi, taut, (), cause, j, False, why, found.kind, names)


def initial_tracker(
    model: Model, settings: TrackerSettings, taut: tuple[int, ...], x0: np.ndarray
) -> Tracker:
    """A tracker starting in configuration ``taut`` near the unknowns ``x0`` (12,)."""
    return Tracker(model=model, settings=settings, taut=tuple(sorted(taut)), guess=np.asarray(x0, dtype=np.float64))


def change_width_bound(settings: TrackerSettings, duration: float, t_max: float) -> float:
    """The widest enclosure ``t_upper - t_lower`` (s) of a certified change the tracker gives on an
    exact segment of ``duration`` s at times up to ``t_max`` s, when no uncertain or near-taut
    stretch precedes the change in its segment (rounded up).

    :meth:`Tracker._locate` encloses a change in ``[start + lower, start + b]`` rounded outward:
    ``lower`` is the start of the failed step, ``b`` the first point where the configuration is
    certified unfeasible.  The failed step is at most ``max(epsilon, duration / 2**max_depth)``
    long (halved until either bound); ``b`` moves on from its end by ``epsilon``, ``2 epsilon``,
    ``4 epsilon``, ... while each step is below 1e-4 s; a bracket not closed so is no change (an
    uncertain stretch).  A change after such a stretch (or a near-taut one) in the same segment
    has ``lower`` at the stretch's start: its enclosure is bounded only by the segment (no event
    time tolerance bounds it; refinement does not go on).  A bounded (measured) segment moves
    ``b`` up to its duration: not covered here."""
    eps = float(settings.epsilon)
    step = max(eps, float(duration) * 0.5 ** int(settings.max_depth))
    move, h = 0.0, eps
    while h < _LONGEST_MOVE:
        move += h
        h *= 2.0
    # the float sums of the steps and the two outward-rounded ends: a few ulps of the times
    return math.nextafter((step + move) * (1.0 + 1e-9) + 8.0 * math.ulp(abs(float(t_max)) + float(duration)),
                          math.inf)
