"""Forecast: the certified cable configuration of a planned motion, before it runs.

:func:`check_trajectory` simulates the winch controller (:class:`~cdpr_monitor.controller.
WinchController`, which only needs the plan's ``pose(t)``) along a desired trajectory and
certifies every inner-loop segment with the :class:`~cdpr_monitor.tracker.Tracker`, as
``cdpr-monitor track`` does for a case (:func:`cdpr_monitor.runner.run_case`), from one of two
starts:

* :class:`AtRest`: the robot at rest at the plan's first pose ``pose(0)``: cable lengths from
  inverse kinematics (plus an optional slack per cable), actuator velocities 0; a declared
  configuration is proved or refused at t = 0 by the tracker (issue 19:
  :attr:`~cdpr_monitor.tracker.Tracker.declared_start`), none is acquired there
  (:meth:`~cdpr_monitor.tracker.Tracker.acquire`);
* :class:`LiveState`: the state a running robot is in when the plan starts (cable lengths,
  actuator velocities, the configuration the certifier certified last and its pose), declared
  to the tracker in the same way.

The :class:`Forecast` holds only what the certificates say: each configuration change with its
certified event-time enclosure (``certified`` False where it is not: the change's reason says
why), the cables that became taut and slack, the stretches with fewer than 6 taut cables, a
QUASI_STATIC_END if one is certified, the smallest certified tension lower bound and slack
margin lower bound per cable (over the certified verdicts, outward-rounded enclosures), and one
overall :class:`Outcome` naming the first segment that is not certified and why.

Times are plan time (s): 0 is the start of the plan (the controller's first segment), unless the
forecast continues a running controller (:attr:`LiveState.sequence`: then its simulated time,
:attr:`Forecast.start_time` the plan's start, the segments the controller's next ones bit for
bit: :func:`winch_controller`); cables are zero-based here (the CLI and the action print them
one-based).  No ROS here: the ROS 2 action
(:mod:`cdpr_monitor.nodes.trajectory_checker`) and ``cdpr-monitor check`` call this.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from dataclasses import dataclass
from enum import IntEnum
from typing import Any

import numpy as np

from .controller import WinchController
from .kinematics import inverse_kinematics, unknowns_from_pose
from .model import Model
from .runner import track_period
from .tracker import Tracker, TrackerSettings, initial_tracker, segment_time_range
from .trajectory import Trajectory
from .verdict import Cause, ConfigurationChange, DeclaredStart, Status, Verdict
from .winch import WinchSegment

__all__ = [
    "AtRest",
    "CableExtremes",
    "Change",
    "Forecast",
    "ForecastError",
    "LiveState",
    "Outcome",
    "OverallVerdict",
    "ShortStretch",
    "check_trajectory",
    "forecast_dict",
    "load_plan",
    "plan_duration",
    "winch_controller",
]

FULL_SET = 6  # a configuration with fewer taut cables is a "short" one (section II-E)


class ForecastError(ValueError):
    """A plan or a start state that cannot be checked (the message names the field)."""


@dataclass(frozen=True)
class AtRest:
    """Start at rest at the plan's first pose ``pose(0)``.

    ``configuration``: zero-based cables declared taut there (proved or refused at t = 0 by
    the tracker), or None to acquire it; ``extra_length`` (m,), m: added to each cable's
    inverse-kinematics length (slack cables), None for none."""

    configuration: tuple[int, ...] | None = None
    extra_length: np.ndarray | None = None


@dataclass(frozen=True)
class LiveState:
    """Start from a running robot's state at the plan's start.

    ``lengths`` (m,), m and ``velocities`` (m,), m/s: the cable lengths and actuator velocities
    at that instant (e.g. the end state of the last certified winch segment);
    ``configuration``: the zero-based taut cables certified there (declared to the tracker:
    proved or refused at t = 0); ``position`` (3,), m, world frame, and ``rotation`` (3, 3),
    platform to world: the certified pose (the mid pose of the last certified box), only the
    start of the pose search (None: the plan's first pose).

    ``sequence`` (None: a fresh controller in plan time): the forecast **continues a running
    controller** (winch_sim's) whose next segment is number ``sequence``: its segments are
    numbered, timed and commanded on that controller's simulated clock (segment k from
    ``k * inner_period`` s, an outer-loop update at each multiple of ``inner_per_outer``, the
    plan's pose at ``t - plan_start``: :meth:`cdpr_monitor.plan.Plan.pose`), from the command
    ``commanded`` (m,), m/s, in force there; every time of the :class:`Forecast` is then that
    simulated time.  With the end state of the controller's segment ``sequence - 1``
    (:meth:`after`), the forecast's winch segments are the controller's next ones bit for bit
    (``test/test_forecast_continuation.py``).  ``plan_start`` (s, simulated time): the plan's
    start as the controller's plan sequence holds it (the same float)."""

    lengths: np.ndarray
    velocities: np.ndarray
    configuration: tuple[int, ...]
    position: np.ndarray | None = None
    rotation: np.ndarray | None = None
    sequence: int | None = None
    commanded: np.ndarray | None = None
    plan_start: float = 0.0

    @classmethod
    def after(cls, segment: WinchSegment, configuration: tuple[int, ...], plan_start: float,
              position: np.ndarray | None = None, rotation: np.ndarray | None = None) -> LiveState:
        """The state of a running controller at the end of its (exact) ``segment``: lengths and
        velocities there (:meth:`~cdpr_monitor.winch.WinchSegment.length_at` and ``velocity_at``
        of its duration, the floats the controller computes), its command kept, the next segment
        ``segment.sequence + 1``; ``configuration`` (zero-based) and the pose as above."""
        d = segment.duration
        return cls(segment.length_at(d), segment.velocity_at(d), tuple(configuration), position, rotation,
                   int(segment.sequence) + 1, np.array(segment.commanded, dtype=np.float64), float(plan_start))


@dataclass(frozen=True)
class Change:
    """One configuration change of the plan: the tracker's event (``event``: times in s, plan
    time; ``t_lower``/``t_upper`` its certified enclosure when ``event.certified``) and the
    zero-based cables that became taut and slack (``cdpr_msgs/ConfigurationChange``'s
    ``cables_taut`` / ``cables_slack``, :func:`cdpr_monitor.analysis.changed_cables`)."""

    event: ConfigurationChange
    became_taut: tuple[int, ...]
    became_slack: tuple[int, ...]


@dataclass(frozen=True)
class ShortStretch:
    """A stretch of the plan in a configuration of fewer than 6 taut cables (zero-based
    ``configuration``): it starts at a time in ``[start_lower, start_upper]`` and ends in
    ``[end_lower, end_upper]`` (s; the enclosures of the changes that bound it, the plan's end
    when it lasts to there).  ``certified``: both changes certified and every segment in
    between certified; otherwise the stretch is what the tracker followed, not a proof."""

    configuration: tuple[int, ...]
    start_lower: float
    start_upper: float
    end_lower: float
    end_upper: float
    certified: bool


@dataclass(frozen=True)
class CableExtremes:
    """What the certificates say of one cable (zero-based ``cable``) over the plan: the
    smallest lower bound of its tension enclosures while it was certified taut
    (``tension_lower``, N, with the time range ``tension_time`` (s) of that certificate) and
    the smallest lower bound of its slack-margin enclosures while certified slack
    (``margin_lower``, m, ``margin_time``); None where it never was.  Minima over the certified
    verdicts (each segment's last certified part, what ``CableState`` publishes): bounds for the
    whole plan only if the :class:`OverallVerdict` is certified.  A NEAR_TAUT verdict's margin
    lower bound may be negative (within ``near_taut_tolerance``)."""

    cable: int
    tension_lower: float | None
    tension_time: tuple[float, float] | None
    margin_lower: float | None
    margin_time: tuple[float, float] | None


class Outcome(IntEnum):
    """The overall verdict of a forecast (values of ``CheckTrajectory.Result.outcome``)."""

    CERTIFIED = 0  # every segment and every change certified, from a certified start
    NOT_CERTIFIED = 1  # some segment or change not certified: the first is named
    QUASI_STATIC_END = 2  # a certified end of the quasi-static regime (the platform must jump)
    CANCELLED = 3  # stopped before the plan's end (what was checked is reported)


@dataclass(frozen=True)
class OverallVerdict:
    """``outcome``; for NOT_CERTIFIED the first segment (``sequence``, its plan-time range
    ``t_start``/``t_end`` in s, its ``status``) or change that is not certified, and ``reason``
    (why, in the tracker's words); for QUASI_STATIC_END the change's enclosure in
    ``t_start``/``t_end``; ``uncertified_segments``: how many segments are not certified."""

    outcome: Outcome
    sequence: int | None
    t_start: float
    t_end: float
    status: Status
    reason: str
    uncertified_segments: int


@dataclass(frozen=True)
class Forecast:
    """The certified configuration history of a plan (times in s, plan time; zero-based cables).

    ``duration``: the plan time asked for; ``checked``: the plan time certified or tried (less
    when cancelled); ``initial``: the configuration certified at t = 0 (None: not certified
    there); ``declared_start``: the tracker's check of the declared configuration (None when
    none was declared); ``changes``; ``short_stretches``; ``quasi_static_end``: the first
    certified QUASI_STATIC_END change or None; ``cables``: one :class:`CableExtremes` per cable;
    ``final``: the configuration at the end (None: lost); ``status_counts``: segments per
    status name; ``verdict``; ``segments``: segments checked; ``start_time``: the plan's start on
    the forecast's clock (s): 0, plan time, unless the forecast continues a running controller
    (:attr:`LiveState.sequence`): then every time here (``checked`` too) is that controller's
    simulated time and the plan starts at ``start_time``, its first segment's start."""

    duration: float
    checked: float
    initial: tuple[int, ...] | None
    declared_start: DeclaredStart | None
    changes: tuple[Change, ...]
    short_stretches: tuple[ShortStretch, ...]
    quasi_static_end: Change | None
    cables: tuple[CableExtremes, ...]
    final: tuple[int, ...] | None
    status_counts: tuple[tuple[str, int], ...]
    verdict: OverallVerdict
    segments: int
    start_time: float = 0.0


def load_plan(path: str | Any, n_cables: int, robot: Any = None) -> tuple[Trajectory, Any]:
    """The desired trajectory of a trajectory file (any kind: docs/trajectories.md) and its
    ``initial_state`` (:class:`~cdpr_monitor.params.InitialState`);
    :class:`~cdpr_monitor.params.ParamsError` (a ``ValueError``) naming the file and key.  With
    ``robot`` (:class:`~cdpr_monitor.params.RobotParams`) its poses are checked against the
    robot's cable length range."""
    from .params import ParamsError, load_trajectory
    from .trajectory import trajectory_from_params

    traj, state = load_trajectory(path, n_cables, robot)
    try:
        return trajectory_from_params(traj), state
    except ValueError as err:
        raise ParamsError(f"{path}: trajectory: {err}") from None


def plan_duration(trajectory: Trajectory) -> float:
    """The plan's ``duration`` attribute (s, > 0); :class:`ForecastError` without one."""
    d = getattr(trajectory, "duration", None)
    if not isinstance(d, int | float) or not math.isfinite(d) or d <= 0.0:
        raise ForecastError(f"trajectory {type(trajectory).__name__}: no positive duration ({d!r}); give duration=")
    return float(d)


def _vector(value: Any, n: int, what: str) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise ForecastError(f"{what}: expected {n} finite values, got {np.shape(value)}")
    return arr


def _configuration(taut: Any, n_cables: int, what: str) -> tuple[int, ...]:
    cables = tuple(sorted(int(c) for c in taut))
    if not cables or len(set(cables)) != len(cables) or not all(0 <= c < n_cables for c in cables):
        raise ForecastError(f"{what}: expected distinct cables 0..{n_cables - 1}, got {list(taut)}")
    return cables


def _start_state(model: Model, trajectory: Trajectory, start: AtRest | LiveState
                 ) -> tuple[np.ndarray, np.ndarray, tuple[int, ...] | None, np.ndarray]:
    """Initial lengths (m), velocities (m/s), the declared configuration and the pose
    unknowns of the search's start, of a start."""
    m = model.n_cables
    p, rot = trajectory.pose(0.0)
    if isinstance(start, AtRest):
        lengths = inverse_kinematics(model, p, rot)
        if start.extra_length is not None:
            lengths = lengths + _vector(start.extra_length, m, "extra_length")
        velocities = np.zeros(m)
        taut = None if start.configuration is None else _configuration(start.configuration, m, "configuration")
    else:
        lengths = _vector(start.lengths, m, "live state lengths")
        velocities = _vector(start.velocities, m, "live state velocities")
        taut = _configuration(start.configuration, m, "live state configuration")
        if start.position is not None:
            p = _vector(start.position, 3, "live state position")
        if start.rotation is not None:
            rot = np.asarray(start.rotation, dtype=np.float64)
            if rot.shape != (3, 3) or not np.all(np.isfinite(rot)):
                raise ForecastError(f"live state rotation: expected a finite 3x3 matrix, got {rot.shape}")
        if start.sequence is not None:
            if int(start.sequence) != start.sequence or start.sequence < 0:
                raise ForecastError(f"live state sequence: expected an integer >= 0, got {start.sequence!r}")
            if start.commanded is not None:
                _vector(start.commanded, m, "live state commanded velocities")
            if not math.isfinite(start.plan_start):
                raise ForecastError(f"live state plan_start: expected a finite time, got {start.plan_start!r}")
    try:
        model.check_lengths(lengths, "start lengths")
    except ValueError as err:
        raise ForecastError(str(err)) from None
    return lengths, velocities, taut, np.asarray(unknowns_from_pose(model, p, rot), dtype=np.float64)


def _start(model: Model, trajectory: Trajectory, start: AtRest | LiveState,
           settings: TrackerSettings) -> tuple[np.ndarray, np.ndarray, Tracker]:
    """Initial lengths (m), velocities (m/s) and the tracker of a start."""
    lengths, velocities, taut, x0 = _start_state(model, trajectory, start)
    if taut is None:
        tracker = Tracker(model=model, settings=settings, taut=None, guess=x0)
    else:
        tracker = initial_tracker(model, settings, taut, x0)
    return lengths, velocities, tracker


def _controller(model: Model, controller: Any, trajectory: Trajectory, start: AtRest | LiveState,
                lengths: np.ndarray, velocities: np.ndarray) -> WinchController:
    try:
        if isinstance(start, LiveState) and start.sequence is not None:
            from .plan import Plan

            # the running controller's clock: the plan evaluated at t - plan_start as its plan sequence does
            plan = Plan(float(start.plan_start), trajectory)  # type: ignore[arg-type]
            return WinchController(model, controller, plan, lengths, velocities, first_segment=int(start.sequence),
                                   commanded=start.commanded)
        return WinchController(model, controller, trajectory, lengths, velocities)
    except ValueError as err:
        raise ForecastError(str(err)) from None


def winch_controller(model: Model, controller: Any, trajectory: Trajectory,
                     start: AtRest | LiveState) -> WinchController:
    """The winch controller a forecast of ``trajectory`` from ``start`` simulates (its
    :meth:`~cdpr_monitor.controller.WinchController.next_segment` gives the forecast's
    segments in order); :class:`ForecastError` for a bad start."""
    lengths, velocities, _, _ = _start_state(model, trajectory, start)
    return _controller(model, controller, trajectory, start, lengths, velocities)


def _changed(e: ConfigurationChange) -> Change:
    from .analysis import changed_cables

    before = tuple(c + 1 for c in e.before)
    after = tuple(c + 1 for c in e.after)
    taut, slack = changed_cables(before, after, int(e.cause), e.cable + 1 if e.cable >= 0 else 0)
    return Change(e, tuple(c - 1 for c in taut), tuple(c - 1 for c in slack))


def _cancelled(cancel: Callable[[], bool] | threading.Event | None) -> Callable[[], bool]:
    if cancel is None:
        return lambda: False
    if isinstance(cancel, threading.Event):
        return cancel.is_set
    return cancel


def check_trajectory(
    model: Model,
    controller: Any,
    settings: TrackerSettings,
    trajectory: Trajectory,
    start: AtRest | LiveState,
    duration: float | None = None,
    *,
    progress: Callable[[float], None] | None = None,
    progress_period: float = 0.1,
    cancel: Callable[[], bool] | threading.Event | None = None,
) -> Forecast:
    """Forecast the plan ``trajectory`` (``pose(t)``, t in s from its start) for ``duration`` s
    (default: its ``duration`` attribute) from ``start``, with the winch controller of
    ``controller`` (a :class:`~cdpr_monitor.params.ControllerParams`) and the tracker
    ``settings``.

    ``progress(t)`` is called with the plan time checked so far (s) every ``progress_period`` s
    of plan time and at the end; ``cancel`` (a callable returning True, or a
    :class:`threading.Event`) is polled before each segment: the forecast then stops and
    reports what was checked (outcome CANCELLED).  Safe to call from a worker thread (it
    shares nothing with other calls).  :class:`ForecastError` for a bad start or duration.
    """
    total = plan_duration(trajectory) if duration is None else float(duration)
    if not math.isfinite(total) or total <= 0.0:
        raise ForecastError(f"duration: expected a positive number of seconds, got {duration!r}")
    lengths, velocities, tracker = _start(model, trajectory, start, settings)
    ctl = _controller(model, controller, trajectory, start, lengths, velocities)
    first = int(start.sequence) if isinstance(start, LiveState) and start.sequence is not None else 0
    t0 = ctl.segment_start(first)  # the plan's start on the forecast's clock (0: plan time)
    run = _track(tracker, ctl, max(1, round(total / ctl.inner_period)), t0, _cancelled(cancel), progress,
                 progress_period)
    checked = run.checked
    changes = tuple(_changed(e) for e in run.events)
    declared = tracker.declared_start
    initial = _initial(declared, changes, t0)
    return Forecast(
        duration=total,
        checked=checked,
        initial=initial,
        declared_start=declared,
        changes=changes,
        short_stretches=_short_stretches(initial, declared, changes, run.uncertified_at, checked, t0),
        quasi_static_end=next((c for c in changes if c.event.cause == Cause.QUASI_STATIC_END and c.event.certified),
                              None),
        cables=_extremes(model.n_cables, run.kept),
        final=tracker.taut,
        status_counts=tuple(sorted((Status(k).name, v) for k, v in run.counts.items())),
        verdict=_overall(run.cancelled, run.first_bad, run.bad, changes, declared, checked, first, t0),
        segments=run.segments,
        start_time=t0,
    )


@dataclass(frozen=True)
class _Tracked:
    """What :func:`_track` gathered along the forecast: the configuration changes in order, the
    segments per status, the certified verdicts' lower bounds (:class:`_Kept`), the first report
    not certified (FEASIBLE or NEAR_TAUT) and how many were not, the starts (s) of those
    segments, whether it was cancelled, the time checked up to (s) and the segments tracked."""

    events: list[ConfigurationChange]
    counts: dict[int, int]
    kept: _Kept
    first_bad: Any
    bad: int
    uncertified_at: list[float]
    cancelled: bool
    checked: float
    segments: int


def _track(tracker: Tracker, ctl: WinchController, n: int, t0: float, is_cancelled: Callable[[], bool],
           progress: Callable[[float], None] | None, progress_period: float) -> _Tracked:
    """Track ``n`` segments of the controller from the plan start ``t0`` (s), one compiled run
    per outer-loop period (:func:`cdpr_monitor.runner.track_period`: the reports of one
    ``process`` per segment), polling ``is_cancelled`` before each period and calling ``progress`` every
    ``progress_period`` s and at the end."""
    events: list[ConfigurationChange] = []
    counts: dict[int, int] = {}
    # per segment with a certified verdict: its configuration, the lower bounds of its tension and
    # margin enclosures and its time range (plain lists of shared tuples, arrays and floats: keeping
    # the reports alive would make every garbage collection walk them)
    kept = _Kept([], [], [], [], [], [])
    first_bad: Any = None
    bad = 0
    # segments (sequence, status) in which the configuration held is not certified (for stretches)
    uncertified_at: list[float] = []
    cancelled = False
    checked = t0
    next_progress = t0 + progress_period
    segments = 0
    while segments < n:
        if is_cancelled():
            cancelled = True
            break
        run = track_period(tracker, ctl, n - segments, keep=True)
        for rep, seg in zip(run.reports, run.segments, strict=True):
            segments += 1
            status = rep.status
            counts[status] = counts.get(status, 0) + 1
            if rep.events:
                events.extend(rep.events)
            if rep.verdict is not None:
                kept.add(rep.verdict, rep.t_start)
            if status != Status.FEASIBLE and status != Status.NEAR_TAUT:
                bad += 1
                uncertified_at.append(seg.start)
                if first_bad is None:
                    first_bad = rep
            checked = seg.end
            if progress is not None and checked >= next_progress:
                progress(checked)
                next_progress = checked + progress_period
    if progress is not None:
        progress(checked)
    return _Tracked(events, counts, kept, first_bad, bad, uncertified_at, cancelled, checked, segments)


def _initial(declared: DeclaredStart | None, changes: tuple[Change, ...], t0: float = 0.0) -> tuple[int, ...] | None:
    """The configuration certified at the plan's start ``t0`` (s): a proved declared start, or a
    certified acquisition at the first segment's start."""
    if declared is not None and declared.proved:
        return declared.taut
    if changes:
        e = changes[0].event
        if e.cause == Cause.REACQUIRED and e.certified and e.t_upper <= t0 and e.after:
            return e.after
    return None


def _short_stretches(initial: tuple[int, ...] | None, declared: DeclaredStart | None, changes: tuple[Change, ...],
                     uncertified_at: list[float], end: float, t0: float = 0.0) -> tuple[ShortStretch, ...]:
    """The stretches in configurations of fewer than 6 cables, bounded by the changes (the plan
    starts at ``t0``, s)."""
    out: list[ShortStretch] = []
    current = initial if initial is not None else (declared.taut if declared is not None and not declared.refused
                                                  else None)
    since = (t0, t0)
    since_certified = initial is not None

    def close(until: tuple[float, float], until_certified: bool) -> None:
        if current is not None and len(current) < FULL_SET:
            holes = any(since[0] <= t < until[1] for t in uncertified_at)
            out.append(ShortStretch(current, since[0], since[1], until[0], until[1],
                                    since_certified and until_certified and not holes))

    for c in changes:
        e = c.event
        close((e.t_lower, e.t_upper), e.certified)
        current = e.after or None
        since = (e.t_lower, e.t_upper)
        since_certified = e.certified
    close((end, end), True)
    return tuple(out)


@dataclass(frozen=True)
class _Kept:
    """What the per-cable minima need of each certified verdict, in segment order."""

    taut: list[tuple[int, ...]]
    tension: list[np.ndarray]
    margin: list[np.ndarray]
    t_start: list[float]
    s_lo: list[float]
    s_hi: list[float]

    def add(self, v: Verdict, t_start: float) -> None:
        """Keep the certified verdict ``v`` of the segment starting at ``t_start`` (s)."""
        tensions, margins = v.tensions, v.margins
        assert tensions is not None and margins is not None  # a report's verdict is certified
        self.taut.append(v.taut)
        self.tension.append(tensions.lo)
        self.margin.append(margins.lo)
        self.t_start.append(t_start)
        self.s_lo.append(v.s_lo)
        self.s_hi.append(v.s_hi)

    def time_range(self, k: int) -> tuple[float, float]:
        return segment_time_range(self.t_start[k], self.s_lo[k], self.s_hi[k])


def _extremes(n_cables: int, kept: _Kept) -> tuple[CableExtremes, ...]:
    """The per-cable minima of the certified lower bounds (see :class:`CableExtremes`): one
    stack of the verdicts' lower bounds, the taut cables masked by configuration."""
    n = len(kept.taut)
    if not n:
        return tuple(CableExtremes(c, None, None, None, None) for c in range(n_cables))
    inf = math.inf
    configs: dict[tuple[int, ...], int] = {}
    which = np.fromiter((configs.setdefault(t, len(configs)) for t in kept.taut), dtype=np.intp, count=n)
    masks = np.zeros((len(configs), n_cables), dtype=bool)
    for taut, k in configs.items():
        masks[k, list(taut)] = True
    taut_mask = masks[which]
    tension = np.where(taut_mask, np.stack(kept.tension), inf)
    margin = np.where(taut_mask, inf, np.stack(kept.margin))
    out = []
    kt = np.argmin(tension, axis=0)
    km = np.argmin(margin, axis=0)
    for c in range(n_cables):
        t_lo = float(tension[kt[c], c])
        m_lo = float(margin[km[c], c])
        out.append(CableExtremes(
            c,
            t_lo if t_lo < inf else None,
            kept.time_range(int(kt[c])) if t_lo < inf else None,
            m_lo if m_lo < inf else None,
            kept.time_range(int(km[c])) if m_lo < inf else None,
        ))
    return tuple(out)


def _overall(cancelled: bool, first_bad: Any, bad: int, changes: tuple[Change, ...],
             declared: DeclaredStart | None, checked: float, first: int = 0, t0: float = 0.0) -> OverallVerdict:
    """One verdict: QUASI_STATIC_END if one is certified before anything uncertified; else the
    first segment or change not certified; else CANCELLED or CERTIFIED."""
    first_change = next((c.event for c in changes if not c.event.certified), None)
    qse = next((c.event for c in changes if c.event.cause == Cause.QUASI_STATIC_END and c.event.certified), None)
    bad_t = first_bad.t_start if first_bad is not None else math.inf
    change_t = first_change.t_lower if first_change is not None else math.inf
    if qse is not None and qse.t_lower <= min(bad_t, change_t):
        return OverallVerdict(Outcome.QUASI_STATIC_END, None, qse.t_lower, qse.t_upper, Status.UNCERTAIN,
                              f"certified end of the quasi-static regime: {qse.reason}", bad)
    if first_bad is not None and bad_t <= change_t:
        return OverallVerdict(Outcome.NOT_CERTIFIED, int(first_bad.sequence), float(first_bad.t_start),
                              float(first_bad.t_end), Status(first_bad.status), first_bad.reason, bad)
    if first_change is not None:
        return OverallVerdict(Outcome.NOT_CERTIFIED, None, first_change.t_lower, first_change.t_upper,
                              Status.UNCERTAIN, f"change not certified: {first_change.reason}", bad)
    if declared is not None and not declared.proved and not declared.refused:
        return OverallVerdict(Outcome.NOT_CERTIFIED, first, t0, t0, declared.status, declared.reason, bad)
    if cancelled:
        return OverallVerdict(Outcome.CANCELLED, None, checked, checked, Status.UNCERTAIN,
                              f"cancelled after {checked - t0:.6g} s of the plan", bad)
    return OverallVerdict(Outcome.CERTIFIED, None, t0, checked, Status.FEASIBLE, "", 0)


def _enclosure_pair(r: tuple[float, float] | None) -> list[float] | None:
    return None if r is None else [r[0], r[1]]


def forecast_dict(f: Forecast) -> dict[str, Any]:
    """The forecast as the JSON object of ``cdpr-monitor check --json`` (cables one-based; the
    changes as ``track --json`` writes them, :func:`cdpr_monitor.records.event_dict`)."""
    from .params import configuration_label
    from .records import declared_dict, event_dict

    def label(c: tuple[int, ...] | None) -> str | None:
        return configuration_label(c) if c else None

    v = f.verdict
    return {
        "outcome": v.outcome.name,
        "certified": v.outcome == Outcome.CERTIFIED,
        "verdict": {
            "outcome": v.outcome.name,
            "sequence": v.sequence,
            "t_start": v.t_start,
            "t_end": v.t_end,
            "status": v.status.name,
            "reason": v.reason,
            "uncertified_segments": v.uncertified_segments,
        },
        "duration": f.duration,
        "checked": f.checked,
        "segments": f.segments,
        "initial_configuration": label(f.initial),
        "declared_start": declared_dict(f.declared_start),
        "final_configuration": label(f.final),
        "changes": [event_dict(c.event) for c in f.changes],
        "short_stretches": [
            {"configuration": label(s.configuration), "start": [s.start_lower, s.start_upper],
             "end": [s.end_lower, s.end_upper], "certified": s.certified}
            for s in f.short_stretches
        ],
        "quasi_static_end": event_dict(f.quasi_static_end.event) if f.quasi_static_end is not None else None,
        "cables": [
            {"cable": e.cable + 1, "tension_lower": e.tension_lower, "tension_time": _enclosure_pair(e.tension_time),
             "margin_lower": e.margin_lower, "margin_time": _enclosure_pair(e.margin_time)}
            for e in f.cables
        ],
        "status_counts": dict(f.status_counts),
    }
