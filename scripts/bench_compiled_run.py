#!/usr/bin/env python3
"""CPU real-time factor of offline runs with and without the compiled run of segments.

    source .venv/bin/cdpr-env && taskset -c 0 python scripts/bench_compiled_run.py --rounds 5

Runs each case (``runner.run_case``, as ``cdpr-monitor track`` and ``bench`` do) alternately with
``compiled_run=False`` (one ``Tracker.process`` per segment) and ``compiled_run=True``
(``Tracker.process_run`` per outer-loop period), ``--rounds`` times each, in one process after
loading the compiled code, and prints the best and median CPU real-time factor of both and their
ratio.  Both give the same certificates (``test/lib/test_fastrun.py``); the alternation keeps the
comparison fair on a machine whose speed per core drifts.  Figures, not a test.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from cdpr_monitor import fastcert, fastrun
from cdpr_monitor.params import load_case
from cdpr_monitor.runner import run_case

PARAMS = Path(__file__).resolve().parent.parent / "params"
#: case file, seconds, measurement bounds (LE, VE, SPREAD) or None
CASES = (
    ("paper_case.yaml", 20.0, None),
    ("case_paper_high_gain.yaml", 20.0, None),
    ("case_ring12.yaml", 2.0, None),
    ("case_ring12.yaml", 20.0, None),
    ("paper_case.yaml", 20.0, (1e-9, 2e-6, 0.05)),
    ("case_pick_place.yaml", 20.0, None),
    ("case_caspr_cogiro.yaml", 20.0, None),
)


def main() -> None:
    """Print the figures of every case."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=5, help="runs of each case per mode, alternating (default 5)")
    args = ap.parse_args()
    fastcert.warm_up()
    fastrun.warm_up()
    for name, duration, bounds in CASES:
        case = load_case(PARAMS / name)
        run_case(case, 0.05, bounds=bounds)
        cpu: dict[bool, list[float]] = {False: [], True: []}
        for _ in range(args.rounds):
            for compiled in (False, True):
                c0 = time.process_time()
                run_case(case, duration, compiled_run=compiled, bounds=bounds)
                cpu[compiled].append(time.process_time() - c0)
        label = f"{name} {duration:g} s" + (f" bounds {','.join(f'{b:g}' for b in bounds)}" if bounds else "")
        per, run = cpu[False], cpu[True]
        print(f"{label}: per segment RTF best {duration / min(per):.1f}, median {duration / statistics.median(per):.1f}; "
              f"compiled run best {duration / min(run):.1f}, median {duration / statistics.median(run):.1f}; "
              f"x{min(per) / min(run):.2f} (bests), x{statistics.median(per) / statistics.median(run):.2f} (medians)")


if __name__ == "__main__":
    main()
