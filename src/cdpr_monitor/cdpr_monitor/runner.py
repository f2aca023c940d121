"""Offline runs: a parameter case simulated by the winch controller and tracked.

No ROS here: this is what ``cdpr-monitor track`` and ``cdpr-monitor bench`` run,
and what the tests compare the node suite with.
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .controller import WinchController
from .kinematics import inverse_kinematics, unknowns_from_pose
from .model import Model
from .settings import TRACKER_INTERNAL
from .tracker import SegmentRun, Tracker, TrackerSettings, initial_tracker
from .trajectory import PlannedTrajectory, trajectory_from_params
from .verdict import ConfigurationChange, DeclaredStart, SegmentReport, Status
from .winch import WinchSegment

if TYPE_CHECKING:
    from .params import Case

__all__ = ["RunResult", "Setup", "build", "run_case", "track_period"]

_FEASIBLE = Status.FEASIBLE


@dataclass
class Setup:
    """Everything a run needs, built once from a :class:`~cdpr_monitor.params.Case`."""

    model: Model
    trajectory: PlannedTrajectory
    controller: WinchController
    tracker: Tracker


def build(case: Case, backend: str = TRACKER_INTERNAL.default("backend")) -> Setup:
    """The model, trajectory, winch controller and tracker of a case, at t = 0; the
    tracker certifies with ``backend`` (:data:`cdpr_monitor.certify.BACKENDS`)."""
    model = Model.from_params(case.robot)
    traj = trajectory_from_params(case.trajectory, case.robot)
    p, rot = traj.pose(0.0)
    rho0 = inverse_kinematics(model, p, rot) + np.asarray(case.initial_state.extra_length)
    ctl = WinchController(model, case.controller, traj, rho0, case.initial_state.actuator_velocity)
    settings = TrackerSettings.from_params(case.tracker, backend)
    tracker = initial_tracker(
        model, settings, case.initial_state.configuration, unknowns_from_pose(model, p, rot)
    )
    return Setup(model, traj, ctl, tracker)


@dataclass
class RunResult:
    """Outcome of an offline run.  Times in s; latencies in s per segment."""

    events: list[ConfigurationChange] = field(default_factory=list)
    status_counts: Counter[str] = field(default_factory=Counter)
    initial: tuple[int, ...] | None = None  # the declared start if proved at t = 0 (after the run), else None
    final: tuple[int, ...] | None = None
    simulated: float = 0.0
    wall: float = 0.0
    latencies: list[float] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)  # why a segment or event is not certified
    certifications: int = 0  # certify_configuration calls made by the tracker
    reports: list[SegmentReport] = field(default_factory=list)
    segments: list[WinchSegment] = field(default_factory=list)
    declared_start: DeclaredStart | None = None  # the check of the case's initial configuration


def track_period(
    tracker: Tracker, ctl: WinchController, limit: int, keep: bool = False,
    bounds: tuple[float, float, float] | None = None,
) -> SegmentRun:
    """The controller's next segments, at most ``limit`` (>= 1) and not past the end of the
    current outer-loop period, tracked by one :meth:`Tracker.process_run
    <cdpr_monitor.tracker.Tracker.process_run>` (the reports of one ``process`` per segment);
    the controller then continues after the last one processed.  ``bounds`` (length error m,
    velocity error m/s, time-constant spread): the segments taken as measurements
    (:meth:`~cdpr_monitor.winch.WinchSegment.with_bounds`)."""
    first = ctl.next_segment()
    if bounds is not None:
        first = first.with_bounds(*bounds)
    run = tracker.process_run(first, min(limit, ctl.period_left(first.sequence)), ctl.inner_period, keep)
    if run.end_state is not None:
        ctl.resume(first.sequence + run.processed, run.end_state)
    return run


def run_case(
    case: Case,
    duration: float,
    progress: Callable[[float, float], None] | None = None,
    keep: bool = False,
    backend: str = TRACKER_INTERNAL.default("backend"),
    bounds: tuple[float, float, float] | None = None,
    compiled_run: bool = True,
) -> RunResult:
    """Simulate and track ``duration`` seconds of the case.

    ``keep`` stores every segment and report (memory grows with the run); ``backend``
    as in :func:`build`; ``bounds`` = (length error m, velocity error m/s, time-constant
    spread): the segments are tracked as measurements
    (:meth:`~cdpr_monitor.winch.WinchSegment.with_bounds`).  ``compiled_run``: the segments of
    one outer-loop period through :meth:`~cdpr_monitor.tracker.Tracker.process_run` (the same
    reports as one :meth:`~cdpr_monitor.tracker.Tracker.process` per segment, which False
    makes; with ``bounds`` the same bounds on each); the latency of each segment of such a run
    is its share of the run's time.
    """
    setup = build(case, backend)
    res = RunResult(initial=setup.tracker.taut)
    t_wall0 = time.perf_counter()
    last_progress = t_wall0
    process = setup.tracker.process
    clock = time.perf_counter
    latencies = res.latencies
    counts: dict[int, int] = {}
    ctl = setup.controller
    tracker = setup.tracker
    total = round(duration / ctl.inner_period)
    period = ctl.inner_period
    done = 0
    while done < total:
        if compiled_run:
            t0 = clock()
            run = track_period(tracker, ctl, total - done, keep, bounds)
            t1 = clock()
            processed, reports, segs = run.processed, run.reports, run.segments
        else:
            seg = ctl.next_segment()
            if bounds is not None:
                seg = seg.with_bounds(*bounds)
            t0 = clock()
            reports = [process(seg)]
            t1 = clock()
            processed, segs = 1, [seg]
        share = (t1 - t0) / processed  # the segments of one compiled run share its time
        latencies.extend([share] * processed)
        done += processed
        if processed > len(reports):  # the compiled run's FEASIBLE segments, without reports
            counts[_FEASIBLE] = counts.get(_FEASIBLE, 0) + processed - len(reports)
        for rep in reports:
            counts[rep.status] = counts.get(rep.status, 0) + 1
            if rep.events:
                res.events.extend(rep.events)
            if rep.reason:
                res.notes.append(
                    f"segment {rep.sequence} [{rep.t_start:.6f}, {rep.t_end:.6f}] s "
                    f"{Status(rep.status).name}: {rep.reason}"
                )
        last = ctl.next_sequence - 1
        start = last * period
        res.simulated = start + ((last + 1) * period - start)  # its end, as WinchSegment.end
        if keep:
            res.reports.extend(reports)
            res.segments.extend(segs)
        if progress is not None and t1 - last_progress > 0.5:
            progress(res.simulated, t1 - t_wall0)
            last_progress = t1
    res.wall = time.perf_counter() - t_wall0
    for status, count in counts.items():
        res.status_counts[Status(status).name] += count
    res.final = setup.tracker.taut
    res.declared_start = setup.tracker.declared_start
    if res.declared_start is not None and not res.declared_start.proved:
        res.initial = None  # refused, or followed without a certificate
    res.certifications = setup.tracker.data.certifications
    return res
