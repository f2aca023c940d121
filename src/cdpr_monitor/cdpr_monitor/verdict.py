"""The results of the certifier and the tracker: statuses, failure codes, verdicts, changes.

One module for every result type, shared by the numpy reference
(:mod:`cdpr_monitor.certify`), the compiled kernel (:mod:`cdpr_monitor.fastcert`)
and the tracker (:mod:`cdpr_monitor.tracker`):

* :class:`Status`: the feasibility status of a verdict or a segment (the values
  of ``cdpr_msgs/CableState``), :func:`worse` to combine two;
* :class:`Failure`: why a verdict is not FEASIBLE, as a code; :func:`failure_reason`
  gives its text from one table (:data:`REASONS`), so that both backends give the
  same reason for the same code and no code branches on reason text;
* :class:`Verdict`: one configuration over one time interval;
* :class:`Cause`, :class:`Successor`, :class:`ConfigurationChange`: a change of
  configuration (values of ``cdpr_msgs/ConfigurationChange``);
* :class:`SegmentReport`: the tracker's verdict for one winch segment;
* :class:`DeclaredStart`: whether a configuration declared at the start was certified there;
* :func:`bounds_time_range`, :func:`segment_time_range`: the absolute time range (rounded
  inward) on which a report's bounds hold.

Times in s, lengths and margins in m, tensions in N; cables are zero-based.
"""

from __future__ import annotations

import math
from enum import IntEnum
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from .interval import Interval

__all__ = [
    "REASONS",
    "STATICS_FAILURES",
    "Cause",
    "ConfigurationChange",
    "DeclaredStart",
    "Failure",
    "FailureError",
    "SegmentReport",
    "Status",
    "Successor",
    "Verdict",
    "bounds_time_range",
    "decided_room",
    "failure_reason",
    "failure_text",
    "near_taut_margins",
    "near_taut_reason",
    "overconstrained_verdict",
    "segment_time_range",
    "signs_reason",
    "uncertain_verdict",
    "worse",
]


class Status(IntEnum):
    """Feasibility status (values match ``cdpr_msgs/CableState``)."""

    FEASIBLE = 0
    UNCERTAIN = 1
    OVERCONSTRAINED = 2
    FAILED = 3
    UNFEASIBLE = 4
    GAP = 5
    NEAR_TAUT = 6


def worse(a: Status, b: Status) -> Status:
    """The weaker of two statuses of parts of one interval: FEASIBLE, then
    NEAR_TAUT, then the others by value (NEAR_TAUT's value 6 is its message
    constant, not its rank)."""
    ra = 0.5 if a == Status.NEAR_TAUT else float(a)
    rb = 0.5 if b == Status.NEAR_TAUT else float(b)
    return a if ra >= rb else b


class Failure(IntEnum):
    """Why a :class:`Verdict` is not FEASIBLE (``NONE`` when it is).

    The compiled kernel returns these values as its result codes (the kernel's
    constants are checked against them when :mod:`cdpr_monitor.fastcert` is
    imported); :func:`failure_reason` gives the text."""

    NONE = 0  # FEASIBLE: every sign certified
    SIGNS = 1  # pose certified; some margin or tension violated or not decided
    NEAR_TAUT = 2  # status NEAR_TAUT (undecided slack margins within [-delta, delta])
    OVERCONSTRAINED = 3  # more than 6 dominant cables: never certified
    NEWTON_FAILED = 4  # no float approximate solution
    SINGULAR_JACOBIAN = 5  # the float Jacobian at the approximate solution is not invertible
    KRAWCZYK_FAILED = 6  # the Krawczyk test did not certify a box
    POSE_ARITHMETIC = 7  # an interval operation of the pose test failed (detail: its message)
    STATICS_SINGULAR = 8  # statics: the midpoint matrix is singular
    STATICS_PIVOT = 9  # statics: a pivot interval holds 0 (detail: pivot)
    STATICS_NOT_CONTRACTING = 10  # statics (linear Krawczyk): ||I - Y A|| >= 1 (detail: beta)
    STATICS_EMPTY = 11  # statics (linear Krawczyk): empty iterate
    STATICS_ARITHMETIC = 12  # statics: an interval operation failed (detail: its message)
    POINT_OUTSIDE_BOX = 13  # (internal) the point-time Krawczyk start lies outside the box
    POINT_KRAWCZYK_FAILED = 14  # (internal) the point-time Krawczyk test failed


#: The text of each failure code; ``{...}`` fields come from the code's details.
REASONS: dict[Failure, str] = {
    Failure.NONE: "",
    Failure.SIGNS: "geometry {geometric}, statics {static}",
    Failure.NEAR_TAUT: "slack margin of cable(s) {cables} within {delta:.3g} m of taut (sign not decided)",
    Failure.OVERCONSTRAINED: "{n} dominant cables: more than 6 is overconstrained",
    Failure.NEWTON_FAILED: "Newton's method did not converge for this configuration",
    Failure.SINGULAR_JACOBIAN: "singular Jacobian at the approximate pose",
    Failure.KRAWCZYK_FAILED: "Krawczyk test failed: the interval is too long or the pose is near a singularity",
    Failure.POSE_ARITHMETIC: "{detail}",
    Failure.STATICS_SINGULAR: "midpoint matrix is singular",
    Failure.STATICS_PIVOT: "pivot {pivot} holds 0 after preconditioning",
    Failure.STATICS_NOT_CONTRACTING: "||I - Y A||_inf = {beta:.3g} >= 1: not contracting",
    Failure.STATICS_EMPTY: "Krawczyk iteration gave an empty set",
    Failure.STATICS_ARITHMETIC: "{detail}",
    Failure.POINT_OUTSIDE_BOX: "the approximate solution lies outside the certified box",
    Failure.POINT_KRAWCZYK_FAILED: "Krawczyk test at the point time failed",
}

#: Failures of the statics (II-D): their verdict reason reads ``statics: <text>``; the
#: text alone is the message of :class:`~cdpr_monitor.linear.SingularSystemError`.
STATICS_FAILURES = frozenset(
    {
        Failure.STATICS_SINGULAR,
        Failure.STATICS_PIVOT,
        Failure.STATICS_NOT_CONTRACTING,
        Failure.STATICS_EMPTY,
        Failure.STATICS_ARITHMETIC,
    }
)


def failure_text(failure: Failure, **detail: object) -> str:
    """The table text of ``failure`` (:data:`REASONS`) with its details filled in."""
    text = REASONS[failure]
    return text.format(**detail) if detail else text


class FailureError(ArithmeticError):
    """An arithmetic step could not conclude; ``failure`` says why (:class:`Failure`),
    ``detail`` holds the values of its text, which is the message."""

    def __init__(self, failure: Failure, **detail: object) -> None:
        super().__init__(failure_text(failure, **detail))
        self.failure = failure
        self.detail = detail

    def __reduce__(self) -> tuple[object, ...]:
        return (_rebuild_error, (type(self), self.failure, self.detail))


def _rebuild_error(cls: type[FailureError], failure: Failure, detail: dict[str, object]) -> FailureError:
    return cls(failure, **detail)


def failure_reason(failure: Failure, **detail: object) -> str:
    """:attr:`Verdict.reason` of a verdict whose failure code is ``failure``
    (``statics: `` before the text of a statics failure)."""
    text = failure_text(failure, **detail)
    return "statics: " + text if failure in STATICS_FAILURES else text


@lru_cache(maxsize=256)
def near_taut_reason(cables: tuple[int, ...], delta: float) -> str:
    """:attr:`Verdict.reason` of a NEAR_TAUT verdict (zero-based ``cables``, delta in m)."""
    return failure_reason(Failure.NEAR_TAUT, cables=", ".join(str(c + 1) for c in cables), delta=delta)


@lru_cache(maxsize=64)
def signs_reason(geometric: Status, static: Status) -> str:
    """:attr:`Verdict.reason` of a verdict with a certified pose and a sign not
    certified positive (:attr:`Failure.SIGNS`)."""
    return failure_reason(Failure.SIGNS, geometric=geometric.name.lower(), static=static.name.lower())


def near_taut_margins(lo: np.ndarray, hi: np.ndarray, straddling: tuple[int, ...] | list[int], delta: float) -> bool:
    """True iff every cable of ``straddling`` (not empty) has its margin enclosure
    ``[lo, hi]`` inside ``[-delta, delta]`` (a NaN bound fails)."""
    cables = list(straddling)
    return bool(cables) and all(-delta <= lo[c] and hi[c] <= delta for c in cables)


class Verdict(NamedTuple):
    """Result of a certification of configuration ``taut`` over ``[s_lo, s_hi]``
    (segment-local s, in s).

    ``box`` (12,) holds the unique pose solution (world coordinates of the four
    reference attachment points, m) for every time of the interval when the pose
    was certified (12 + n with the tensions' lambda for n < 6 cables);
    ``tensions`` (m,) in N (exact 0 for slack cables);
    ``margins`` (m,) ``rho_i - |A_i B_i|`` in m (exact 0 for dominant cables).
    ``violated`` lists cables with a certified violation (slack cable with
    margin < 0, dominant cable with tension < 0); ``straddling`` those whose
    sign is not decided.  ``z`` is the float approximate solution used.
    ``room`` (dimensionless) is the smallest ratio, over the positive lower bounds
    of the margins and tensions, of the lower bound to its enclosure's width
    (inf if there is none): how far the certified signs are from undecided (the
    tracker grows its step from it; it has no bearing on what is certified).
    ``near_taut`` (status NEAR_TAUT only) lists the slack cables whose margin is
    enclosed in ``[-delta, delta]`` without a certified sign (they are also in
    ``straddling``); see :mod:`cdpr_monitor.certify` for what that certifies.
    ``failure`` is the code of ``reason`` (:class:`Failure`).
    """

    status: Status
    geometric: Status
    static: Status
    taut: tuple[int, ...]
    s_lo: float
    s_hi: float
    box: Interval | None
    tensions: Interval | None
    margins: Interval | None
    violated: tuple[int, ...]
    straddling: tuple[int, ...]
    reason: str
    z: np.ndarray | None
    room: float = 0.0
    near_taut: tuple[int, ...] = ()
    failure: Failure = Failure.NONE


_EMPTY: tuple[int, ...] = ()


def uncertain_verdict(
    taut: tuple[int, ...], s_lo: float, s_hi: float, failure: Failure, z: np.ndarray | None, **detail: object
) -> Verdict:
    """The UNCERTAIN verdict of a failed pose test (nothing certified)."""
    return Verdict(
        Status.UNCERTAIN, Status.UNCERTAIN, Status.UNCERTAIN, taut, s_lo, s_hi,
        None, None, None, _EMPTY, _EMPTY, failure_reason(failure, **detail), z, failure=failure,
    )


def overconstrained_verdict(taut: tuple[int, ...], s_lo: float, s_hi: float) -> Verdict:
    """The verdict of more than 6 dominant cables (never certified)."""
    return Verdict(
        Status.OVERCONSTRAINED, Status.OVERCONSTRAINED, Status.OVERCONSTRAINED, taut,
        s_lo, s_hi, None, None, None, _EMPTY, _EMPTY,
        failure_reason(Failure.OVERCONSTRAINED, n=len(taut)), None, failure=Failure.OVERCONSTRAINED,
    )


def decided_room(margins: Interval, tensions: Interval) -> float:
    """:attr:`Verdict.room` of these enclosures (m,) (zeros of the other kind skipped)."""
    lo = margins.lo + tensions.lo
    width = (margins.hi - margins.lo) + (tensions.hi - tensions.lo)
    decided = lo > 0.0
    if not bool(decided.any()):
        return float("inf")
    return float((lo[decided] / np.maximum(width[decided], 1e-300)).min())


class Cause(IntEnum):
    """Cause of a configuration change (values match ``cdpr_msgs``)."""

    CABLE_BECAME_TAUT = 0
    TENSION_REACHED_ZERO = 1
    UNKNOWN = 2
    # a change after which no candidate configuration holds near the pose (every one
    # certified UNFEASIBLE): the platform leaves the quasi-static regime (it must jump)
    QUASI_STATIC_END = 3
    # the tracker had no configuration and certified one (Tracker.acquire)
    REACQUIRED = 4


class Successor(IntEnum):
    """How the configuration after a change was established (``Tracker._successor``)."""

    UNIQUE = 0  # one candidate certified FEASIBLE, every other certified UNFEASIBLE
    AMBIGUOUS = 1  # one or several FEASIBLE, the others not all certified UNFEASIBLE
    NONE_CERTIFIED = 2  # no candidate certified FEASIBLE, not all certified UNFEASIBLE
    NO_QUASI_STATIC = 3  # every candidate certified UNFEASIBLE (cause QUASI_STATIC_END)
    SIMULTANEOUS = 4  # several cables changed within the bracket: no candidate list


class ConfigurationChange(NamedTuple):
    """A change of cable configuration; times in s (absolute, simulated).

    ``successor`` says how ``after`` was established; ``candidates`` lists the
    candidate configurations not certified UNFEASIBLE when the successor is not
    UNIQUE (the ambiguity); ``t_successor`` is the time at which ``after`` was
    certified FEASIBLE (NaN if it was not)."""

    t_lower: float
    t_upper: float
    before: tuple[int, ...]  # zero-based dominant cables
    after: tuple[int, ...]
    cause: Cause
    cable: int  # zero-based, -1 if unknown
    certified: bool
    reason: str
    successor: Successor = Successor.UNIQUE
    candidates: tuple[tuple[int, ...], ...] = ()
    t_successor: float = math.nan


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


class DeclaredStart(NamedTuple):
    """The check of a configuration declared at the start (``Tracker.declared_start``): the
    declared configuration ``taut`` certified at the single time ``t`` (s, absolute: the start
    of the first segment) by the tracker's own certification.

    ``proved``: certified FEASIBLE there (or NEAR_TAUT: pose and tensions certified, the named
    slack cables within ``near_taut_tolerance`` of taut), the tracker goes on in it.
    ``refused``: certified not to hold there (UNFEASIBLE: a certified violation; or
    OVERCONSTRAINED, never certified): the tracker acquires instead, nothing is published in its
    name.  Neither (not decided, e.g. under coarse measurement bounds): the tracker follows it
    without a certificate (no change from it is certified until one of its own) and says so.
    ``status`` is the certification's status; ``cables`` (zero-based) the certified violations
    (a slack cable with margin < 0, a dominant cable with tension < 0), ``bounds`` the enclosure
    of each one's margin (m) or tension (N), in the same order; ``reason`` says it in words
    (one-based cable numbers)."""

    taut: tuple[int, ...]
    t: float
    proved: bool
    refused: bool
    status: Status
    cables: tuple[int, ...]
    bounds: tuple[tuple[float, float], ...]
    reason: str


def _sum_inward(a: float, b: float, lower: bool) -> float:
    """fl(a + b) moved one ulp towards the inside when rounding moved it outside the
    exact a + b (inside = above it for a lower end, below it for an upper end)."""
    s = a + b
    bb = s - a
    err = (a - (s - bb)) + (b - bb)  # TwoSum: a + b = s + err exactly
    if lower and err > 0.0:
        return float(np.nextafter(s, np.inf))
    if not lower and err < 0.0:
        return float(np.nextafter(s, -np.inf))
    return s


def bounds_time_range(report: SegmentReport) -> tuple[float, float] | None:
    """Absolute time range (s, simulated) on which ``report.verdict``'s box, tensions
    and margins hold (the verdict's segment offsets plus the segment start, rounded
    inward), or None without a verdict."""
    v = report.verdict
    if v is None or v.box is None:
        return None
    return segment_time_range(report.t_start, v.s_lo, v.s_hi)


def segment_time_range(t_start: float, s_lo: float, s_hi: float) -> tuple[float, float]:
    """Absolute time range (s) of the segment offsets ``[s_lo, s_hi]`` of a segment starting at
    ``t_start``, rounded inward (each end at most one ulp inside the exact sum)."""
    return _sum_inward(t_start, s_lo, True), _sum_inward(t_start, s_hi, False)
