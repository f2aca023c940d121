#!/usr/bin/env python3
"""The distribution of certifications per segment (the tracker's work, ``SegmentReport.work``).

The default of the work bound ``max_certifications`` (params/tracker.yaml) is chosen from these
figures (docs/performance.md, "The work bound").  Each source is tracked with the bound raised to
``--cap`` so that the distribution is not cut at the default: the paper's 20 s circle, the
high-gain circle (params/case_paper_high_gain.yaml, its whole trajectory) and the runs of the
soundness sweep for the given seeds (``python -m cdpr_tools.sweep --seed S --trajectories N
--duration D``: the same trajectories, the tracker alone, no float checks).  Prints, per source
and over all, the segment count, percentiles, the maximum, the segments above some bounds and
where the largest ones are.

Usage (env sourced)::

    python scripts/work_distribution.py                     # paper, high gain, seeds 36 40 1 2 3
    python scripts/work_distribution.py --seeds 36 40 --cap 50000 --json
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

import numpy as np

from cdpr_monitor import params, runner
from cdpr_monitor.tracker import TrackerSettings
from cdpr_tools import sweep

BOUNDS = (200, 500, 1000, 2000, 5000)
PERCENTILES = (50.0, 90.0, 99.0, 99.9, 99.99)


def _case_works(path: Path, cap: int) -> tuple[list[int], list[str]]:
    case = params.load_case(path)
    case = dataclasses.replace(case, tracker=dataclasses.replace(case.tracker, max_certifications=cap))
    res = runner.run_case(case, case.trajectory.duration, keep=True)
    works = [r.work for r in res.reports]
    where = [f"{case.name} segment {r.sequence} (t = {r.t_start:.3f} s)" for r in res.reports]
    return works, where


def _sweep_works(seed: int, n: int, duration: float, cap: int) -> tuple[list[int], list[str]]:
    rng = np.random.default_rng(seed)
    robots = [params.default_params_dir() / "cogiro.yaml", params.default_params_dir() / "robot_6cable.yaml"]
    settings = TrackerSettings.from_params(params.load_tracker(params.default_params_dir() / "tracker.yaml"))
    settings = dataclasses.replace(settings, max_certifications=cap)
    works: list[int] = []
    where: list[str] = []
    for i in range(n):
        spec = sweep.random_spec(i, rng, robots[i % len(robots)], duration)
        _, ctl, trk, _ = sweep.start_run(spec, settings)
        for _ in range(round(duration / spec.inner_period)):
            seg = ctl.next_segment()
            works.append(trk.process(seg).work)
            where.append(f"seed {seed} run {i} segment {seg.sequence} (t = {seg.start:.3f} s)")
    return works, where


def summary(name: str, works: list[int], where: list[str], top: int) -> dict[str, object]:
    """Figures of one source: count, percentiles, max, segments above each of BOUNDS, the largest."""
    w = np.asarray(works)
    order = np.argsort(-w, kind="stable")[:top]
    return {
        "source": name,
        "segments": int(w.size),
        "percentiles": {f"p{p:g}": float(np.percentile(w, p)) for p in PERCENTILES},
        "max": int(w.max()),
        "above": {str(b): int(np.sum(w > b)) for b in BOUNDS},
        "largest": [(int(w[k]), where[k]) for k in order],
    }


def main(argv: list[str] | None = None) -> int:
    """Measure and print (see the module doc); returns the exit code."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cap", type=int, default=20000, help="work bound while measuring (default 20000)")
    ap.add_argument("--seeds", type=int, nargs="*", default=[36, 40, 1, 2, 3], help="sweep seeds")
    ap.add_argument("--trajectories", type=int, default=10, help="sweep runs per seed (default 10)")
    ap.add_argument("--duration", type=float, default=0.5, help="simulated s per sweep run (default 0.5)")
    ap.add_argument("--no-cases", action="store_true", help="skip the paper and high-gain circles")
    ap.add_argument("--top", type=int, default=5, help="largest segments listed per source")
    ap.add_argument("--json", action="store_true", help="one JSON object instead of the table")
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    sources: list[tuple[str, list[int], list[str]]] = []
    if not a.no_cases:
        for name in ("paper_case.yaml", "case_paper_high_gain.yaml"):
            sources.append((name, *_case_works(params.default_params_dir() / name, a.cap)))
    for seed in a.seeds:
        sources.append((f"sweep seed {seed} ({a.trajectories} x {a.duration:g} s)",
                        *_sweep_works(seed, a.trajectories, a.duration, a.cap)))
    rows = [summary(n, w, where, a.top) for n, w, where in sources]
    rows.append(summary("all", [x for _, w, _ in sources for x in w], [x for _, _, wh in sources for x in wh], a.top))
    if a.json:
        json.dump({"cap": a.cap, "sources": rows, "wall_s": time.perf_counter() - t0}, sys.stdout, indent=2)
        print()
        return 0
    head = ("".join(f"{k:>9}" for k in rows[0]["percentiles"]) + f"{'max':>7}"  # type: ignore[attr-defined]
            + "".join(f"{'>' + str(b):>7}" for b in BOUNDS))
    print(f"certifications per segment (work bound raised to {a.cap} while measuring)")
    print(f"{'source':44}{'segments':>9}" + head)
    for r in rows:
        pct = "".join(f"{v:9.0f}" for v in r["percentiles"].values())  # type: ignore[attr-defined]
        above = "".join(f"{v:7d}" for v in r["above"].values())  # type: ignore[attr-defined]
        print(f"{r['source']:44}{r['segments']:9d}{pct}{r['max']:7d}{above}")
    print("largest:")
    for r in rows[-1]["largest"]:  # type: ignore[attr-defined]
        print(f"  {r[0]:6d}  {r[1]}")
    print(f"({time.perf_counter() - t0:.1f} s wall)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
