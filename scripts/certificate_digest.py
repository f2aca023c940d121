#!/usr/bin/env python3
"""A digest of every certificate of a few runs: evidence that a change kept them bit for bit.

    source .venv/bin/cdpr-env && python scripts/certificate_digest.py [--duration 20] > digest.txt

For each run (the paper's 20 s circle, the high-gain circle with 5-cable stretches, the
pick-and-place waypoints, the CASPR CoGiRo trajectory, the paper case as measurements with
bounds, and the 5 s waypoint plan with holds of scripts/bench_forecast.py from rest) it tracks
every segment and hashes, per segment, the winch segment's packed floats and the report:
status, configuration, events (every field), reason, the verdict's time range, box, tensions,
margins, ``z`` and room, as the exact bits of every float (``float.hex``).  One line per run:
its name, segments, a SHA-256 of all of it, and the status counts.  Run it before and after a
change and compare the two outputs (``diff``): any difference in any float of any certificate,
or in the segments the controller produced, changes the hash.
"""

from __future__ import annotations

import argparse
import hashlib
import sys
from collections import Counter
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from cdpr_monitor import fastcert, runner
from cdpr_monitor.params import load_case
from cdpr_monitor.verdict import Status

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_forecast import five_second_plan

PARAMS = Path(__file__).resolve().parent.parent / "params"


def _bits(x: Any) -> str:
    """The exact bits of a value (floats as hex, arrays and tuples element by element)."""
    if x is None:
        return "None"
    if isinstance(x, float | np.floating):
        return float(x).hex()
    if isinstance(x, np.ndarray):
        return ",".join(float(v).hex() for v in np.asarray(x, dtype=np.float64).ravel())
    if hasattr(x, "lo") and hasattr(x, "hi"):  # an Interval
        return f"[{_bits(np.asarray(x.lo))}|{_bits(np.asarray(x.hi))}]"
    if isinstance(x, tuple | list):
        return "(" + ";".join(_bits(v) for v in x) + ")"
    return repr(x)


def _digest(pairs: Iterable[tuple[Any, Any]]) -> tuple[int, str, Counter[str]]:
    h = hashlib.sha256()
    n = 0
    counts: Counter[str] = Counter()
    for seg, rep in pairs:
        n += 1
        counts[Status(rep.status).name] += 1
        h.update(_bits(seg.packed).encode())
        h.update(_bits(tuple(rep)).encode())  # every field; the verdict and events are tuples too
    return n, h.hexdigest(), counts


def _tracked(case: Any, duration: float, bounds: tuple[float, float, float] | None = None) -> Iterable[tuple[Any, Any]]:
    setup = runner.build(case)
    for seg in setup.controller.segments(duration):
        if bounds is not None:
            seg = seg.with_bounds(*bounds)
        yield seg, setup.tracker.process(seg)


def _plan_from_rest(duration: float) -> Iterable[tuple[Any, Any]]:
    """The 5 s waypoint plan of bench_forecast from rest (the forecast's AtRest start)."""
    from cdpr_monitor import forecast
    from cdpr_monitor.controller import WinchController
    from cdpr_monitor.model import Model
    from cdpr_monitor.tracker import TrackerSettings

    case = load_case()
    model = Model.from_params(case.robot)
    settings = TrackerSettings.from_params(case.tracker)
    plan = five_second_plan()
    start = forecast.AtRest(case.initial_state.configuration, case.initial_state.extra_length)
    lengths, velocities, tracker = forecast._start(model, plan, start, settings)
    ctl = WinchController(model, case.controller, plan, lengths, velocities)
    for seg in ctl.segments(min(duration, 5.0)):
        yield seg, tracker.process(seg)


def main() -> None:
    """Print one digest line per run."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=20.0, help="simulated seconds per run (at most)")
    args = ap.parse_args()
    fastcert.warm_up()
    d = args.duration
    runs: list[tuple[str, Iterable[tuple[Any, Any]]]] = [
        ("paper circle", _tracked(load_case(PARAMS / "paper_case.yaml"), d)),
        ("high-gain circle (5-cable stretches)", _tracked(load_case(PARAMS / "case_paper_high_gain.yaml"), d)),
        ("pick-and-place waypoints", _tracked(load_case(PARAMS / "case_pick_place.yaml"), d)),
        ("CASPR CoGiRo trajectory", _tracked(load_case(PARAMS / "case_caspr_cogiro.yaml"), d)),
        ("paper circle as measurements (bounds 1e-9, 2e-6, 0.05)",
         _tracked(load_case(PARAMS / "paper_case.yaml"), min(d, 5.0), (1e-9, 2e-6, 0.05))),
        ("5 s waypoint plan with holds, from rest", _plan_from_rest(d)),
    ]
    for name, pairs in runs:
        n, digest, counts = _digest(pairs)
        print(f"{name}: {n} segments, sha256 {digest}, {dict(sorted(counts.items()))}", flush=True)


if __name__ == "__main__":
    main()
