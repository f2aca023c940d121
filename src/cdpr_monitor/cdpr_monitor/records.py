"""The records of the suite's messages and the one field mapping to them (ROS-free).

One frozen dataclass per ``cdpr_msgs`` message the suite publishes, with the values of the
message's fields: :class:`State` (``CableState``), :class:`Change` (``ConfigurationChange``),
:class:`Withdrawn` (``Withdrawal``), :class:`Alarm` (``SlackAlarm``), :class:`Winch`
(``WinchState``); ``from_msg`` reads one from a deserialized message (a bag; older bags without
later fields read with their defaults).  Statuses and causes are :class:`~cdpr_monitor.verdict.Status`
and :class:`~cdpr_monitor.verdict.Cause` (a value neither has, e.g. from a newer bag, stays an
``int``; the names: :data:`STATUS_NAMES`, :data:`CAUSE_NAMES`).

The one mapping of the library's results to the messages' fields, shared by the certifier node
(it writes its messages from these records: ``nodes.cdr.CableStateBuilder``,
``nodes.messages.change_msg``) and ``cdpr-monitor analyze --recertify`` (it compares them with a
bag's): :func:`state_of_report` (a :class:`~cdpr_monitor.verdict.SegmentReport`),
:func:`change_of_event` (a :class:`~cdpr_monitor.verdict.ConfigurationChange`),
:func:`gap_state` and :func:`withdrawn_of` (what :func:`cdpr_monitor.stream.apply` decided).

Cables in the records are one-based (the messages' convention), zero-based in the library;
times in s (simulated), tensions in N, margins and lengths in m, velocities in m/s.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Iterable, Sequence
from enum import IntEnum
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from .params import configuration_label
from .verdict import Cause, ConfigurationChange, DeclaredStart, SegmentReport, Status, bounds_time_range
from .winch import bounds_from_fields

if TYPE_CHECKING:
    from .stream import WithdrawnVerdict

__all__ = [
    "ALARM_KINDS",
    "CAUSE_NAMES",
    "CHANGE_FIELDS",
    "SEVERITIES",
    "STATE_FIELDS",
    "STATUS_NAMES",
    "WITHDRAWN",
    "Alarm",
    "Change",
    "MeasurementBounds",
    "State",
    "Winch",
    "Withdrawn",
    "change_of_event",
    "changed_cables",
    "declared_dict",
    "event_dict",
    "gap_state",
    "same_change",
    "same_value",
    "show_value",
    "state_of_report",
    "stream_bounds",
    "value_name",
    "withdrawn_of",
]

#: the analysis' status of a CableState that a Withdrawal withdrew (not a cdpr_msgs constant)
WITHDRAWN = 255
#: CableState status values by name (:class:`Status`, and :data:`WITHDRAWN`)
STATUS_NAMES = {**{int(s): s.name for s in Status}, WITHDRAWN: "WITHDRAWN"}
#: ConfigurationChange cause values by name (:class:`Cause`)
CAUSE_NAMES = {int(c): c.name for c in Cause}
#: constants of cdpr_msgs/SlackAlarm (kind and severity; no library enum has them)
ALARM_KINDS = {0: "CABLE_BECAME_SLACK", 1: "CONTROL_LOST", 2: "VERDICT_UNCERTAIN", 3: "DATA_FAULT",
               4: "QUASI_STATIC_LOST", 5: "CABLE_BECAME_TAUT"}
SEVERITIES = {0: "INFO", 1: "WARN", 2: "ERROR"}

#: the State / Change fields ``--recertify`` compares (floats exactly)
STATE_FIELDS = ("t_start", "t_end", "status", "configuration", "taut", "reason", "subdivisions",
                "tension_lo", "tension_hi", "margin_lo", "margin_hi", "bounds_t_start", "bounds_t_end")
CHANGE_FIELDS = ("t_lower", "t_upper", "before", "after", "cause", "cable", "certified", "reason", "became_taut",
                 "became_slack")


_FLOAT64 = np.dtype(np.float64)


def _floats(a: Any) -> np.ndarray:
    if type(a) is np.ndarray and a.ndim == 1 and a.dtype == _FLOAT64:  # the common case, without a call
        return a
    return np.asarray(a, dtype=np.float64).reshape(-1)


def _ints(a: Any) -> tuple[int, ...]:
    return tuple(int(x) for x in np.asarray(a).reshape(-1))


def value_name(table: dict[int, str], value: int) -> str:
    """The name of a message constant's ``value`` in ``table`` (``#value`` if it has none)."""
    return table.get(int(value), f"#{int(value)}")


_STATUS_OF: dict[int, Status] = {int(s): s for s in Status}


def _status(value: Any) -> Status | int:
    """The :class:`Status` of a message's value (a value it has not: the int)."""
    v = int(value)
    got = _STATUS_OF.get(v)
    return got if got is not None else v


def _cause(value: Any) -> Cause | int:
    """The :class:`Cause` of a message's value (a value it has not: the int)."""
    v = int(value)
    return Cause(v) if v in CAUSE_NAMES else v


@dataclasses.dataclass(frozen=True)
class State:
    """One ``cdpr_msgs/CableState``: times in s, tensions in N, margins in m, cables one-based."""

    sequence: int
    t_start: float
    t_end: float
    status: Status | int  # an int: a value no Status has (WITHDRAWN, a newer bag's)
    reason: str
    taut: tuple[int, ...]
    configuration: str
    tension_lo: np.ndarray
    tension_hi: np.ndarray
    margin_lo: np.ndarray
    margin_hi: np.ndarray
    subdivisions: int
    bounds_t_start: float = 0.0  # where the tension and margin bounds hold (0, 0: no bounds)
    bounds_t_end: float = 0.0
    near_taut: tuple[int, ...] = ()  # status NEAR_TAUT: cables within near_taut_tolerance of taut
    near_taut_tolerance: float = 0.0  # m

    @classmethod
    def from_msg(cls, m: Any) -> State:
        """The record of one deserialized ``cdpr_msgs/CableState``."""
        return cls(int(m.sequence), float(m.t_start), float(m.t_end), _status(m.status), str(m.reason),
                   _ints(m.taut_cables), str(m.configuration), _floats(m.tension_lower),
                   _floats(m.tension_upper), _floats(m.slack_margin_lower), _floats(m.slack_margin_upper),
                   int(m.subdivisions), float(getattr(m, "bounds_t_start", 0.0)),
                   float(getattr(m, "bounds_t_end", 0.0)), _ints(getattr(m, "near_taut_cables", ())),
                   float(getattr(m, "near_taut_tolerance", 0.0)))

    @property
    def status_name(self) -> str:
        """The status as its ``CableState`` constant name (FEASIBLE, GAP, ...)."""
        return value_name(STATUS_NAMES, self.status)


@dataclasses.dataclass(frozen=True)
class Change:
    """One ``cdpr_msgs/ConfigurationChange`` (cables one-based; ``cable`` 0 = unknown): ``cause``
    and ``cable`` name the triggering event, ``became_taut`` / ``became_slack`` every cable that
    changed state (the message's ``cables_taut`` / ``cables_slack``)."""

    t_lower: float
    t_upper: float
    before: str
    after: str
    taut_before: tuple[int, ...]
    taut_after: tuple[int, ...]
    cause: Cause | int  # an int: a value no Cause has (a newer bag's)
    cable: int
    certified: bool
    reason: str
    became_taut: tuple[int, ...] = ()
    became_slack: tuple[int, ...] = ()

    @classmethod
    def from_msg(cls, m: Any) -> Change:
        """The record of one deserialized ``cdpr_msgs/ConfigurationChange`` (bags recorded before
        ``cables_taut`` / ``cables_slack`` existed: derived from the other fields)."""
        before, after, cause, cable = _ints(m.taut_before), _ints(m.taut_after), _cause(m.cause), int(m.cable)
        if hasattr(m, "cables_taut"):
            taut, slack = _ints(m.cables_taut), _ints(m.cables_slack)
        else:
            taut, slack = changed_cables(before, after, cause, cable)
        return cls(float(m.t_lower), float(m.t_upper), str(m.configuration_before), str(m.configuration_after),
                   before, after, cause, cable, bool(m.certified), str(m.reason), taut, slack)

    def as_dict(self) -> dict[str, Any]:
        """The change as a JSON object (times in s, cables one-based, cable None if unknown)."""
        return {"t_lower": self.t_lower, "t_upper": self.t_upper, "from": self.before, "to": self.after or None,
                "cause": value_name(CAUSE_NAMES, self.cause), "cable": self.cable or None,
                "became_taut": list(self.became_taut), "became_slack": list(self.became_slack),
                "certified": self.certified, "reason": self.reason}


def changed_cables(before: Sequence[int], after: Sequence[int], cause: int, cable: int
                   ) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """The cables that became taut and those that became slack at a change (one-based, increasing;
    ``ConfigurationChange.cables_taut`` / ``cables_slack``): the set differences of the taut cables
    ``before`` and ``after``; when ``after`` is empty (QUASI_STATIC_END, no successor established)
    only the cause's ``cable``, on the side it left; nothing for REACQUIRED (``before`` empty) or
    an unknown cable (simultaneous changes)."""
    if not before or cause == Cause.REACQUIRED:
        return (), ()
    if after:
        return tuple(sorted(set(after) - set(before))), tuple(sorted(set(before) - set(after)))
    if cable <= 0:
        return (), ()
    return ((), (cable,)) if cable in before else ((cable,), ())


def same_value(a: Any, b: Any) -> bool:
    """Whether two field values are the same (arrays elementwise, floats exactly, NaN = NaN)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        x, y = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
        return x.shape == y.shape and bool(np.array_equal(x, y, equal_nan=True))
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return bool(a == b)


def same_change(a: Change, b: Change) -> bool:
    """Whether two changes agree in every compared field (:data:`CHANGE_FIELDS`)."""
    return all(same_value(getattr(a, f), getattr(b, f)) for f in CHANGE_FIELDS)


@dataclasses.dataclass(frozen=True)
class Withdrawn:
    """One ``cdpr_msgs/Withdrawal``: the verdicts on ``sequences`` (CableStates of
    [t_start, t_end] s) and the changes published with them, withdrawn because segment
    ``revealed_by`` does not continue their data."""

    sequences: tuple[int, ...]
    t_start: float
    t_end: float
    statuses: tuple[Status | int, ...]
    changes: tuple[Change, ...]
    revealed_by: int
    reason: str

    @classmethod
    def from_msg(cls, m: Any) -> Withdrawn:
        """The record of one deserialized ``cdpr_msgs/Withdrawal``."""
        return cls(_ints(m.sequences), float(m.t_start), float(m.t_end), tuple(_status(s) for s in _ints(m.statuses)),
                   tuple(Change.from_msg(c) for c in m.changes), int(m.revealed_by), str(m.reason))

    def covers(self, st: State) -> bool:
        """Whether the CableState ``st`` is one this withdrawal withdraws (its sequence, in its
        time range: a restarted stream reuses sequence numbers)."""
        if st.sequence not in self.sequences:
            return False
        return not self.statuses or self.t_start <= st.t_start <= self.t_end

    def withdraws(self, ch: Change) -> bool:
        """Whether the recorded change ``ch`` is one of the withdrawn changes."""
        return any(same_change(ch, c) for c in self.changes)

    def as_dict(self) -> dict[str, Any]:
        """The withdrawal as a JSON object."""
        return {"sequences": list(self.sequences), "t_start": self.t_start, "t_end": self.t_end,
                "statuses": [value_name(STATUS_NAMES, v) for v in self.statuses],
                "changes": [c.as_dict() for c in self.changes], "revealed_by": self.revealed_by,
                "reason": self.reason}


@dataclasses.dataclass(frozen=True)
class Alarm:
    """One ``cdpr_msgs/SlackAlarm`` (times in s; ``t_lower`` / ``t_upper`` / ``certified``: the
    change's enclosure and flag for the per-cable kinds, else ``t``, ``t`` and False)."""

    t: float
    cables: tuple[int, ...]
    kind: int
    severity: int
    message: str
    t_lower: float = math.nan
    t_upper: float = math.nan
    certified: bool = False

    @classmethod
    def from_msg(cls, m: Any) -> Alarm:
        """The record of one deserialized ``cdpr_msgs/SlackAlarm`` (older bags: no enclosure, NaN)."""
        return cls(float(m.t), _ints(m.cables), int(m.kind), int(m.severity), str(m.message),
                   float(getattr(m, "t_lower", math.nan)), float(getattr(m, "t_upper", math.nan)),
                   bool(getattr(m, "certified", False)))

    def as_dict(self) -> dict[str, Any]:
        """The alarm as a JSON object (kind and severity by name; no enclosure recorded: None)."""
        return {"t": self.t, "kind": value_name(ALARM_KINDS, self.kind),
                "severity": value_name(SEVERITIES, self.severity), "cables": list(self.cables),
                "t_lower": self.t_lower if math.isfinite(self.t_lower) else None,
                "t_upper": self.t_upper if math.isfinite(self.t_upper) else None,
                "certified": self.certified, "message": self.message}


@dataclasses.dataclass(frozen=True)
class Winch:
    """One ``cdpr_msgs/WinchState`` (the exact floats of the segment)."""

    sequence: int
    start: float
    duration: float
    time_constant: float
    length: np.ndarray
    velocity: np.ndarray
    commanded: np.ndarray
    bounds: dict[str, Any] = dataclasses.field(default_factory=dict)  # WinchSegment keywords; {} = exact

    @classmethod
    def from_msg(cls, m: Any) -> Winch:
        """The record of one deserialized ``cdpr_msgs/WinchState`` (bags recorded before the
        bound fields existed read as exact segments)."""
        bounds = bounds_from_fields(getattr(m, "length_error", ()), getattr(m, "velocity_error", ()),
                                    getattr(m, "actuator_time_constant_min", 0.0),
                                    getattr(m, "actuator_time_constant_max", 0.0))
        return cls(int(m.sequence), float(m.segment_start), float(m.segment_duration),
                   float(m.actuator_time_constant), _floats(m.length), _floats(m.actuator_velocity),
                   _floats(m.commanded_velocity), bounds)


class MeasurementBounds(NamedTuple):
    """The measurement bounds a stream of WinchStates carried (cdpr_msgs/WinchState's bound
    fields): how many segments had any, the largest length error (m) and velocity error (m/s)
    over all cables, and the widest time-constant range (s; None if every t_a was exact)."""

    bounded: int  # segments with a nonzero bound
    segments: int  # segments read
    length_error: float
    velocity_error: float
    time_constant_range: tuple[float, float] | None

    def describe(self) -> str:
        """One line for a report or a figure title."""
        if not self.bounded:
            return "none (the exact model)"
        rng = self.time_constant_range
        t_a = "exact time constant" if rng is None else f"time constant in [{rng[0]:.6g}, {rng[1]:.6g}] s"
        return (f"{self.bounded} of {self.segments} segments: length error up to {self.length_error:.3g} m, "
                f"velocity error up to {self.velocity_error:.3g} m/s, {t_a}")


def stream_bounds(winch: Iterable[Winch]) -> MeasurementBounds | None:
    """The :class:`MeasurementBounds` of recorded WinchStates (None if there are none)."""
    n = bounded = 0
    le = ve = 0.0
    t_lo, t_hi = math.inf, -math.inf
    for w in winch:
        n += 1
        b = w.bounds
        if not b:
            continue
        bounded += 1
        if "length_error" in b:
            le = max(le, float(np.max(b["length_error"])))
        if "velocity_error" in b:
            ve = max(ve, float(np.max(b["velocity_error"])))
        if "time_constant_range" in b:
            t_lo, t_hi = min(t_lo, b["time_constant_range"][0]), max(t_hi, b["time_constant_range"][1])
    if not n:
        return None
    return MeasurementBounds(bounded, n, le, ve, (t_lo, t_hi) if t_lo <= t_hi else None)


# --------------------------------------------------------------------------- the one mapping


@functools.lru_cache(maxsize=4096)
def _configuration_fields(taut: tuple[int, ...], n: int) -> tuple[tuple[int, ...], str]:
    """The one-based taut cables and the label of a zero-based configuration (cached)."""
    return tuple(int(i) + 1 for i in sorted(taut)), configuration_label(taut, n)


_NO_FLOATS = np.zeros(0)
_NO_FLOATS.setflags(write=False)


def state_of_report(rep: SegmentReport, n: int) -> State:
    """The CableState fields of a segment report, the one mapping of the report to the message:
    the certifier node writes its messages from it (``nodes.cdr.CableStateBuilder``) and
    ``--recertify`` compares with it.  Cables one-based, times in s, tensions in N, margins in m;
    the pose fields (display and box summary) are the node's."""
    v = rep.verdict
    tl = th = ml = mh = _NO_FLOATS
    if v is not None and v.tensions is not None:
        tl, th = _floats(v.tensions.lo), _floats(v.tensions.hi)
    if v is not None and v.margins is not None:
        ml, mh = _floats(v.margins.lo), _floats(v.margins.hi)
    taut, label = _configuration_fields(tuple(rep.taut), n) if rep.taut else ((), "")
    bounds = bounds_time_range(rep) or (0.0, 0.0)
    near_taut = v is not None and rep.status == Status.NEAR_TAUT
    near = tuple(int(i) + 1 for i in sorted(v.near_taut)) if near_taut and v is not None else ()
    tol = float(rep.near_taut_tolerance) if near_taut else 0.0
    return _state(int(rep.sequence), float(rep.t_start), float(rep.t_end), _status(rep.status), rep.reason, taut,
                  label, tl, th, ml, mh, int(rep.subdivisions), *bounds, near, tol)


_STATE_NAMES = tuple(f.name for f in dataclasses.fields(State))


def _state(*values: Any) -> State:
    """``State(*values)`` (every field, in order) with the instance dict written directly: the
    generated frozen ``__init__`` sets each of the 17 fields through ``object.__setattr__``
    (about 3 us per CableState); frozen afterwards as usual."""
    st = object.__new__(State)
    st.__dict__.update(zip(_STATE_NAMES, values))
    return st


def change_of_event(ev: ConfigurationChange, n: int) -> Change:
    """The ConfigurationChange fields of a tracker event, the one mapping of the event to the
    message (``nodes.messages.change_msg`` writes its messages from it)."""

    def lab(x: tuple[int, ...] | None) -> str:
        return configuration_label(x, n) if x else ""

    def one(x: tuple[int, ...] | None) -> tuple[int, ...]:
        return tuple(int(i) + 1 for i in sorted(x)) if x else ()

    before, after, cause = one(ev.before), one(ev.after), _cause(ev.cause)
    cable = int(ev.cable) + 1 if ev.cable >= 0 else 0
    return Change(float(ev.t_lower), float(ev.t_upper), lab(ev.before), lab(ev.after), before, after, cause, cable,
                  bool(ev.certified), ev.reason, *changed_cables(before, after, cause, cable))


def gap_state(sequence: int, t_start: float, t_end: float, reason: str = "") -> State:
    """A CableState with status GAP: nothing certified for segment ``sequence`` in
    [t_start, t_end] s (the node's ``nodes.messages.gap_state_msg`` orders the interval)."""
    return State(sequence, t_start, t_end, Status.GAP, reason, (), "", _NO_FLOATS, _NO_FLOATS, _NO_FLOATS,
                 _NO_FLOATS, 0)


def withdrawn_of(w: WithdrawnVerdict, n: int) -> Withdrawn:
    """The Withdrawal of a withdrawn verdict (:class:`cdpr_monitor.stream.WithdrawnVerdict`): its
    report's time range, status and changes (:func:`change_of_event`), or only the sequence if the
    report is not known; the fields ``nodes.messages.withdrawal_msg`` writes."""
    rep = w.report
    if rep is None:
        return Withdrawn((w.sequence,), 0.0, 0.0, (), (), w.revealed_by, w.reason)
    return Withdrawn((w.sequence,), float(rep.t_start), float(rep.t_end), (_status(rep.status),),
                     tuple(change_of_event(ev, n) for ev in rep.events), w.revealed_by, w.reason)


def show_value(v: Any) -> str:
    """A field value for a difference report (floats and arrays to 17 digits, enums as numbers)."""
    if isinstance(v, IntEnum):
        return repr(int(v))
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, np.ndarray):
        return np.array2string(v, precision=17, separator=",", max_line_width=10_000)
    return repr(v)


def event_dict(e: ConfigurationChange) -> dict[str, Any]:
    """A configuration change as the JSON object of ``track --json`` (cables one-based)."""
    before = tuple(int(i) + 1 for i in sorted(e.before))
    after = tuple(int(i) + 1 for i in sorted(e.after))
    taut, slack = changed_cables(before, after, int(e.cause), e.cable + 1 if e.cable >= 0 else 0)
    return {
        "t_lower": e.t_lower,
        "t_upper": e.t_upper,
        "from": configuration_label(e.before),
        "to": configuration_label(e.after) if e.after else None,
        "cause": e.cause.name,
        "cable": e.cable + 1 if e.cable >= 0 else None,
        "became_taut": list(taut),
        "became_slack": list(slack),
        "certified": e.certified,
        "reason": e.reason,
    }


def declared_dict(d: DeclaredStart | None) -> dict[str, Any] | None:
    """The check of the declared start as the JSON object of ``track --json`` (cables one-based)."""
    if d is None:
        return None
    return {
        "configuration": configuration_label(d.taut),
        "t": d.t,
        "proved": d.proved,
        "refused": d.refused,
        "status": d.status.name,
        "cables": [c + 1 for c in d.cables],
        "bounds": [list(b) for b in d.bounds],
        "reason": d.reason,
    }
