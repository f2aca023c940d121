"""Command-line interface of cdpr_monitor (``cdpr-monitor``).

Offline commands (no ROS needed):

* ``cdpr-monitor track``: simulate a parameter case and print its certified
  configuration changes (the paper's table);
* ``cdpr-monitor bench``: the same run measured (real-time factor, latency
  percentiles, peak memory);
* ``cdpr-monitor analyze``: read a recorded bag (see :mod:`cdpr_monitor.analysis`);
* ``cdpr-monitor acquire``: acquire the configuration at one time of a case and print what
  its uniqueness covers, or the branches a wide search finds (:mod:`cdpr_monitor.acquisition`);
* ``cdpr-monitor check``: forecast a trajectory file before it runs (:mod:`cdpr_monitor.forecast`);
* ``cdpr-monitor plan-slack``: search which cables, slackened by which offsets, keep one cable
  configuration certified along a whole trajectory (:mod:`cdpr_monitor.slack_plan`).
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import resource
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .records import declared_dict, event_dict  # the JSON of track --json (re-exported)
from .settings import TRACKER_INTERNAL

if TYPE_CHECKING:
    from .params import Case

__all__ = ["analyze_main", "build_parser", "declared_dict", "event_dict", "main"]


def _case_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--params",
        metavar="CASE.yaml",
        default=None,
        help="case file naming robot, controller, trajectory and tracker files "
        "(default: params/paper_case.yaml, the paper's CoGiRo circle)",
    )
    p.add_argument(
        "--duration",
        type=float,
        default=None,
        metavar="S",
        help="simulated seconds to run (default: the trajectory's duration)",
    )
    p.add_argument(
        "--backend",
        choices=TRACKER_INTERNAL["backend"].one_of,
        default=TRACKER_INTERNAL.default("backend"),
        help="certification backend: the compiled kernel (default) or the numpy reference (20-100 times slower)",
    )


def build_parser() -> argparse.ArgumentParser:
    """The ``cdpr-monitor`` argument parser (commands track, bench, acquire, analyze)."""
    parser = argparse.ArgumentParser(
        prog="cdpr-monitor",
        description="Certify which cables of a cable-driven parallel robot are taut.",
    )
    parser.add_argument("--version", action="store_true", help="print the version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    track = sub.add_parser(
        "track",
        help="run a case and print its certified configuration changes",
        description="Simulate the winch controller of a case and track the cable configuration "
        "with certified interval checks; print the configuration changes in the paper's format.",
    )
    _case_argument(track)
    track.add_argument("--json", action="store_true", help="write one JSON object to stdout instead")
    track.add_argument("--plots", metavar="DIR", default=None,
                       help="also write the figures (Fig. 3, Fig. 4 per cable, slack margins) to DIR")
    track.add_argument(
        "--plot-until", type=float, default=0.2, metavar="S", help="time span of the plots (default 0.2 s)"
    )
    bench = sub.add_parser(
        "bench",
        help="measure the offline certifier (real-time factor, latency, memory)",
        description="Run a case through the tracker and print simulated and wall seconds, the "
        "real-time factor, segments per second, per-segment latency percentiles, peak memory "
        "and the number of configuration changes.",
    )
    _case_argument(bench)
    bench.add_argument("--json", action="store_true", help="write one JSON object to stdout instead")
    bench.add_argument("--bounds", metavar="LE,VE,SPREAD", default=None,
                       help="track the segments as measurements: start lengths within +-LE m, velocities "
                       "within +-VE m/s, time constant within +-SPREAD (relative)")
    bench.add_argument("--per-segment", action="store_true",
                       help="one Tracker.process call per segment, each one's latency measured alone (default: "
                       "the segments of an outer-loop period in one compiled run, Tracker.process_run, the "
                       "same certificates; each segment's latency is its share of the run's time)")
    acq = sub.add_parser(
        "acquire",
        help="acquire the configuration at one time of a case: uniqueness region, branches",
        description="Simulate the case up to the segment starting at --time, forget the "
        "configuration and acquire it there (Tracker.acquire); print the outcome, the region its "
        "uniqueness covers and every feasible solution the search found.",
    )
    acq.add_argument("--params", metavar="CASE.yaml", default=None,
                     help="case file (default: params/paper_case.yaml)")
    acq.add_argument("--time", type=float, default=0.0, metavar="S",
                     help="acquire at the start of the segment holding this time, s (default 0)")
    acq.add_argument("--search", choices=("local", "wide"), default=None,
                     help="acquisition search (default: the tracker file's acquisition_search)")
    acq.add_argument("--json", action="store_true", help="write one JSON object to stdout instead")
    _plan_slack_parser(sub)
    _check_parser(sub)
    analyze = sub.add_parser("analyze", help="analyze a recorded bag", add_help=False)
    analyze.add_argument("rest", nargs=argparse.REMAINDER)
    return parser


def _load(params: str | None) -> Case:
    from .params import ParamsError, load_case

    try:
        return load_case(params)
    except ParamsError as err:
        print(f"cdpr-monitor: {err}", file=sys.stderr)
        raise SystemExit(2) from None


def _progress(enabled: bool, total: float) -> Callable[[float, float], None] | None:
    if not enabled:
        return None

    def show(sim: float, wall: float) -> None:
        print(
            f"\r  {sim:8.3f} / {total:.3f} s simulated, {wall:7.1f} s wall, "
            f"real-time factor {sim / wall:6.3f}",
            end="",
            file=sys.stderr,
            flush=True,
        )

    return show


def _track(args: argparse.Namespace) -> int:
    from .params import configuration_label
    from .report import change_line, configuration_table
    from .runner import run_case

    case = _load(args.params)
    duration = case.trajectory.duration if args.duration is None else args.duration
    show = _progress(sys.stderr.isatty(), duration)
    res = run_case(case, duration, progress=show, keep=args.plots is not None, backend=args.backend)
    if show is not None:
        print(file=sys.stderr)
    if args.plots is not None:
        from .figures import plot_run

        try:
            plot_run(res, Path(args.plots), case.robot.n_cables, case.name, t_max=args.plot_until)
        except ValueError as err:
            print(f"cdpr-monitor track: --plots {args.plots}: {err}", file=sys.stderr)
            return 2
        except OSError as err:
            print(f"cdpr-monitor track: --plots {args.plots}: cannot write: {err.strerror or err}", file=sys.stderr)
            return 2
    if args.json:
        obj = {
            "case": case.name,
            "events": [event_dict(e) for e in res.events],
            "status_counts": dict(res.status_counts),
            "initial_configuration": configuration_label(res.initial) if res.initial else None,
            "declared_start": declared_dict(res.declared_start),
            "final_configuration": configuration_label(res.final) if res.final else None,
            "simulated_seconds": res.simulated,
            "wall_seconds": res.wall,
            "uncertified_reasons": res.notes,
        }
        json.dump(obj, sys.stdout, indent=2)
        print()
        return 0
    print(configuration_table(configuration_label(res.initial) if res.initial else None,
                              [(e.t_lower, configuration_label(e.after) if e.after else None) for e in res.events]))
    print()
    print("Certified event-time enclosures:")
    for e in res.events:
        d = event_dict(e)
        print(change_line(e.t_lower, e.t_upper, d["from"], d["to"], d["cause"], d["cable"], e.certified, e.reason,
                          d["became_taut"], d["became_slack"]))
    counts = ", ".join(f"{k} {v}" for k, v in sorted(res.status_counts.items()))
    if res.declared_start is not None and not res.declared_start.proved:
        print(f"Declared start: {res.declared_start.reason}")
    print(f"Segments: {counts}")
    for note in res.notes:
        print(f"  uncertified: {note}")
    print(
        f"Final configuration: {configuration_label(res.final) if res.final else 'unknown'}; "
        f"{res.simulated:.3f} s simulated in {res.wall:.1f} s wall "
        f"(real-time factor {res.simulated / res.wall:.3f})"
    )
    return 0


def _bench_bounds(text: str | None) -> tuple[float, float, float] | None:
    """``--bounds LE,VE,SPREAD`` of ``cdpr-monitor bench`` (None: exact segments)."""
    if text is None:
        return None
    try:
        le, ve, sp = (float(x) for x in text.split(","))
    except ValueError:
        raise SystemExit(f"cdpr-monitor bench: --bounds {text!r}: expected LE,VE,SPREAD") from None
    if not (all(math.isfinite(x) and x >= 0.0 for x in (le, ve, sp)) and sp < 1.0):
        raise SystemExit(f"cdpr-monitor bench: --bounds {text!r}: errors must be finite and >= 0, 0 <= SPREAD < 1")
    return le, ve, sp


def _bench(args: argparse.Namespace) -> int:
    from .batch import warm_kernel
    from .runner import run_case

    case = _load(args.params)
    duration = case.trajectory.duration if args.duration is None else args.duration
    bounds = _bench_bounds(args.bounds)
    # the one-off start-up (numba loads the compiled kernel from its cache, or
    # compiles it in a fresh checkout) is measured apart from the tracking loop
    t0 = time.perf_counter()
    warm_kernel()  # the kernel and the compiled run of offline tracking
    startup = time.perf_counter() - t0
    # what is loaded now lives as long as the process: out of the cyclic collector's
    # full passes (each one scanned every module object, tens of ms, as the nodes do)
    gc.freeze()
    show = _progress(sys.stderr.isatty(), duration)
    cpu0 = time.process_time()
    res = run_case(case, duration, progress=show, backend=args.backend, bounds=bounds,
                   compiled_run=not args.per_segment)
    cpu = time.process_time() - cpu0
    if show is not None:
        print(file=sys.stderr)
    lat = np.asarray(res.latencies)
    peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    figures: dict[str, Any] = {
        "case": case.name,
        "cables": case.robot.n_cables,
        "simulated_seconds": res.simulated,
        "startup_seconds": startup,
        "wall_seconds": res.wall,
        "cpu_seconds": cpu,
        "real_time_factor": res.simulated / res.wall if res.wall > 0 else float("inf"),
        "cpu_real_time_factor": res.simulated / cpu if cpu > 0 else float("inf"),
        # the certifier alone: the tracker's wall time (--per-segment: without the winch simulation)
        "certifier_real_time_factor": res.simulated / float(np.sum(res.latencies)) if res.latencies else float("inf"),
        "certifications_per_segment": res.certifications / max(len(res.latencies), 1),
        "segments": int(lat.size),
        "segments_per_second": lat.size / res.wall if res.wall > 0 else float("inf"),
        "latency_p50_ms": float(np.percentile(lat, 50) * 1e3) if lat.size else 0.0,
        "latency_p99_ms": float(np.percentile(lat, 99) * 1e3) if lat.size else 0.0,
        "latency_max_ms": float(lat.max() * 1e3) if lat.size else 0.0,
        "peak_memory_mib": peak_mib,
        "events": len(res.events),
        "status_counts": dict(res.status_counts),
        "bounds": bounds,
        # False: the segments of an outer-loop period in one compiled run share its time
        "latency_per_segment": bool(args.per_segment),
    }
    if args.json:
        json.dump(figures, sys.stdout, indent=2)
        print()
        return 0
    print(f"case                 {figures['case']} ({figures['cables']} cables)")
    print(f"simulated            {figures['simulated_seconds']:.3f} s")
    print(f"start-up             {figures['startup_seconds']:.2f} s (compiled kernel loaded, not in the figures below)")
    print(f"wall                 {figures['wall_seconds']:.2f} s (CPU {figures['cpu_seconds']:.2f} s, one thread)")
    print(f"real-time factor     {figures['real_time_factor']:.3f} (wall), "
          f"{figures['cpu_real_time_factor']:.3f} (CPU time)")
    print(f"certifier alone      real-time factor {figures['certifier_real_time_factor']:.3f} "
          + ("(sum of Tracker.process times; the rest is the winch simulation)" if figures["latency_per_segment"]
             else "(sum of the compiled runs' times, the winch simulation inside)"))
    print(f"certifications       {figures['certifications_per_segment']:.3f} per segment")
    print(f"segments/s           {figures['segments_per_second']:.1f}")
    print(
        f"latency p50/p99/max  {figures['latency_p50_ms']:.3f} / {figures['latency_p99_ms']:.3f} / "
        f"{figures['latency_max_ms']:.3f} ms per segment"
        + ("" if figures["latency_per_segment"] else " (a compiled run's segments share its time; --per-segment)")
    )
    print(f"peak memory          {figures['peak_memory_mib']:.1f} MiB")
    print(f"events               {figures['events']}")
    print("statuses             " + ", ".join(f"{k} {v}" for k, v in sorted(figures["status_counts"].items())))
    if bounds is not None:
        print(f"measured inputs      lengths +-{bounds[0]:g} m, velocities +-{bounds[1]:g} m/s, "
              f"time constant +-{100 * bounds[2]:g} %")
    return 0


def _acquire(args: argparse.Namespace) -> int:
    from .params import configuration_label
    from .runner import build

    case = _load(args.params)
    setup = build(case)
    seg = None
    for seg in setup.controller.segments(max(args.time, 0.0) + case.controller.inner_period):
        if seg.end > args.time:
            break
        setup.tracker.process(seg)
    assert seg is not None
    trk = setup.tracker
    trk.taut = None
    found = trk.acquire(seg, 0.0, args.search)
    change, region = trk.acquisition, trk.acquisition_region
    assert change is not None and region is not None
    out = {
        "time": seg.start,
        "search": region.search,
        "acquired": configuration_label(found) if found else None,
        "certified": change.certified,
        "successor": change.successor.name,
        "radius_m": region.radius,
        "orientation_range_deg": float(np.degrees(region.orientation_range)),
        "branches": [{"configuration": configuration_label(b.taut), "position_m": [float(v) for v in b.position],
                      "rotation_deg": b.rotation_deg} for b in region.branches],
        "reason": change.reason,
        # at rest (an acquisition certified NEAR_TAUT; one-based cables): docs/algorithm.md
        "near_taut_cables": [c + 1 for c in region.near_taut],
        "indistinguishable": [configuration_label(c) for c in region.indistinguishable],
        "taut_in_all": [c + 1 for c in region.taut_in_all],
        "at_length": [c + 1 for c in region.at_length],
    }
    if args.json:
        json.dump(out, sys.stdout, indent=2)
        print()
        return 0
    print(f"t = {seg.start:.6f} s, {region.search} search: "
          + (f"acquired {out['acquired']} (certified {change.certified})" if found else
             f"nothing acquired ({change.successor.name})"))
    print(change.reason)
    for b in sorted(region.branches, key=lambda b: b.rotation_deg):
        print(f"  feasible: {b.describe()}")
    return 0


def _plan_slack_parser(sub: Any) -> None:
    """The ``plan-slack`` subcommand's arguments."""
    plan = sub.add_parser(
        "plan-slack",
        help="search slack offsets that keep one cable configuration certified along a trajectory",
        description="Impose slack (the paper's open question): for each 6-cable configuration that a "
        "float pre-screen (UNCERTIFIED, it only orders and prunes) keeps with non-negative tensions "
        "along the trajectory, command every other cable at its inverse-kinematics length plus an "
        "offset from the grid, start at rest in that configuration, and certify every winch segment "
        "with the tracker. A choice is reported certified only if every segment is FEASIBLE in that "
        "configuration with no change; its certified tension lower bounds and slack margins are the "
        "minima over the trajectory. Exit code 0 when a choice is found, 1 when none in the searched "
        "set, 2 for bad input.",
    )
    plan.add_argument("trajectory", metavar="TRAJECTORY",
                      help="trajectory file (top key trajectory:, its initial_state is not used: the "
                      "planner starts at rest in each candidate), or a case file (top key case:)")
    plan.add_argument("--params", metavar="CASE.yaml", default=None,
                      help="case file giving robot, controller and tracker for a trajectory file "
                      "(default: params/paper_case.yaml)")
    plan.add_argument("--offsets", metavar="M,M,...", default=None,
                      help="slack offset grid, m (default 0.005,0.02,0.05)")
    plan.add_argument("--samples", type=int, default=None, metavar="N",
                      help="desired poses of the float pre-screen (default 400)")
    plan.add_argument("--max-configurations", type=int, default=None, metavar="N",
                      help="certify at most the N best pre-screened configurations (default: all that pass)")
    plan.add_argument("--first", action="store_true", help="stop at the first certified choice")
    plan.add_argument("--no-prune", action="store_true",
                      help="certify every 6-cable configuration (in the pre-screen's order), not only "
                      "those the float pre-screen passes")
    plan.add_argument("--duration", type=float, default=None, metavar="S",
                      help="simulated seconds to certify (default: the trajectory's duration)")
    plan.add_argument("--json", action="store_true", help="write one JSON object to stdout instead")


def _plan_slack_case(trajectory: str, params_file: str | None) -> Case:
    """The case of ``plan-slack``: TRAJECTORY as a case file, or as a trajectory file with the
    robot, controller and tracker of ``params_file``."""
    import dataclasses

    from .params import ParamsError, _read_yaml, load_case, load_trajectory

    try:
        data = _read_yaml(Path(trajectory))
        if isinstance(data, dict) and "case" in data:
            return load_case(trajectory)
        case = load_case(params_file)
        traj, state = load_trajectory(trajectory, case.robot.n_cables)
        return dataclasses.replace(case, trajectory=traj, initial_state=state, name=Path(trajectory).stem)
    except (ParamsError, OSError) as err:
        print(f"cdpr-monitor plan-slack: {err}", file=sys.stderr)
        raise SystemExit(2) from None


def _plan_slack(args: argparse.Namespace) -> int:
    from .slack_plan import (
        DEFAULT_OFFSETS,
        DEFAULT_SAMPLES,
        SlackPlanError,
        plan_dict,
        plan_slack,
        plan_text,
        problem_from_case,
    )

    try:
        offsets = (DEFAULT_OFFSETS if args.offsets is None
                   else tuple(float(v) for v in args.offsets.split(",") if v.strip()))
    except ValueError:
        print(f"cdpr-monitor plan-slack: --offsets: expected comma-separated metres, got {args.offsets!r}",
              file=sys.stderr)
        return 2
    case = _plan_slack_case(args.trajectory, args.params)
    try:
        problem = problem_from_case(case, args.duration)
        plan = plan_slack(problem, offsets, args.samples or DEFAULT_SAMPLES, args.max_configurations, args.first,
                           prune=not args.no_prune)
    except (SlackPlanError, ValueError) as err:
        print(f"cdpr-monitor plan-slack: {err}", file=sys.stderr)
        return 2
    if args.json:
        json.dump(plan_dict(plan), sys.stdout, indent=2)
        print()
    else:
        print(plan_text(plan))
    return 0 if plan.found else 1


def _check_parser(sub: Any) -> None:
    """The ``check`` command's options."""
    check = sub.add_parser(
        "check",
        help="forecast a trajectory before it runs: certified configuration changes, slack, verdict",
        description="Simulate the winch controller along the trajectory file and certify every segment "
        "(cdpr_monitor.forecast): each configuration change with its certified time enclosure and the "
        "cables that became taut and slack, the stretches with fewer than 6 taut cables, a "
        "QUASI_STATIC_END if any, the smallest certified tension and slack-margin lower bounds per cable, "
        "and one verdict (every segment certified, or the first that is not and why). Start: at rest at "
        "the trajectory's first pose (lengths from inverse kinematics plus the file's initial_state "
        "extra_length; its configuration declared, proved or refused at t = 0). Exit code 0 when the "
        "forecast is certified, 1 when not, 2 for bad input.",
    )
    check.add_argument("trajectory", metavar="TRAJECTORY", nargs="*", default=[],
                       help="trajectory file (trajectory: and initial_state:); default: the case's. Several "
                       "files or globs ('plans/*.yaml'): a batch (below), one row per file")
    check.add_argument("--cases", metavar="TABLE.csv", default=None,
                       help="batch: a CSV table of cases, one row each, columns among "
                       f"{', '.join(CASE_COLUMNS)} (paths relative to the table's folder; empty cells: "
                       "the options' values)")
    check.add_argument("--params", metavar="CASE.yaml", default=None,
                       help="case file giving robot, controller and tracker (default: params/paper_case.yaml)")
    check.add_argument("--robot", metavar="ROBOT.yaml", default=None, help="robot file (overrides the case's)")
    check.add_argument("--controller", metavar="CONTROLLER.yaml", default=None,
                       help="controller file (overrides the case's)")
    check.add_argument("--tracker", metavar="TRACKER.yaml", default=None, help="tracker file (overrides the case's)")
    check.add_argument("--configuration", metavar="LABEL", default=None,
                       help="configuration declared at t = 0 (e.g. 345678), or 'none' to acquire it "
                       "(default: the trajectory file's initial_state.configuration)")
    check.add_argument("--duration", type=float, default=None, metavar="S",
                       help="plan seconds to check (default: the trajectory's duration)")
    check.add_argument("--backend", choices=TRACKER_INTERNAL["backend"].one_of,
                       default=TRACKER_INTERNAL.default("backend"),
                       help="certification backend (default compiled)")
    check.add_argument("--json", action="store_true", help="write one JSON object to stdout instead "
                       "(a batch: its rows as a JSON list)")
    _batch_arguments(check)


# ----------------------------------------------------------------------------- batches

# columns of a ``check --cases`` table
CASE_COLUMNS = ("name", "trajectory", "params", "robot", "controller", "tracker", "configuration", "duration",
                "backend")
_CASE_PATHS = ("trajectory", "params", "robot", "controller", "tracker")
_ANALYZE_VALUED = ("--plots", "--plot-until", "--csv", "--params", "--initial", "--namespace")
_BATCH_FLAGS = ("--out", "--workers", "--scheduler", "--restart", "--progress", "--no-progress", "--cases")


def _batch_arguments(p: argparse.ArgumentParser) -> None:
    """The options of a batch (cdpr_monitor.batch: tasks on dask.distributed)."""
    g = p.add_argument_group("batch (many inputs as tasks on dask.distributed; docs/batch.md)")
    g.add_argument("--out", metavar="TABLE", default=None,
                   help="write the batch's table (one row per input) to TABLE.csv, .json or .parquet; a rerun "
                   "with the same TABLE skips the rows already done (default: a text table on stdout)")
    g.add_argument("--workers", type=int, default=None, metavar="N",
                   help="worker processes of the embedded local cluster (default: one per core)")
    g.add_argument("--scheduler", metavar="tcp://HOST:PORT", default=None,
                   help="run on this Dask scheduler (default: Dask's configuration scheduler-address, "
                   "else the local cluster)")
    g.add_argument("--restart", action="store_true", help="run every row again (ignore the rows of --out)")
    g.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="progress bar on stderr (default: when stderr is a terminal)")


def _has_glob(name: str) -> bool:
    return any(c in name for c in "*?[")


def _expand(patterns: Sequence[str], what: str) -> list[str]:
    """``patterns`` with each glob replaced by its sorted matches; SystemExit(2) for a glob
    that matches nothing."""
    import glob

    out: list[str] = []
    for pattern in patterns:
        if _has_glob(pattern):
            found = sorted(glob.glob(pattern, recursive=True))
            if not found:
                print(f"cdpr-monitor {what}: {pattern!r}: no file matches", file=sys.stderr)
                raise SystemExit(2)
            out += found
        else:
            out.append(pattern)
    return out


def _absolute(path: str | None, folder: Path | None = None) -> str | None:
    if path is None or path == "":
        return None
    p = Path(path)
    return str((folder / p if folder is not None and not p.is_absolute() else p).resolve())


def _check_cases(table: str, defaults: dict[str, Any]) -> list[tuple[str, dict[str, Any]]]:
    """(name, options) of each row of a ``--cases`` table; SystemExit(2) for a bad table."""
    import csv

    path = Path(table)
    try:
        with path.open(newline="") as f:
            reader = csv.DictReader(f)
            unknown = sorted(set(reader.fieldnames or ()) - set(CASE_COLUMNS))
            if unknown or not reader.fieldnames:
                raise ValueError(f"columns {unknown or 'none'}: expected among {', '.join(CASE_COLUMNS)}")
            rows = list(reader)
    except (OSError, ValueError, csv.Error) as err:
        print(f"cdpr-monitor check: --cases {table}: {err}", file=sys.stderr)
        raise SystemExit(2) from None
    out = []
    for i, r in enumerate(rows):
        opts = dict(defaults)
        for key in CASE_COLUMNS[1:]:
            cell = (r.get(key) or "").strip()
            if cell:
                opts[key] = _absolute(cell, path.parent) if key in _CASE_PATHS else cell
        out.append(((r.get("name") or "").strip() or f"{path.name}:{i + 2}", opts))  # (line 1: the header)
    return out


def _check_tasks(args: argparse.Namespace) -> list[Any]:
    from .batch import Task, case_files, check_task, file_fingerprint

    defaults: dict[str, Any] = {
        "params": _absolute(args.params), "robot": _absolute(args.robot), "controller": _absolute(args.controller),
        "tracker": _absolute(args.tracker), "configuration": args.configuration, "duration": args.duration,
        "backend": args.backend}
    inputs = [(name, {**defaults, "trajectory": _absolute(name)}) for name in _expand(args.trajectory, "check")]
    if args.cases is not None:
        inputs += _check_cases(args.cases, defaults)
    runner = f"{check_task.__module__}:{check_task.__name__}"
    return [Task(i, name, "check", runner, opts, file_fingerprint({**opts, **case_files(opts["params"])}))
            for i, (name, opts) in enumerate(inputs)]


def _is_batch(args: argparse.Namespace, inputs: Sequence[str]) -> bool:
    return (len(inputs) > 1 or any(_has_glob(x) for x in inputs) or getattr(args, "cases", None) is not None
            or args.out is not None or args.workers is not None or args.scheduler is not None)


def _run_batch(args: argparse.Namespace, tasks: Sequence[Any], what: str, good: str) -> int:
    """Run ``tasks``, write or print the table. Exit code: 0 every row ok with verdict
    ``good``, 1 some row with another verdict, 2 some row failed (error or lost), 130 on
    Ctrl-C (the rows done written)."""
    from .batch import BatchError, run_batch, summary_line, text_table

    if not tasks:
        print(f"cdpr-monitor {what}: no inputs", file=sys.stderr)
        return 2
    if args.workers is not None and args.workers < 1:
        print(f"cdpr-monitor {what}: --workers {args.workers}: expected >= 1", file=sys.stderr)
        return 2
    out = Path(args.out) if args.out is not None else None
    try:
        res = run_batch(tasks, out, workers=args.workers, scheduler=args.scheduler, restart=args.restart,
                        progress=args.progress)
    except BatchError as err:
        print(f"cdpr-monitor {what}: {err}", file=sys.stderr)
        return 2
    if out is not None:
        print(f"Wrote {out}: {summary_line(res)}")
    elif getattr(args, "json", False):
        json.dump(list(res.rows), sys.stdout, indent=1)
        print()
    else:
        print(text_table(res.rows))
        print(summary_line(res))
    if res.interrupted:
        return 130
    if any(r["status"] != "ok" for r in res.rows):
        return 2
    return 0 if all(r["verdict"] == good for r in res.rows) else 1


def _analyze_batch_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="cdpr-monitor analyze",
        description="Re-certify many bags as a batch (tasks on dask.distributed): one row per bag.")
    p.add_argument("bag", metavar="BAG", nargs="+", help="bag folders or .mcap files, or globs ('runs/*')")
    p.add_argument("--recertify", action="store_true", help="required: the batch re-certifies each bag")
    p.add_argument("--params", metavar="CASE.yaml", default=None, help="case file of the robot and tracker")
    p.add_argument("--initial", metavar="LABEL", default=None, help="initial configuration")
    p.add_argument("--namespace", metavar="NS", default=None, help="only the robot of this namespace")
    p.add_argument("--json", action="store_true", help="without --out: the rows as a JSON list on stdout")
    _batch_arguments(p)
    return p


def _analyze_batch(argv: Sequence[str]) -> int | None:
    """``cdpr-monitor analyze --recertify`` of several bags (or with a batch option) as a
    batch; None when ``argv`` is one ordinary analysis (cdpr_monitor.analysis owns it)."""
    bags: list[str] = []
    valued = False
    for a in argv:  # the positional arguments of analysis.build_parser's options
        if valued:
            valued = False
        elif a.startswith("-"):
            valued = a in _ANALYZE_VALUED
        else:
            bags.append(a)
    if not (any(a.split("=")[0] in _BATCH_FLAGS for a in argv) or len(bags) > 1 or any(map(_has_glob, bags))):
        return None
    args = _analyze_batch_parser().parse_args(argv)
    if not args.recertify:
        print("cdpr-monitor analyze: several bags (a batch) need --recertify: a batch re-certifies each bag",
              file=sys.stderr)
        return 2
    from .batch import Task, case_files, file_fingerprint, recertify_task

    runner = f"{recertify_task.__module__}:{recertify_task.__name__}"
    tasks = []
    for i, bag in enumerate(_expand(args.bag, "analyze")):
        opts = {"bag": _absolute(bag), "params": _absolute(args.params), "initial": args.initial,
                "namespace": args.namespace}
        tasks.append(Task(i, bag, "recertify", runner, opts, file_fingerprint({**opts, **case_files(opts["params"])})))
    return _run_batch(args, tasks, "analyze", "SAME")


def _check_inputs(args: argparse.Namespace) -> tuple[Any, Any, Any, Any, Any]:
    """(robot, controller, tracker params, trajectory object, AtRest start) of ``check``'s
    arguments; SystemExit(2) with a one-line error for bad input."""
    from .forecast import AtRest, load_plan
    from .params import ParamsError, load_controller, load_robot, load_tracker, parse_configuration

    case = _load(args.params)
    try:
        robot = load_robot(args.robot) if args.robot else case.robot
        controller = load_controller(args.controller) if args.controller else case.controller
        tracker = load_tracker(args.tracker) if args.tracker else case.tracker
        path = args.trajectory or case.trajectory.path
        trajectory, state = load_plan(path, robot.n_cables, robot)
        configuration: tuple[int, ...] | None = state.configuration
        if args.configuration is not None:
            configuration = (None if args.configuration.lower() == "none"
                             else parse_configuration(args.configuration, robot.n_cables))
    except (ParamsError, ValueError) as err:
        print(f"cdpr-monitor check: {err}", file=sys.stderr)
        raise SystemExit(2) from None
    return robot, controller, tracker, trajectory, AtRest(configuration, state.extra_length)


def _round_down(x: float, digits: int = 9) -> str:
    """``x`` to ``digits`` significant digits, rounded down from its exact value."""
    from decimal import ROUND_FLOOR, Context

    return f"{Context(prec=digits, rounding=ROUND_FLOOR).create_decimal(x):g}"


def _inward(lo: float, hi: float, decimals: int = 6) -> str:
    """``[lo, hi]`` (s) to ``decimals`` decimals rounded inward (a range on which a bound holds)."""
    from decimal import ROUND_CEILING, ROUND_FLOOR, Decimal

    q = Decimal(1).scaleb(-decimals)
    a, b = Decimal(lo).quantize(q, rounding=ROUND_CEILING), Decimal(hi).quantize(q, rounding=ROUND_FLOOR)
    return f"[{a:f}, {b:f}]" if a <= b else f"[{lo!r}, {hi!r}]"


def _check(args: argparse.Namespace) -> int:
    if _is_batch(args, args.trajectory):
        return _run_batch(args, _check_tasks(args), "check", "CERTIFIED")
    args.trajectory = args.trajectory[0] if args.trajectory else None
    from .forecast import ForecastError, Outcome, check_trajectory, forecast_dict, plan_duration
    from .model import Model
    from .params import configuration_label
    from .report import change_line, configuration_table
    from .tracker import TrackerSettings

    robot, controller, tracker, trajectory, start = _check_inputs(args)
    try:
        model = Model.from_params(robot)
        duration = plan_duration(trajectory) if args.duration is None else args.duration
        show = _progress(sys.stderr.isatty(), duration)
        t0 = time.perf_counter()

        def progress(t: float) -> None:
            if show is not None:
                show(t, max(time.perf_counter() - t0, 1e-9))

        f = check_trajectory(model, controller, TrackerSettings.from_params(tracker, args.backend), trajectory,
                             start, duration, progress=progress if show is not None else None)
    except ForecastError as err:
        print(f"cdpr-monitor check: {err}", file=sys.stderr)
        return 2
    wall = time.perf_counter() - t0
    if show is not None:
        print(file=sys.stderr)
    code = 0 if f.verdict.outcome == Outcome.CERTIFIED else 1
    if args.json:
        obj = forecast_dict(f)
        obj["wall_seconds"] = wall
        json.dump(obj, sys.stdout, indent=2)
        print()
        return code
    print(configuration_table(configuration_label(f.initial) if f.initial else None,
                              [(c.event.t_lower, configuration_label(c.event.after) if c.event.after else None)
                               for c in f.changes]))
    print()
    print("Certified event-time enclosures:")
    for c in f.changes:
        d = event_dict(c.event)
        print(change_line(c.event.t_lower, c.event.t_upper, d["from"], d["to"], d["cause"], d["cable"],
                          c.event.certified, c.event.reason, d["became_taut"], d["became_slack"]))
    if f.declared_start is not None and not f.declared_start.proved:
        print(f"Declared start: {f.declared_start.reason}")
    from .interval import format_enclosure

    for s in f.short_stretches:
        print(f"Fewer than 6 taut cables: {configuration_label(s.configuration)} from "
              f"{format_enclosure(s.start_lower, s.start_upper)} to {format_enclosure(s.end_lower, s.end_upper)} s"
              + ("" if s.certified else " (NOT certified)"))
    scope = "" if code == 0 else " (over the certified segments only: the plan is not certified)"
    print(f"Smallest certified lower bounds per cable{scope}:")
    print("  cable  tension (N)       at t (s)                 slack margin (m)  at t (s)")
    for e in f.cables:
        def cell(x: float | None, r: tuple[float, float] | None) -> str:
            # the bound rounded down, its time range rounded inward: the printed claim holds
            return f"{'-':<17} {'':<24}" if x is None or r is None else f"{_round_down(x):<17} {_inward(*r):<24}"

        print(f"  {e.cable + 1:<5}  {cell(e.tension_lower, e.tension_time)} {cell(e.margin_lower, e.margin_time)}")
    counts = ", ".join(f"{k} {v}" for k, v in f.status_counts)
    print(f"Segments: {counts}")
    v = f.verdict
    if v.outcome == Outcome.CERTIFIED:
        print(f"Verdict: CERTIFIED: every segment of [0, {f.checked:.6g}] s certified "
              f"({f.segments} segments, {wall:.2f} s wall)")
    elif v.outcome == Outcome.QUASI_STATIC_END:
        print(f"Verdict: QUASI_STATIC_END in {format_enclosure(v.t_start, v.t_end)} s: {v.reason}")
    else:
        where = f"segment {v.sequence} [{v.t_start:.6f}, {v.t_end:.6f}] s" if v.sequence is not None else \
            f"change at {format_enclosure(v.t_start, v.t_end)} s"
        print(f"Verdict: {v.outcome.name}: first at {where} {v.status.name}: {v.reason} "
              f"({v.uncertified_segments} segments not certified)")
    return code


def main(argv: Sequence[str] | None = None) -> int:
    """``cdpr-monitor``: run a command; returns the exit code (2 for bad input)."""
    args_list = list(sys.argv[1:] if argv is None else argv)
    if args_list[:1] == ["analyze"]:
        batch = _analyze_batch(args_list[1:])  # several bags: a batch of --recertify
        if batch is not None:
            return batch
        # analyze owns its options (argparse.REMAINDER would miss a leading one)
        from .analysis import main as analysis_main

        return int(analysis_main(args_list[1:]))
    parser = build_parser()
    args = parser.parse_args(args_list)
    if args.version:
        from cdpr_monitor import __version__

        print(__version__)
        return 0
    if args.command is None:
        parser.print_help()
        return 0
    if args.command == "track":
        return _track(args)
    if args.command == "bench":
        return _bench(args)
    if args.command == "acquire":
        return _acquire(args)
    if args.command == "plan-slack":
        return _plan_slack(args)
    if args.command == "check":
        return _check(args)
    parser.error(f"unknown command {args.command!r}")
    return 2


def analyze_main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``analyze`` executable: same as ``cdpr-monitor analyze``."""
    return main(["analyze", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":
    sys.exit(main())
