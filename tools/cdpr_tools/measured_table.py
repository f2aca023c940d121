"""The measured table: the paper's circle certified from measured inputs (bounded segments).

For each length error e (m), every winch segment of the simulated run is given as a
measurement (:meth:`~cdpr_monitor.winch.WinchSegment.with_bounds`): the true start lengths
within +- e, the start velocities within +- e_V, the time constant within t_a (1 -+ spread).
The default e_V = 2 e / dt_i is what a velocity estimated by the difference of two encoder
readings (each within +- e) over one inner period dt_i gives.  The measured values are the
simulated ones (the bounds are centred on the truth: only their width matters here).

Printed per error level (a markdown table, then the details):

* the fraction of segments with a definite verdict (segment status FEASIBLE in the exact run's
  configuration: every taut and slack cable decided over the whole segment), the FEASIBLE
  segments of another configuration (after losing the track, a re-acquisition may certify
  another equilibrium branch of the same lengths: sound, but not the robot's), the other
  statuses;
* the undecidable cables: at the middle of every segment the configuration of the exact run
  is certified once on the bounded segment; a cable whose sign (margin or tension) is not
  decided there counts the segment's duration; total seconds and the longest stretch;
* the configuration changes of the exact run: whether the bounded run certifies each one
  (same cable and cause, a bracket holding its time to within 10 ms), the width of its time
  enclosure, else what it reports.

``python -m cdpr_tools.measured_table --help`` (about 15 minutes for the default 20 s on one core).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from cdpr_monitor import params, runner
from cdpr_monitor.certify import certify_configuration
from cdpr_monitor.params import Case, configuration_label
from cdpr_monitor.verdict import ConfigurationChange, Status
from cdpr_monitor.winch import WinchSegment

__all__ = ["ERRORS", "EventOutcome", "LevelResult", "format_table", "main", "run_exact", "run_level"]

ERRORS = (1e-9, 1e-7, 1e-6, 1e-5)
"""Length errors of the table, m."""
SPREAD = 0.05
"""Time constant within t_a (1 -+ SPREAD): a 10 % range."""
MATCH_WINDOW = 0.01
"""s: a bounded run's change (same cable, same cause) matches an exact one when its bracket,
widened by this, holds the exact one's time."""


@dataclass
class ExactRun:
    """The exact run: per segment, the configuration at its middle and the pose guess."""

    segments: list[WinchSegment] = field(default_factory=list)
    configurations: list[tuple[int, ...]] = field(default_factory=list)
    ends: list[tuple[int, ...] | None] = field(default_factory=list)  # configuration at the segment's end
    guesses: list[np.ndarray] = field(default_factory=list)
    events: list[ConfigurationChange] = field(default_factory=list)
    statuses: Counter[str] = field(default_factory=Counter)
    wall: float = 0.0
    certifications: int = 0


@dataclass(frozen=True)
class EventOutcome:
    """What the bounded run says about one change of the exact run."""

    exact: ConfigurationChange
    found: ConfigurationChange | None  # the bounded run's change of the same cable, nearest

    def describe(self) -> str:
        """One cell: 'certified, width W s', or what is missing."""
        f = self.found
        if f is None:
            return "not located"
        width = f.t_upper - f.t_lower
        if f.certified:
            return f"certified, {width:.2g} s"
        return f"not certified ({f.successor.name.lower()}), {width:.2g} s"


@dataclass
class LevelResult:
    """One row of the table."""

    length_error: float  # m
    velocity_error: float  # m/s
    spread: float  # relative
    segments: int = 0
    statuses: Counter[str] = field(default_factory=Counter)
    other_branch: int = 0  # FEASIBLE segments of another configuration than the exact run's (re-acquired)
    undecided: dict[int, list[float]] = field(default_factory=dict)  # cable -> [total s, longest s]
    pose_lost: float = 0.0  # s where the exact run's configuration has no certified pose box
    events: list[EventOutcome] = field(default_factory=list)
    changes: int = 0  # changes reported by the bounded run
    certified_changes: int = 0
    certifications: int = 0
    wall: float = 0.0  # s, the bounded run's tracking (without the per-cable certifications)

    @property
    def definite(self) -> float:
        """Fraction of segments certified FEASIBLE in the exact run's configuration."""
        return (self.statuses.get("FEASIBLE", 0) - self.other_branch) / max(1, self.segments)


def run_exact(case: Case, duration: float) -> ExactRun:
    """Track the exact segments of ``case`` for ``duration`` s, keeping what the levels need."""
    st = runner.build(case)
    out = ExactRun()
    t0 = time.perf_counter()
    for seg in st.controller.segments(duration):
        before = st.tracker.taut
        guess = st.tracker.guess.copy()
        rep = st.tracker.process(seg)
        out.statuses[Status(rep.status).name] += 1
        mid = seg.start + 0.5 * seg.duration
        taut = before
        for ev in rep.events:
            if ev.t_upper <= mid and ev.after:
                taut = ev.after
        out.segments.append(seg)
        out.configurations.append(taut if taut is not None else ())
        out.ends.append(rep.taut)
        out.guesses.append(guess)
        out.events.extend(rep.events)
    out.wall = time.perf_counter() - t0
    out.certifications = st.tracker.data.certifications
    return out


def run_level(case: Case, exact: ExactRun, length_error: float, velocity_error: float | None = None,
              spread: float = SPREAD) -> LevelResult:
    """The bounded run of one error level (``velocity_error`` None: 2 e / dt_i)."""
    dt_i = float(case.controller.inner_period)
    ve = 2.0 * length_error / dt_i if velocity_error is None else float(velocity_error)
    res = LevelResult(length_error, ve, spread)
    st = runner.build(case)
    model = st.model
    changes: list[ConfigurationChange] = []
    bounded = [seg.with_bounds(length_error, ve, spread) for seg in exact.segments]
    t0 = time.perf_counter()
    for seg, end in zip(bounded, exact.ends, strict=True):
        rep = st.tracker.process(seg)
        res.segments += 1
        res.statuses[Status(rep.status).name] += 1
        if rep.status == Status.FEASIBLE and rep.taut != end:
            res.other_branch += 1
        changes.extend(rep.events)
    res.wall = time.perf_counter() - t0
    res.certifications = st.tracker.data.certifications
    res.changes = len(changes)
    res.certified_changes = sum(1 for c in changes if c.certified)
    # per cable: the exact run's configuration certified at each segment's middle
    run_len: dict[int, float] = {}
    data = st.tracker.data
    settings = st.tracker.settings
    for seg, taut, guess in zip(bounded, exact.configurations, exact.guesses, strict=True):
        if not taut:
            continue
        s = 0.5 * seg.duration
        v = certify_configuration(model, data, taut, seg, s, s, guess, settings.inflation, settings.method,
                                  validate=False, near_taut=0.0, backend=settings.backend)
        if v.box is None:
            res.pose_lost += seg.duration
            open_ = set(range(model.n_cables))
        else:
            open_ = set(v.straddling)
        for c in range(model.n_cables):
            if c in open_:
                tot = res.undecided.setdefault(c, [0.0, 0.0])
                run_len[c] = run_len.get(c, 0.0) + seg.duration
                tot[0] += seg.duration
                tot[1] = max(tot[1], run_len[c])
            else:
                run_len[c] = 0.0
    for ev in exact.events:
        t_ev = 0.5 * (ev.t_lower + ev.t_upper)
        near = [c for c in changes if c.cable == ev.cable and c.cause == ev.cause
                and c.t_lower - MATCH_WINDOW <= t_ev <= c.t_upper + MATCH_WINDOW]
        near.sort(key=lambda c: (not c.certified, c.t_upper - c.t_lower))
        res.events.append(EventOutcome(ev, near[0] if near else None))
    return res


def format_table(exact: ExactRun, results: Sequence[LevelResult], duration: float) -> str:
    """Three markdown parts: the levels (definite share, statuses, changes, cost), the exact
    run's changes at each level, and the undecidable cables of each level."""
    n = max(1, len(exact.segments))
    head = ["length error (m)", "velocity error (m/s)", "t_a range", "definite segments",
            "FEASIBLE in another configuration", "other statuses", "changes reported (certified)",
            "certifications", "tracking wall (s)"]
    rows = [["exact", "exact", "exact", f"{100 * exact.statuses.get('FEASIBLE', 0) / n:.1f} %", "-",
             ", ".join(f"{k} {v}" for k, v in sorted(exact.statuses.items()) if k != "FEASIBLE") or "-",
             f"{len(exact.events)} ({sum(1 for e in exact.events if e.certified)})",
             str(exact.certifications), f"{exact.wall:.1f}"]]
    for r in results:
        rows.append([
            f"{r.length_error:g}", f"{r.velocity_error:g}", f"+-{100 * r.spread:g} %", f"{100 * r.definite:.1f} %",
            f"{r.other_branch}" if r.other_branch else "-",
            ", ".join(f"{k} {v}" for k, v in sorted(r.statuses.items()) if k != "FEASIBLE") or "-",
            f"{r.changes} ({r.certified_changes})", str(r.certifications), f"{r.wall:.1f}",
        ])
    lines = _markdown(head, rows)
    lines += ["", "The exact run's configuration changes (time enclosure width):", ""]
    head2 = ["change", "exact"] + [f"{r.length_error:g} m" for r in results]
    rows2 = []
    for k, e in enumerate(exact.events):
        rows2.append(
            [f"{k + 1}: {configuration_label(e.before)} -> {configuration_label(e.after)} at {e.t_lower:.4f} s",
             f"certified, {e.t_upper - e.t_lower:.2g} s" if e.certified else "not certified"]
            + [r.events[k].describe() for r in results]
        )
    lines += _markdown(head2, rows2)
    lines += ["", f"Undecidable cables (the exact run's configuration certified at the middle of each of the "
              f"{n} segments of {duration:g} s; cable: total s, longest stretch s):", ""]
    for r in results:
        cables = "; ".join(f"cable {c + 1}: {tot:.3f} s, longest {lng:.3f} s"
                           for c, (tot, lng) in sorted(r.undecided.items())) or "none"
        lost = f" (no pose box: {r.pose_lost:.3f} s)" if r.pose_lost else ""
        lines.append(f"- length error {r.length_error:g} m: {cables}{lost}")
    return "\n".join(lines)


def _markdown(head: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    return ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)] + ["| " + " | ".join(r) + " |" for r in rows]


def main(argv: Sequence[str] | None = None, out: Callable[[str], None] = print) -> int:
    """Command line: run the levels, print the table."""
    parser = argparse.ArgumentParser(prog="python -m cdpr_tools.measured_table",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--params", metavar="CASE.yaml", default=None, help="case file (default: the paper case)")
    parser.add_argument("--duration", type=float, default=20.0, help="simulated s (default 20)")
    parser.add_argument("--errors", default=",".join(f"{e:g}" for e in ERRORS),
                        help="comma-separated length errors, m (default 1e-9,1e-7,1e-6,1e-5)")
    parser.add_argument("--velocity-error", type=float, default=None,
                        help="m/s, the same for every level (default: 2 e / dt_i, an encoder difference)")
    parser.add_argument("--spread", type=float, default=SPREAD,
                        help="time constant within t_a (1 -+ SPREAD) (default 0.05: a 10 %% range)")
    a = parser.parse_args(argv)
    try:
        errors = [float(x) for x in a.errors.split(",")]
    except ValueError:
        parser.error(f"--errors {a.errors!r}: expected comma-separated numbers")
    if not all(e >= 0.0 for e in errors) or not 0.0 <= a.spread < 1.0:
        parser.error("errors must be >= 0 and 0 <= spread < 1")
    case = params.load_case(a.params) if a.params else params.load_case()
    t0 = time.perf_counter()
    exact = run_exact(case, a.duration)
    results = []
    for e in errors:
        r = run_level(case, exact, e, a.velocity_error, a.spread)
        out(f"# length error {e:g} m: {r.segments} segments, {100 * r.definite:.1f} % definite, "
            f"{r.certifications} certifications, {r.wall:.1f} s tracking")
        results.append(r)
    out(f"# {case.name}, {a.duration:g} s, {time.strftime('%Y-%m-%d', time.gmtime())}, "
        f"{time.perf_counter() - t0:.0f} s wall")
    out(format_table(exact, results, a.duration))
    return 0


if __name__ == "__main__":
    sys.exit(main())
