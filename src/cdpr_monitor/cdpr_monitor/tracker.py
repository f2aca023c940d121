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
* the successor configuration is chosen as in II-H: every candidate (C plus the
  gained cable, minus at most one cable; or C minus the lost cable) is
  certified at ``t_alpha = b + probe``; exactly one must be FEASIBLE, otherwise
  the verdict is OVERCONSTRAINED (several feasible, or several cables violated
  at once: simultaneous changes) or FAILED (none).

Nothing is guessed: after an OVERCONSTRAINED or FAILED verdict the tracker has
no configuration until :meth:`Tracker.acquire` certifies exactly one.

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

from dataclasses import dataclass, field
from enum import IntEnum
from itertools import combinations
from typing import NamedTuple

import numpy as np

from .certify import Data, Status, Verdict, certify_configuration, worse
from .interval import hull
from .model import Model
from .params import TRACKER_DEFAULTS, configuration_label
from .winch import WinchSegment


class Cause(IntEnum):
    """Cause of a configuration change (values match ``cdpr_msgs``)."""

    CABLE_BECAME_TAUT = 0
    TENSION_REACHED_ZERO = 1
    UNKNOWN = 2


class ConfigurationChange(NamedTuple):
    """A change of cable configuration; times in s (absolute, simulated)."""

    t_lower: float
    t_upper: float
    before: tuple[int, ...]  # zero-based dominant cables
    after: tuple[int, ...]
    cause: Cause
    cable: int  # zero-based, -1 if unknown
    certified: bool
    reason: str


class SegmentReport(NamedTuple):
    """The tracker's verdict for one winch segment.

    ``status`` is FEASIBLE when every part of the segment was certified and every
    change in it is certified; NEAR_TAUT when in addition some part was certified
    NEAR_TAUT (and nothing is worse); ``verdict`` is the certificate of the final
    configuration on the last certified part of the segment (hull of the
    boxes of its sub-intervals, status NEAR_TAUT with the union of the near-taut
    cables if one of them was), or None.
    """

    sequence: int
    t_start: float
    t_end: float
    status: Status
    taut: tuple[int, ...] | None  # configuration at the end of the segment
    verdict: Verdict | None
    events: tuple[ConfigurationChange, ...]
    subdivisions: int
    reason: str
    work: int = 0  # certifications made for this segment (bounded by max_certifications)
    near_taut_tolerance: float = 0.0  # delta (m) of a NEAR_TAUT status, else 0


@dataclass(frozen=True)
class TrackerSettings:
    """Settings of the tracking; the defaults are those of ``params/tracker.yaml``
    (:data:`cdpr_monitor.params.TRACKER_DEFAULTS`).

    ``epsilon`` (s): smallest step of the adaptive halving; ``max_depth``: most
    halvings of one step; ``max_certifications``: the per-segment work bound;
    ``near_taut`` (m): the tolerance delta of the NEAR_TAUT status.
    """

    epsilon: float = float(TRACKER_DEFAULTS["epsilon"])
    max_depth: int = int(TRACKER_DEFAULTS["max_subdivision_depth"])
    inflation: float = float(TRACKER_DEFAULTS["krawczyk_inflation"])
    successor_probe: float = float(TRACKER_DEFAULTS["successor_probe"])
    method: str = "gauss"
    max_certifications: int = int(TRACKER_DEFAULTS["max_certifications"])
    near_taut: float = float(TRACKER_DEFAULTS["near_taut_tolerance"])

    @classmethod
    def from_params(cls, tracker: object) -> TrackerSettings:
        return cls(
            epsilon=float(tracker.epsilon),  # type: ignore[attr-defined]
            max_depth=int(tracker.max_subdivision_depth),  # type: ignore[attr-defined]
            inflation=float(tracker.krawczyk_inflation),  # type: ignore[attr-defined]
            successor_probe=float(tracker.successor_probe),  # type: ignore[attr-defined]
            max_certifications=int(tracker.max_certifications),  # type: ignore[attr-defined]
            near_taut=float(tracker.near_taut_tolerance),  # type: ignore[attr-defined]
        )


class WorkBoundReached(Exception):
    """Raised by :meth:`Tracker._certify` when the segment's work bound is used up."""


class _PoseLost(Exception):
    """C's pose is not certified at a single time s of the segment."""

    def __init__(self, s: float, reason: str) -> None:
        super().__init__(reason)
        self.s = s
        self.reason = reason


_POINT_CHECK_DEPTH = 4  # halvings with the pose test failing before the point s is tried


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


def _merge(a: Verdict | None, b: Verdict) -> Verdict:
    """Hull of two FEASIBLE or NEAR_TAUT verdicts of the same configuration on
    adjacent intervals (NEAR_TAUT if either is, with both near-taut sets)."""
    if a is None or a.taut != b.taut or a.box is None or b.box is None:
        return b
    assert a.tensions is not None and b.tensions is not None
    assert a.margins is not None and b.margins is not None
    near = tuple(sorted(set(a.near_taut) | set(b.near_taut)))
    out = b._replace(
        s_lo=min(a.s_lo, b.s_lo),
        box=hull(a.box, b.box),
        tensions=hull(a.tensions, b.tensions),
        margins=hull(a.margins, b.margins),
        room=min(a.room, b.room),
    )
    if near and b.status != Status.NEAR_TAUT:
        out = out._replace(
            status=a.status, geometric=a.geometric, straddling=near, near_taut=near, reason=a.reason
        )
    elif near:
        out = out._replace(straddling=near, near_taut=near)
    return out


@dataclass
class Tracker:
    """Online tracker of the cable configuration (one instance per run)."""

    model: Model
    settings: TrackerSettings
    taut: tuple[int, ...] | None
    guess: np.ndarray  # approximate solution (12 or 12 + n)
    data: Data = field(default_factory=Data)
    segments: int = 0
    last_sequence: int | None = None
    _continuous: bool = True  # C certified without a hole since the last change
    _step: float = 0.0  # last certified step length (s), carried over segments
    _stretch_end: float = 0.0
    _work: int = 0  # certifications made for the current segment
    _limit: int | None = None  # the work bound while process() runs (direct calls are unbounded)
    _near_end: bool = False  # the last segment ended with a near-taut piece
    hole_since: float | None = None  # absolute time (s) since which C is not continuous

    # -- public API ---------------------------------------------------------------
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
        try:
            return self._process(seg)
        finally:
            self._limit = None

    def _process(self, seg: WinchSegment) -> SegmentReport:
        if self.taut is None:
            try:
                found = self.acquire(seg, 0.0)
            except WorkBoundReached:
                return SegmentReport(
                    seg.sequence, seg.start, seg.end, Status.UNCERTAIN, None, None, (), 0,
                    f"work bound of {self.settings.max_certifications} certifications reached "
                    "while re-acquiring the configuration (lost track)", self._work,
                )
            if found is None:
                return SegmentReport(
                    seg.sequence, seg.start, seg.end, Status.FAILED, None, None, (), 0,
                    "no configuration could be certified (lost track)", self._work,
                )
            self._near_end = False
            self.hole_since = None
        return self._advance(seg)

    def acquire(self, seg: WinchSegment, s: float) -> tuple[int, ...] | None:
        """Re-acquire the configuration at segment offset s: certify every 6-cable
        and 5-cable configuration at that instant from the current pose guess;
        succeeds iff exactly one is FEASIBLE."""
        m = self.model.n_cables
        feasible: list[Verdict] = []
        for n in (6, 5):
            for cand in combinations(range(m), n):
                v = self._certify(cand, seg, s, s, self.guess)
                if v.status == Status.FEASIBLE:
                    feasible.append(v)
            if feasible:
                break
        if len(feasible) == 1:
            self.taut = feasible[0].taut
            assert feasible[0].z is not None
            self.guess = feasible[0].z
            self._continuous = True
            return self.taut
        self.taut = None
        return None

    # -- internals ------------------------------------------------------------------
    def _certify(
        self, taut: tuple[int, ...], seg: WinchSegment, s_lo: float, s_hi: float, guess: np.ndarray
    ) -> Verdict:
        """One certification, counted against the segment's work bound (inside
        :meth:`process`: raises :class:`WorkBoundReached` once ``max_certifications``
        were made)."""
        if self._limit is not None and self._work >= self._limit:
            raise WorkBoundReached
        self._work += 1
        return certify_configuration(
            self.model, self.data, taut, seg, s_lo, s_hi, guess,
            self.settings.inflation, self.settings.method, validate=False,
            near_taut=self.settings.near_taut,
        )

    def _advance(self, seg: WinchSegment) -> SegmentReport:
        eps = self.settings.epsilon
        dur = seg.duration
        s = 0.0
        h = self._step if self._step > 0.0 else dur
        events: list[ConfigurationChange] = []
        status = Status.FEASIBLE
        reasons: list[str] = []
        merged: Verdict | None = None
        subdivisions = 0
        depth = 0  # halvings of the current step
        stretch_start: float | None = None  # start of a hole (uncertain or near-taut) not yet resolved
        pending: list[str] = []  # descriptions of its uncertain parts
        near_s = self._near_end  # s ends a near-taut piece
        near_reason = ""
        near_part = False  # a near-taut piece not inside a certified event bracket
        assert self.taut is not None
        try:
            while s < dur:
                end = min(dur, s + h)
                v = self._certify(self.taut, seg, s, end, self.guess)
                subdivisions += 1
                if v.status == Status.FEASIBLE:
                    assert v.z is not None
                    self.guess = v.z
                    merged = _merge(merged, v)
                    s = end
                    h = _growth(v) * h
                    self._step = h  # the next segment starts with the grown step
                    near_s = False
                    depth = 0
                    continue
                if v.status == Status.OVERCONSTRAINED:
                    return self._lost(seg, s, Status.OVERCONSTRAINED, v.reason, events, subdivisions)
                short = end - s <= eps or depth >= self.settings.max_depth
                if v.status == Status.NEAR_TAUT and near_s:
                    # at rest (after a near-taut piece): accept [s, end] as near-taut, one
                    # certification per step as in motion.  A margin that really crosses 0
                    # leaves [-delta, delta] and is located as usual; the bracket of that
                    # change starts at the near-taut stretch in any case
                    assert v.z is not None
                    if stretch_start is None:
                        stretch_start = s
                    merged = _merge(merged, v)
                    near_reason = v.reason
                    near_part = True
                    self.guess = v.z
                    s = end
                    h = 2.0 * h
                    self._step = h
                    depth = 0
                    continue
                if depth == _POINT_CHECK_DEPTH and v.box is None:
                    # after repeated failures of the pose test: if C's pose cannot be
                    # certified even at the single time s, no shorter step can certify
                    # it (hostile data: absurd lengths or velocities); stop here
                    pt = self._certify(self.taut, seg, s, s, self.guess)
                    if pt.box is None:
                        raise _PoseLost(s, pt.reason)
                if not short:
                    h = 0.5 * (end - s)
                    depth += 1
                    continue
                # [s, end] is shorter than epsilon (or halved max_depth times) and
                # not certified: locate the change
                depth = 0
                outcome = self._locate(seg, s, end, stretch_start)
                if outcome is None:  # [s, end] certified in pieces
                    merged = None
                    s = end
                    continue
                if isinstance(outcome, ConfigurationChange):
                    events.append(outcome)
                    if outcome.certified:
                        pending.clear()  # the uncertain stretch lies inside the certified bracket
                        near_part = False  # so does a near-taut one
                    else:
                        status = worse(status, Status.UNCERTAIN)
                        reasons += pending + [outcome.reason]
                        pending.clear()
                    stretch_start = None
                    near_s = False
                    if not outcome.after:
                        simultaneous = outcome.cause == Cause.UNKNOWN or "several" in outcome.reason
                        st = Status.OVERCONSTRAINED if simultaneous else Status.FAILED
                        return self._lost(seg, self._stretch_end, st, outcome.reason, events, subdivisions)
                    if self._continuous:  # set by _locate with the successor
                        self.hole_since = None
                    merged = None
                    s = self._stretch_end
                    h = dur - s
                else:
                    # tangential contact or rounding limit: C still holds at the stretch
                    # end, but the stretch is not certified.  If a change follows in this
                    # segment, its bracket starts at the stretch (and stays certified);
                    # otherwise the stretch is reported UNCERTAIN.
                    if stretch_start is None:
                        stretch_start = s
                    b = self._stretch_end
                    w = self._certify(self.taut, seg, s, b, self.guess)
                    if w.status == Status.NEAR_TAUT:
                        # the stretch is near-taut as a whole; it enters rest if C is
                        # still near-taut at its end (else a tangential contact)
                        merged = _merge(merged, w)
                        near_reason = w.reason
                        near_part = True
                        near_s = self._certify(self.taut, seg, b, b, self.guess).status == Status.NEAR_TAUT
                    else:
                        pending.append(outcome)
                        merged = None  # the verdict covers only certified time after the stretch
                        near_s = False
                    s = b
                    h = dur - s
        except (WorkBoundReached, _PoseLost) as stop:
            # nothing is certified from s on: report it, keep C (not continuous any more)
            status = worse(status, Status.UNCERTAIN)
            if stretch_start is None:
                stretch_start = s
            assert self.taut is not None
            why = (
                f"work bound of {self.settings.max_certifications} certifications reached"
                if isinstance(stop, WorkBoundReached)
                else f"pose not certified at t = {seg.start + stop.s:.12g} s itself ({stop.reason})"
            )
            reasons += pending + [
                f"{why}: configuration {configuration_label(self.taut)} not certified on "
                f"[{_down(seg.start + s):.12g}, {seg.end:.12g}] s"
            ]
            pending.clear()
            near_s = False
            self._step = 0.0
        if pending:
            status = worse(status, Status.UNCERTAIN)
            reasons += pending
        if near_part:
            status = worse(status, Status.NEAR_TAUT)
        if stretch_start is not None:
            self._continuous = False
            if self.hole_since is None:
                self.hole_since = _down(seg.start + stretch_start)
        self._near_end = near_s
        if status == Status.NEAR_TAUT and not reasons:
            reasons.append(near_reason)
        return SegmentReport(
            seg.sequence, seg.start, seg.end, status, self.taut, merged, tuple(events),
            subdivisions, "; ".join(reasons), self._work,
            self.settings.near_taut if status == Status.NEAR_TAUT else 0.0,
        )

    def _lost(
        self, seg: WinchSegment, s: float, status: Status, reason: str,
        events: list[ConfigurationChange], subdivisions: int,
    ) -> SegmentReport:
        self.taut = None
        return SegmentReport(
            seg.sequence, seg.start, seg.end, status, None, None, tuple(events), subdivisions,
            f"at t = {seg.start + s:.12g} s: {reason}", self._work,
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

    def _locate(
        self, seg: WinchSegment, a: float, b: float, since: float | None = None
    ) -> ConfigurationChange | str | None:
        """C holds on [.., a] (certified) but is not certified on [a, b], b - a <= eps.

        The end of the bracket moves forward (steps eps, 2 eps, 4 eps, ...) while C
        is uncertain at it (the crossing is within the rounding resolution of the
        point); it stops where C is certified UNFEASIBLE (a change in (a, b']) or
        FEASIBLE (no change located: an uncertain stretch [a, b']).
        """
        assert self.taut is not None
        taut = self.taut
        eps = self.settings.epsilon
        step = eps
        lower = a if since is None else since  # C certified on [.., lower]
        t_lo = _down(seg.start + lower)
        if not self._continuous and self.hole_since is not None:
            # C was not certified on a hole since the last change: the change may lie in it
            t_lo = min(t_lo, self.hole_since)
        p = self._certify(taut, seg, b, b, self.guess)
        while p.status in (Status.UNCERTAIN, Status.NEAR_TAUT) and b < seg.duration and step < 1e-4:
            b = min(seg.duration, b + step)
            step *= 2.0
            p = self._certify(taut, seg, b, b, self.guess)
        t_hi = _up(seg.start + b)
        self._stretch_end = b
        if p.status == Status.FEASIBLE and self._certify_pieces(seg, a, b, 12):
            # near a crossing just after b the margin's enclosure over [a, b] can
            # straddle 0 while both ends are certified: shorter pieces certify it
            return None
        if p.status == Status.FEASIBLE:
            return (
                f"[{t_lo:.12g}, {t_hi:.12g}] s: configuration {configuration_label(taut)} not "
                "certified (tangential contact or rounding limit), feasible at both ends"
            )
        if p.status != Status.UNFEASIBLE:
            return (
                f"[{t_lo:.12g}, {t_hi:.12g}] s: configuration {configuration_label(taut)} "
                f"uncertain ({p.reason})"
            )
        certified_before = self._continuous
        note = "" if certified_before else "configuration not certified on a stretch before the change"
        if certified_before and len(p.violated) == 1:
            # every other cable must keep its certified sign over the whole bracket,
            # or the cable named as the cause might not be the first to change
            w = self._certify(taut, seg, lower, b, self.guess)
            undecided = set(w.violated) | set(w.straddling)
            if w.box is None or not undecided <= set(p.violated):
                certified_before = False
                note = "other cables not decided over the event bracket"
        gained = [c for c in p.violated if c not in taut]
        lost = [c for c in p.violated if c in taut]
        if len(p.violated) != 1:
            return ConfigurationChange(
                t_lo, t_hi, taut, (), Cause.UNKNOWN, -1, False,
                f"simultaneous changes of cables {[c + 1 for c in p.violated]} within "
                f"[{t_lo:.12g}, {t_hi:.12g}] s (overconstrained time interval)",
            )
        if gained:
            j = gained[0]
            cause = Cause.CABLE_BECAME_TAUT
            base = tuple(sorted(taut + (j,)))
            cands = [tuple(c for c in base if c != k) for k in taut]
            if len(base) <= 6:
                cands.insert(0, base)
        else:
            j = lost[0]
            cause = Cause.TENSION_REACHED_ZERO
            base = taut
            cands = [tuple(c for c in taut if c != j)]
        assert p.z is not None
        s_alpha = min(seg.duration, b + self.settings.successor_probe)
        feasible = self._feasible(cands, seg, s_alpha, p.z)
        if cause == Cause.CABLE_BECAME_TAUT and not feasible and len(taut) == 6:
            # II-E: the successor may have fewer than 6 cables
            five: list[tuple[int, ...]] = [c for c in combinations(base, 5) if j in c]
            feasible = self._feasible(five, seg, s_alpha, p.z)
        if len(feasible) == 1:
            nxt = feasible[0]
            assert nxt.z is not None
            self.taut = nxt.taut
            self.guess = nxt.z
            self._continuous = True
            return ConfigurationChange(t_lo, t_hi, taut, nxt.taut, cause, j, certified_before, note)
        if len(feasible) > 1:
            why = "several successor configurations feasible: " + ", ".join(
                configuration_label(v.taut) for v in feasible
            )
        else:
            why = f"no successor configuration certified feasible at t = {seg.start + s_alpha:.12g} s"
        return ConfigurationChange(t_lo, t_hi, taut, (), cause, j, False, why)

    def _feasible(
        self, cands: list[tuple[int, ...]], seg: WinchSegment, s: float, guess: np.ndarray
    ) -> list[Verdict]:
        out = []
        for cand in cands:
            v = self._certify(cand, seg, s, s, guess)
            if v.status == Status.FEASIBLE:
                out.append(v)
        return out


def _sum_inward(a: float, b: float, lower: bool) -> float:
    """fl(a + b) moved one ulp towards the inside when rounding moved it outside the
    exact a + b (inside = above it for a lower end, below it for an upper end)."""
    s = a + b
    bb = s - a
    err = (a - (s - bb)) + (b - bb)  # TwoSum: a + b = s + err exactly
    if lower and err > 0.0:
        return _up(s)
    if not lower and err < 0.0:
        return _down(s)
    return s


def bounds_time_range(report: SegmentReport) -> tuple[float, float] | None:
    """Absolute time range (s, simulated) on which ``report.verdict``'s box, tensions
    and margins hold (the verdict's segment offsets plus the segment start, rounded
    inward), or None without a verdict."""
    v = report.verdict
    if v is None or v.box is None:
        return None
    return _sum_inward(report.t_start, v.s_lo, True), _sum_inward(report.t_start, v.s_hi, False)


def initial_tracker(
    model: Model, settings: TrackerSettings, taut: tuple[int, ...], x0: np.ndarray
) -> Tracker:
    """A tracker starting in configuration ``taut`` near the unknowns ``x0`` (12,)."""
    return Tracker(model=model, settings=settings, taut=tuple(sorted(taut)), guess=np.asarray(x0, dtype=np.float64))
