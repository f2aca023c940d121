#!/usr/bin/env python3
"""The imposed-slack table of docs/slack_planning.md (issue 21, item 5).

Usage (env sourced: ``source .venv/bin/cdpr-env``)::

    python scripts/slack_plan_table.py [--paper] [--pick-and-place] [CASE.yaml ...]
        [--offsets 0.005,0.02,0.05] [--duration S] [--no-prune]

Prints a markdown table, one row per planner run (:func:`cdpr_monitor.slack_plan.plan_slack`):

* ``--paper``: the paper's circle (params/paper_case.yaml): the paper's own experiment first
  (5 cm added to cables 1 and 2 at t = 0 only, then IK commands: the number of certified
  configuration changes of ``cdpr-monitor track``), the same with the 5 cm held by the controller
  (params/case_paper_slack.yaml: its changes), the paper's 345678 with 5 cm on cables 1
  and 2 as a controller option (slack offsets, all along), then the planner on the whole circle
  (every configuration certified: ``--no-prune``, so the table shows how long each holds) and
  on its first 5 s;
* ``--pick-and-place``: a 6 s quintic waypoint path of CoGiRo's platform
  (:class:`cdpr_monitor.waypoints.WaypointTrajectory`: (1, 0, 2) -> (1.5, 0.8, 2.4), held 1 s,
  -> (0.8, 1.5, 1.8) m, constant orientation), planned with the paper case's controller and
  tracker;
* each CASE.yaml (any case file ``params.load_case`` reads, e.g. a CASPR robot on a CASPR
  trajectory): the planner on its trajectory (``--duration``: the first S seconds).

Every number in the tension and margin columns is certified (minimum over the trajectory of the
enclosures' lower bounds); the pre-screen column is a float heuristic, labelled so.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from cdpr_monitor import runner
from cdpr_monitor.params import load_case
from cdpr_monitor.slack_plan import (
    DEFAULT_OFFSETS,
    Candidate,
    SlackPlan,
    SlackProblem,
    cables_text,
    certify_candidate,
    plan_slack,
    problem_from_case,
)
from cdpr_monitor.waypoints import WaypointTrajectory

PARAMS = Path(__file__).resolve().parents[1] / "params"
HEADER = ("| trajectory | searched | pre-screen (float, uncertified) | answer | choice | certified on | "
          "tension lower bounds, N (certified) | slack margin lower bounds, m (certified) | wall |")
RULE = "|" + "---|" * 9


def pick_and_place() -> WaypointTrajectory:
    """6 s: (1, 0, 2) -> (1.5, 0.8, 2.4) at 2 s, held to 3 s, -> (0.8, 1.5, 1.8) m at 6 s;
    zero velocities and accelerations at the waypoints; identity orientation."""
    return WaypointTrajectory.through(
        np.array([0.0, 2.0, 3.0, 6.0]),
        np.array([[1.0, 0.0, 2.0], [1.5, 0.8, 2.4], [1.5, 0.8, 2.4], [0.8, 1.5, 1.8]]),
        np.array([np.eye(3)] * 4),
    )


def _bounds(values: np.ndarray | None, cables: list[int] | tuple[int, ...], fmt: str) -> str:
    if values is None or not cables:
        return "-"
    return " ".join(f"{i + 1}: {format(float(values[i]), fmt)}" for i in cables)


def _choice(c: Candidate) -> str:
    offs = ", ".join(f"{i + 1}: +{d:g}" for i, d in c.offsets)
    name = cables_text(c.configuration)
    return f"{name}, slack offsets {offs} m" if offs else f"{name}, no offsets"


def _best(plan: SlackPlan) -> Candidate | None:
    """The first certified candidate (pre-screen order, smallest offset), else the one that held longest."""
    if plan.found:
        return plan.found[0]
    return max(plan.candidates, key=lambda c: c.t_certified, default=None)


def plan_row(label: str, plan: SlackPlan) -> str:
    """One table row of a plan: its searched set, pre-screen, answer and best candidate."""
    passing = [r for r in plan.screen if r.min_tension >= 0.0]
    grid = ", ".join(f"{d:g}" for d in plan.offsets)
    searched = ((f"{plan.configurations} configurations x offsets [{grid}] m" if grid
                 else f"{plan.configurations} configuration{'s' if plan.configurations > 1 else ''} "
                      f"({plan.n_cables} cables: no cable to slacken)")
                + ("" if plan.pruned else ", all certified (no pruning)"))
    screen = f"{len(passing)} of {plan.configurations} >= 0 N" + (
        f" (best {cables_text(plan.screen[0].configuration)}: {plan.screen[0].min_tension:.1f} N)"
        if plan.screen else "")
    best = _best(plan)
    if plan.found:
        answer = f"**found {len(plan.found)}**"
    elif not plan.candidates:
        answer = "**none** passes the pre-screen (nothing certified: run with --no-prune to certify them)"
    else:
        refuted = sum(c.refuted for c in plan.candidates)
        answer = (f"**none** in the searched set ({len(plan.candidates)} certified attempts, "
                  f"{refuted} refuted by a certified change or start refusal)")
    if best is None:
        return f"| {label} | {searched} | {screen} | {answer} | - | - | - | - | {plan.wall:.1f} s |"
    held = (f"[0, {best.t_certified:g}] s, no change" if best.certified
            else f"[0, {best.t_certified:g}] s, longest; then {best.reason}")
    slack = [i for i in range(plan.n_cables) if i not in best.configuration]
    return (f"| {label} | {searched} | {screen} | {answer} | {_choice(best)} | {held} | "
            f"{_bounds(best.tension_lower, best.configuration, '.2f')} | {_bounds(best.margin_lower, slack, '.4f')} | "
            f"{plan.wall:.1f} s |")


def candidate_row(label: str, c: Candidate) -> str:
    """One table row of a single certified attempt."""
    slack = [i for i in range(len(c.tension_lower) if c.tension_lower is not None else 0)
             if i not in c.configuration]
    held = (f"[0, {c.t_certified:g}] s, no change" if c.certified
            else f"[0, {c.t_certified:g}] s; then {c.reason}")
    answer = "certified" if c.certified else ("refuted" if c.refuted else "not certified")
    return (f"| {label} | this one choice | - | {answer} | {_choice(c)} | {held} | "
            f"{_bounds(c.tension_lower, c.configuration, '.2f')} | {_bounds(c.margin_lower, slack, '.4f')} | "
            f"{c.wall:.1f} s |")


def paper_rows(offsets: tuple[float, ...]) -> list[str]:
    """The paper circle's rows (its experiment, its choice as offsets, the planner on 20 s and 5 s)."""
    case = load_case()
    rows = []
    t0 = time.perf_counter()
    res = runner.run_case(case, case.trajectory.duration)
    certified = sum(e.certified for e in res.events)
    rows.append("| paper circle 20 s, the paper's experiment (5 cm on cables 1, 2 at t = 0 only; `cdpr-monitor track`) "
                f"| - | - | **{len(res.events)} configuration changes** ({certified} certified) | start 345678 "
                f"| - | - | - | {time.perf_counter() - t0:.1f} s |")
    t0 = time.perf_counter()
    held = runner.run_case(load_case(PARAMS / "case_paper_slack.yaml"), case.trajectory.duration)
    five = sorted({cables_text(e.after) for e in held.events if len(e.after) == 5})
    rows.append("| paper circle 20 s, the same with the 5 cm held as slack offsets "
                "(`track --params params/case_paper_slack.yaml`) | - | - | "
                f"**{len(held.events)} configuration changes** ({sum(e.certified for e in held.events)} certified), "
                f"through the 5-cable configurations {', '.join(five) or 'none'} | start 345678 | - | - | - | "
                f"{time.perf_counter() - t0:.1f} s |")
    problem = problem_from_case(case)
    paper = certify_candidate(problem, (2, 3, 4, 5, 6, 7), [(0, 0.05), (1, 0.05)])
    rows.append(candidate_row("paper circle 20 s, 345678 with 5 cm on cables 1, 2 as slack offsets (all along)",
                              paper))
    rows.append(plan_row("paper circle 20 s", plan_slack(problem, offsets, prune=False)))
    rows.append(plan_row("paper circle, first 5 s", plan_slack(problem._replace(duration=5.0), offsets)))
    return rows


def pick_and_place_row(offsets: tuple[float, ...]) -> str:
    """The planner on :func:`pick_and_place` with the paper case's robot, controller and tracker."""
    case = load_case()
    traj = pick_and_place()
    base = problem_from_case(case)
    problem = SlackProblem(base.model, case.controller, traj, base.settings, traj.duration, "pick_and_place")
    return plan_row("CoGiRo pick-and-place, 6 s quintic waypoints", plan_slack(problem, offsets))


def main(argv: list[str] | None = None) -> int:
    """Print the table of the requested rows."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("cases", nargs="*", metavar="CASE.yaml", help="case files to plan (their trajectories)")
    ap.add_argument("--paper", action="store_true", help="the paper's circle rows")
    ap.add_argument("--pick-and-place", action="store_true", help="the CoGiRo waypoint row")
    ap.add_argument("--offsets", default=",".join(f"{d:g}" for d in DEFAULT_OFFSETS), metavar="M,M,...")
    ap.add_argument("--duration", type=float, default=None, metavar="S", help="certify the first S s of each case")
    ap.add_argument("--no-prune", action="store_true", help="certify every configuration of each case")
    args = ap.parse_args(argv)
    offsets = tuple(float(v) for v in args.offsets.split(","))
    print(HEADER)
    print(RULE)
    if args.paper:
        for row in paper_rows(offsets):
            print(row, flush=True)
    if args.pick_and_place:
        print(pick_and_place_row(offsets), flush=True)
    for path in args.cases:
        case = load_case(path)
        plan = plan_slack(problem_from_case(case, args.duration), offsets, prune=not args.no_prune)
        print(plan_row(f"{case.name} ({Path(path).name}), {plan.duration:g} s", plan), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
