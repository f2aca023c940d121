"""Imposed slack: which cables, slackened by which offsets, keep ONE configuration certified.

The paper's open question (section IV): "imposing voluntarily cables to be slack to end up in a
well defined cable configuration".  With slack offsets (:attr:`ControllerParams.slack_offsets
<cdpr_monitor.params.ControllerParams>`) the outer loop commands the chosen cables at their
inverse-kinematics length plus an offset; the other cables follow the inverse kinematics.  The
planner searches a stated set of choices and keeps those that the certifier proves:

1. **Candidates.**  Every 6-cable configuration C of the robot; its complement (the m - 6
   other cables) is slackened, every one of them by the same offset d from a grid (m).
2. **Float pre-screen (uncertified, heuristic).**  At evenly spaced times of the trajectory
   the float statics of C at the *desired* pose (:func:`cdpr_monitor.statics.wrench_matrix`,
   ``gravity_wrench``, a 6 x 6 solve): C passes if every tension is >= 0 at every sample.  It
   only orders the candidates (largest smallest tension first) and prunes those that fail;
   nothing it says is a certificate.
3. **Certification.**  For each passing C and each d: the robot starts at rest at the
   trajectory's first pose in C, the complement cables ``d`` longer than their
   inverse-kinematics lengths, the winch controller commands them at IK + d all along, and the
   existing tracker (:class:`~cdpr_monitor.tracker.Tracker`, the certification path of
   :func:`cdpr_monitor.runner.run_case`) certifies every winch segment.  A candidate is
   *certified* only if the declared start is proved FEASIBLE and every segment of the
   trajectory is FEASIBLE in C with no configuration change; its certified per-cable bounds
   are the minimum over all segments of the enclosures' lower bounds (tensions of the dominant
   cables, N; slack margins ``rho_i - |A_i B_i|`` of the slackened ones, m).  The first
   segment that is not stops that candidate (its reason is reported).

"None found" is a statement about the searched set only (the 6-cable configurations passing
the pre-screen, the offsets of the grid), and the plan says which set that was.

Units: m, s, N.  Cable numbers are zero-based here (one-based in :func:`plan_dict` and the
CLI's output).  No ROS.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Iterator, Sequence
from itertools import combinations
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from .controller import WinchController
from .interval import format_time
from .kinematics import inverse_kinematics, unknowns_from_pose
from .model import Model
from .runner import build, track_period
from .settings import TRACKER_INTERNAL
from .statics import gravity_wrench, wrench_matrix
from .tracker import Tracker, TrackerSettings, initial_tracker
from .trajectory import Trajectory
from .verdict import ConfigurationChange, SegmentReport, Status
from .winch import WinchSegment

if TYPE_CHECKING:
    from .params import Case, ControllerParams

__all__ = [
    "DEFAULT_OFFSETS",
    "DEFAULT_SAMPLES",
    "Candidate",
    "ScreenRow",
    "SlackPlan",
    "SlackPlanError",
    "SlackProblem",
    "cables_text",
    "candidate_dict",
    "certify_candidate",
    "plan_dict",
    "plan_slack",
    "plan_text",
    "problem_from_case",
    "screen_configurations",
]

DEFAULT_OFFSETS: tuple[float, ...] = (0.005, 0.02, 0.05)
"""Offset grid (m) searched by default: 5 mm, 2 cm and the paper's 5 cm."""

DEFAULT_SAMPLES = 400
"""Desired poses of the float pre-screen (evenly spaced in time, both ends included)."""


class SlackPlanError(ValueError):
    """A slack-planning request that cannot be searched (e.g. fewer than 6 cables)."""


class SlackProblem(NamedTuple):
    """What the planner needs: the robot, the controller (its file's parameters; the planner
    replaces its slack offsets), the desired trajectory, the tracker settings, the duration
    to certify (s) and a name for the report."""

    model: Model
    controller: ControllerParams
    trajectory: Trajectory
    settings: TrackerSettings
    duration: float
    name: str = ""


class ScreenRow(NamedTuple):
    """Float pre-screen of one 6-cable configuration (UNCERTIFIED: a heuristic that orders and
    prunes the search).  ``min_tension``: smallest float tension (N) of its cables over the
    sampled desired poses (-inf where the statics matrix is singular); ``t_min`` (s): where."""

    configuration: tuple[int, ...]
    min_tension: float
    t_min: float


class Candidate(NamedTuple):
    """One certified attempt: configuration C (zero-based) with ``offsets`` ((cable, m) pairs).

    ``certified``: the start was proved FEASIBLE in C and every segment on [0, duration] was
    FEASIBLE in C with no change.  ``t_certified`` (s): end of the last segment certified so
    (the whole duration when certified); ``segments``: segments certified so.
    ``tension_lower`` / ``tension_upper`` (m,) N: smallest lower / largest upper bound of the
    certified tension enclosures over those segments (0 for slack cables);
    ``margin_lower`` (m,) m: smallest lower bound of the certified slack margins (0 for
    dominant cables); None if no segment was certified.  ``reason``: why not certified ("" if
    it is).  ``wall`` (s): time spent.  ``refuted``: the failure is itself certified (the
    start certified not to hold in C, or a certified change out of C): this choice provably
    does not keep C; otherwise it is only not proved.  ``event``: the first configuration change
    out of C (certified or not) when the candidate stopped at one."""

    configuration: tuple[int, ...]
    offsets: tuple[tuple[int, float], ...]
    certified: bool
    t_certified: float
    segments: int
    tension_lower: np.ndarray | None
    tension_upper: np.ndarray | None
    margin_lower: np.ndarray | None
    reason: str
    wall: float
    refuted: bool = False  # the failure is certified: a certified change out of C, or the start refused
    event: ConfigurationChange | None = None  # the first change out of C, if that is how it stopped


class SlackPlan(NamedTuple):
    """The outcome of :func:`plan_slack`: the searched set (``configurations``: number of
    6-cable configurations of the robot; ``offsets``: the grid, m; ``samples``: pre-screen
    poses), the pre-screen (every configuration, best first), the certified attempts in
    the order made, and the wall time (s)."""

    name: str
    n_cables: int
    duration: float
    configurations: int
    offsets: tuple[float, ...]
    samples: int
    screen: tuple[ScreenRow, ...]
    candidates: tuple[Candidate, ...]
    wall: float
    pruned: bool = True  # configurations failing the pre-screen were not certified

    @property
    def found(self) -> tuple[Candidate, ...]:
        """The certified candidates."""
        return tuple(c for c in self.candidates if c.certified)


def problem_from_case(case: Case, duration: float | None = None,
                      backend: str = TRACKER_INTERNAL.default("backend")) -> SlackProblem:
    """The problem of a case (its robot, controller, trajectory and tracker; the case's
    initial state is not used: the planner starts at rest in each candidate).  The model and
    trajectory are those :func:`cdpr_monitor.runner.build` makes of the case."""
    setup = build(case, backend)
    length = getattr(setup.trajectory, "duration", None) if duration is None else duration
    if length is None:
        raise SlackPlanError(f"case {case.name}: the trajectory states no duration: give one")
    total = float(length)
    return SlackProblem(
        setup.model, case.controller, setup.trajectory,
        TrackerSettings.from_params(case.tracker, backend), total, case.name,
    )


def _duration(problem: SlackProblem) -> float:
    if not (math.isfinite(problem.duration) and problem.duration > 0.0):
        raise SlackPlanError(f"duration must be a positive number of seconds, got {problem.duration}")
    return float(problem.duration)


def screen_configurations(problem: SlackProblem, samples: int = DEFAULT_SAMPLES) -> tuple[ScreenRow, ...]:
    """The float pre-screen of every 6-cable configuration (UNCERTIFIED), best first.

    At ``samples`` desired poses evenly spaced on [0, duration] the float statics
    ``H lambda = w`` of each configuration is solved (6 x 6); the tension of cable j is
    ``lambda_j |A_j B_j|`` (N).  Rows are sorted by decreasing ``min_tension``."""
    model = problem.model
    m = model.n_cables
    if m < 6:
        raise SlackPlanError(f"the robot has {m} cables: a 6-cable configuration needs at least 6")
    if samples < 2:
        raise SlackPlanError(f"samples must be >= 2, got {samples}")
    total = _duration(problem)
    subsets = np.array(list(combinations(range(m), 6)), dtype=np.intp)
    worst = np.full(len(subsets), np.inf)
    t_worst = np.zeros(len(subsets))
    every = np.arange(m)
    for t in np.linspace(0.0, total, samples):
        p, rot = problem.trajectory.pose(float(t))
        x = unknowns_from_pose(model, p, rot)
        h = wrench_matrix(model, x, every)  # (6, m): columns A_j - B_j ; B_j x A_j
        w = gravity_wrench(model, x)
        rho = np.linalg.norm(h[:3], axis=0)
        mats = np.transpose(h[:, subsets], (1, 0, 2))  # (S, 6, 6)
        tension = np.full(len(subsets), -np.inf)
        ok = np.abs(np.linalg.det(mats)) > 0.0
        if ok.any():
            with np.errstate(all="ignore"):
                lam = np.linalg.solve(mats[ok], np.broadcast_to(w, (int(ok.sum()), 6))[..., None])[..., 0]
            values = np.min(lam * rho[subsets[ok]], axis=1)
            tension[ok] = np.where(np.isfinite(values), values, -np.inf)
        lower = tension < worst
        worst[lower] = tension[lower]
        t_worst[lower] = t
    rows = [ScreenRow(tuple(int(i) for i in s), float(v), float(tt)) for s, v, tt in zip(subsets, worst, t_worst)]
    rows.sort(key=lambda r: (-r.min_tension, r.configuration))
    return tuple(rows)


def _start(
    problem: SlackProblem, configuration: tuple[int, ...], offsets: tuple[tuple[int, float], ...]
) -> tuple[WinchController, Any]:
    """The winch controller (commanding IK + offsets) and the tracker of a candidate, at rest
    at the trajectory's first pose, the offset cables that much longer, declared in C (as
    :func:`cdpr_monitor.runner.build` makes them from a case's initial state)."""
    model = problem.model
    m = model.n_cables
    controller = dataclasses.replace(problem.controller, slack_offsets=offsets)
    p, rot = problem.trajectory.pose(0.0)
    extra = np.zeros(m)
    for cable, offset in offsets:
        extra[cable] = offset
    rho0 = inverse_kinematics(model, p, rot) + extra
    ctl = WinchController(model, controller, problem.trajectory, rho0, np.zeros(m))
    tracker = initial_tracker(model, problem.settings, configuration, unknowns_from_pose(model, p, rot))
    return ctl, tracker


def _refusal(rep: SegmentReport, seg: WinchSegment, configuration: tuple[int, ...]) -> tuple[str, bool]:
    """Why ``rep`` does not certify C on the whole segment ('' if it does), and whether that
    is itself certified (a certified change out of C: the choice provably does not hold)."""
    span = f"segment {rep.sequence} [{format_time(seg.start, 6)}, {format_time(seg.end, 6)}] s"
    if rep.events:
        e = rep.events[0]
        return (f"{span}: {'certified' if e.certified else 'uncertified'} configuration change "
                f"{cables_text(e.before or ())} -> {cables_text(e.after or ())} "
                f"({e.cause.name}, cable {e.cable + 1}) in [{format_time(e.t_lower, 9)}, "
                f"{format_time(e.t_upper, 9)}] s", bool(e.certified) and e.before == configuration)
    if rep.status != Status.FEASIBLE:
        return f"{span} {Status(rep.status).name}: {rep.reason or 'not certified FEASIBLE'}", False
    v = rep.verdict
    if rep.taut != configuration or v is None or v.taut != configuration:
        return f"{span}: ends in {cables_text(rep.taut or ())}, not {cables_text(configuration)}", False
    if v.tensions is None or v.margins is None or v.s_lo != 0.0 or v.s_hi != seg.duration:
        return f"{span}: the certificate does not cover the whole segment", False
    return "", False


def certify_candidate(
    problem: SlackProblem,
    configuration: Sequence[int],
    offsets: Sequence[tuple[int, float]],
    keep: list[tuple[WinchSegment, SegmentReport]] | None = None,
) -> Candidate:
    """Certify one choice: configuration C (zero-based, 6 cables) with the slack ``offsets``
    ((zero-based cable, m) pairs) along [0, duration]; stops at the first segment that is not
    FEASIBLE in C without a change.  ``keep``: a list that receives every (segment, report)
    certified in C (for checks against independent solvers)."""
    t0 = time.perf_counter()
    cfg = tuple(sorted(int(i) for i in configuration))
    offs = tuple(sorted((int(c), float(d)) for c, d in offsets))
    m = problem.model.n_cables
    if len(cfg) != 6 or len(set(cfg)) != 6 or not all(0 <= i < m for i in cfg):
        raise SlackPlanError(f"configuration {cfg}: expected 6 distinct cables of 0..{m - 1}")
    if any(c in cfg for c, _ in offs):
        raise SlackPlanError(f"offsets {offs}: a slack offset on a dominant cable of {cables_text(cfg)}")
    total = _duration(problem)
    ctl, tracker = _start(problem, cfg, offs)
    t_lo = np.full(m, np.inf)
    t_hi = np.full(m, -np.inf)
    g_lo = np.full(m, np.inf)
    done = 0
    t_ok = 0.0
    reason = ""
    refuted = False
    event = None
    for seg, rep in _reports(ctl, tracker, total):
        if done == 0:
            ds = tracker.declared_start
            if ds is None or not ds.proved or ds.status != Status.FEASIBLE:
                reason = "the start at rest is not certified FEASIBLE in " + cables_text(cfg) + (
                    f": {ds.reason}" if ds is not None and ds.reason else "")
                refuted = ds is not None and ds.refused
                break
        reason, refuted = _refusal(rep, seg, cfg)
        if reason:
            event = rep.events[0] if rep.events else None
            break
        v = rep.verdict
        assert v is not None and v.tensions is not None and v.margins is not None
        np.minimum(t_lo, v.tensions.lo, out=t_lo)
        np.maximum(t_hi, v.tensions.hi, out=t_hi)
        np.minimum(g_lo, v.margins.lo, out=g_lo)
        done += 1
        t_ok = seg.end
        if keep is not None:
            keep.append((seg, rep))
    if done == 0 and not reason:
        reason = "no segment"
    certified = not reason
    return Candidate(
        cfg, offs, certified, t_ok, done,
        t_lo if done else None, t_hi if done else None, g_lo if done else None,
        reason, time.perf_counter() - t0, refuted, event,
    )


def _reports(ctl: WinchController, tracker: Tracker, duration: float) -> Iterator[tuple[WinchSegment, SegmentReport]]:
    """The controller's segments over [0, duration] (s) and their reports, one compiled run per
    outer-loop period (:func:`cdpr_monitor.runner.track_period`: the reports of one ``process`` per segment; a
    caller that stops early leaves at most the rest of a period certified for nothing)."""
    n = round(duration / ctl.inner_period)
    k = 0
    while k < n:
        run = track_period(tracker, ctl, n - k, keep=True)
        k += run.processed
        yield from zip(run.segments, run.reports, strict=True)


def plan_slack(
    problem: SlackProblem,
    offsets: Sequence[float] = DEFAULT_OFFSETS,
    samples: int = DEFAULT_SAMPLES,
    max_configurations: int | None = None,
    first: bool = False,
    progress: Callable[[Candidate], None] | None = None,
    prune: bool = True,
) -> SlackPlan:
    """Search the configurations passing the float pre-screen (every configuration, in the
    pre-screen's order, with ``prune`` False; at most ``max_configurations``
    of them, best first; None = all) times the offset grid (m, each > 0; every complement
    cable of the configuration gets the same offset), certifying each choice
    (:func:`certify_candidate`); ``first`` stops at the first certified one.  With exactly 6
    cables the only configuration is certified once, without offsets."""
    t0 = time.perf_counter()
    grid = tuple(float(d) for d in offsets)
    if not grid or any(not (math.isfinite(d) and d > 0.0) for d in grid):
        raise SlackPlanError(f"offsets must be positive numbers of metres, got {list(offsets)}")
    screen = screen_configurations(problem, samples)
    m = problem.model.n_cables
    passing = [r for r in screen if r.min_tension >= 0.0 or not prune]
    if max_configurations is not None:
        passing = passing[: max(0, int(max_configurations))]
    tried: list[Candidate] = []
    for row in passing:
        slack = [i for i in range(m) if i not in row.configuration]
        for d in grid if slack else (0.0,):
            cand = certify_candidate(problem, row.configuration, [(i, d) for i in slack])
            tried.append(cand)
            if progress is not None:
                progress(cand)
            if cand.certified and first:
                break
        if first and tried and tried[-1].certified:
            break
    return SlackPlan(
        problem.name, m, _duration(problem), len(screen), grid if m > 6 else (), samples,
        screen, tuple(tried), time.perf_counter() - t0, prune,
    )


# --------------------------------------------------------------------------- reports


def cables_text(cables: Sequence[int]) -> str:
    """One-based cable numbers as the paper writes a configuration (``345678``; with 10 or
    more cables, comma-separated)."""
    nums = [str(i + 1) for i in cables]
    return ("," if any(len(n) > 1 for n in nums) else "").join(nums) or "-"


def _floats(values: np.ndarray | None, cables: Sequence[int]) -> dict[str, float] | None:
    if values is None:
        return None
    return {str(i + 1): float(values[i]) for i in cables}


def candidate_dict(c: Candidate, n_cables: int) -> dict[str, Any]:
    """A candidate as JSON-ready data (one-based cable numbers as keys/values)."""
    slack = [i for i in range(n_cables) if i not in c.configuration]
    return {
        "configuration": [i + 1 for i in c.configuration],
        "slack_offsets_m": {str(i + 1): d for i, d in c.offsets},
        "certified": c.certified,
        "t_certified_s": c.t_certified,
        "segments": c.segments,
        "tension_lower_bound_N": _floats(c.tension_lower, c.configuration),
        "tension_upper_bound_N": _floats(c.tension_upper, c.configuration),
        "slack_margin_lower_bound_m": _floats(c.margin_lower, slack),
        "reason": c.reason,
        "refuted": c.refuted,
        "change": None if c.event is None else {
            "t_lower_s": c.event.t_lower, "t_upper_s": c.event.t_upper,
            "before": [i + 1 for i in c.event.before], "after": [i + 1 for i in c.event.after],
            "cable": c.event.cable + 1 if c.event.cable >= 0 else None,
            "cause": c.event.cause.name, "certified": c.event.certified,
        },
        "wall_s": c.wall,
    }


def plan_dict(plan: SlackPlan) -> dict[str, Any]:
    """The plan as JSON-ready data."""
    return {
        "name": plan.name,
        "n_cables": plan.n_cables,
        "duration_s": plan.duration,
        "searched": {
            "configurations": plan.configurations,
            "configurations_certified": sorted({cables_text(c.configuration) for c in plan.candidates}),
            "offsets_m": list(plan.offsets),
            "offset_rule": "every cable outside the configuration gets the same offset",
            "prescreen_pruned": plan.pruned,
            "start": "at rest at the trajectory's first pose, in the configuration, offset cables that much longer",
        },
        "prescreen": {
            "certified": False,
            "what": "float statics at the desired poses: smallest tension of each 6-cable configuration "
                    "(orders and prunes the search; not a certificate)",
            "samples": plan.samples,
            "rows": [{"configuration": [i + 1 for i in r.configuration],
                      "min_tension_N": r.min_tension if math.isfinite(r.min_tension) else None,
                      "t_s": r.t_min} for r in plan.screen],
        },
        "candidates": [candidate_dict(c, plan.n_cables) for c in plan.candidates],
        "found": [candidate_dict(c, plan.n_cables) for c in plan.found],
        "verdict": "found" if plan.found else "none in the searched set",
        "wall_s": plan.wall,
    }


def _offsets_text(offsets: tuple[tuple[int, float], ...]) -> str:
    if not offsets:
        return "no offsets"
    return ", ".join(f"cable {i + 1} +{d:g} m" for i, d in offsets)


def plan_text(plan: SlackPlan) -> str:
    """The plan in words (one-based cable numbers)."""
    passing = [r for r in plan.screen if r.min_tension >= 0.0]
    grid = " ".join(f"{d:g}" for d in plan.offsets) or "none (6 cables)"
    lines = [
        f"plan-slack {plan.name}: {plan.duration:g} s, {plan.n_cables} cables; searched: the "
        f"{plan.configurations} six-cable configurations, every other cable slackened by one offset of "
        f"[{grid}] m, starting at rest in the configuration",
        f"float pre-screen (UNCERTIFIED, orders and prunes only; {plan.samples} desired poses): "
        f"{len(passing)} of {plan.configurations} keep float tensions >= 0: "
        + (", ".join(f"{cables_text(r.configuration)} (min {r.min_tension:.1f} N)" for r in passing) or "none")
        + ("; only those are certified" if plan.pruned else "; no pruning: configurations certified in this order"),
    ]
    for c in plan.candidates:
        head = f"{cables_text(c.configuration)} with {_offsets_text(c.offsets)}"
        if c.certified:
            lines.append(f"CERTIFIED {head}: all {c.segments} segments FEASIBLE in {cables_text(c.configuration)} "
                         f"on [0, {c.t_certified:g}] s, no change ({c.wall:.2f} s)")
            assert c.tension_lower is not None and c.margin_lower is not None
            lines.append("  tension lower bounds (N): " + " ".join(
                f"{i + 1}:{c.tension_lower[i]:.3f}" for i in c.configuration))
            slack = [i for i in range(plan.n_cables) if i not in c.configuration]
            if slack:
                lines.append("  slack margin lower bounds (m): " + " ".join(
                    f"{i + 1}:{c.margin_lower[i]:.6f}" for i in slack))
        else:
            held = f"held, certified, on [0, {c.t_certified:g}] s" if c.segments else "nothing certified"
            lines.append(f"{'refuted' if c.refuted else 'not certified'} {head}: {c.reason} ({held})")
    configs = len({c.configuration for c in plan.candidates})
    lines.append(f"certified attempts: {len(plan.candidates)} ({configs} configuration{'s' if configs != 1 else ''}), "
                 f"{sum(c.refuted for c in plan.candidates)} refuted")
    lines.append(
        f"found {len(plan.found)} certified choice(s)" if plan.found
        else "no choice in the searched set keeps one configuration certified along the whole trajectory")
    return "\n".join(lines)
