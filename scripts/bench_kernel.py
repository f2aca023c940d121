#!/usr/bin/env python3
"""The compiled certification kernel alone: its recorded calls replayed, timed and hashed.

    source .venv/bin/cdpr-env && python scripts/bench_kernel.py record calls.pkl [--duration 20]
    source .venv/bin/cdpr-env && python scripts/bench_kernel.py replay calls.pkl [--repeat 5]

``record`` tracks three runs (the paper's 20 s circle, the high-gain circle with 5-cable
stretches, the 12-cable ring) and keeps every call of ``fastcert._kernel`` the tracker makes
(its arguments, copied).  ``replay`` calls ``fastcert._kernel`` on each recorded call again,
``--repeat`` times, and prints per run: the calls, the best CPU time (``time.process_time``)
and wall time per call over the repeats (us), and a SHA-256 of every output (codes, out and the
preconditioner written) as exact bits.  The same recording replayed by two versions of the
kernel: equal hashes mean bit-identical results on every call; the times compare the kernel
alone (no tracker, front end or winch simulation).  Figures, not a test.
"""

from __future__ import annotations

import argparse
import hashlib
import pickle
import time
from pathlib import Path
from typing import Any

import numpy as np

from cdpr_monitor import fastcert, runner
from cdpr_monitor.params import load_case

PARAMS = Path(__file__).resolve().parent.parent / "params"
RUNS = (
    ("paper_circle", "paper_case.yaml"),
    ("paper_circle_high_gain", "case_paper_high_gain.yaml"),
    ("ring12", "case_ring12.yaml"),
)


def record(duration: float) -> dict[str, list[tuple[Any, ...]]]:
    """Every ``_kernel`` call of each run of :data:`RUNS` over ``duration`` simulated seconds."""
    kernel = fastcert._kernel
    out: dict[str, list[tuple[Any, ...]]] = {}
    for name, case_file in RUNS:
        calls: list[tuple[Any, ...]] = []

        def rec(*args: Any, calls: list[tuple[Any, ...]] = calls) -> Any:
            calls.append(tuple(a.copy() if isinstance(a, np.ndarray) else a for a in args))
            return kernel(*args)

        st = runner.build(load_case(PARAMS / case_file))
        fastcert._kernel = rec
        try:
            for seg in st.controller.segments(duration):
                st.tracker.process(seg)
        finally:
            fastcert._kernel = kernel
        out[name] = calls
    return out


def replay(calls: list[tuple[Any, ...]], repeat: int, model_pack: np.ndarray) -> tuple[float, float, str]:
    """(best CPU us per call, best wall us per call, SHA-256 of every output); the model's
    packed array is the replaying version's own (``model_pack``: its layout may differ from
    the recording version's)."""
    kernel = fastcert._kernel
    best_cpu = best_wall = float("inf")
    digest = ""
    for r in range(repeat):
        h = hashlib.sha256()
        args = [(model_pack, *(a.copy() if isinstance(a, np.ndarray) else a for a in c[1:])) for c in calls]
        c0 = time.process_time()
        w0 = time.perf_counter()
        results = [kernel(*a) for a in args]
        w1 = time.perf_counter()
        c1 = time.process_time()
        best_cpu = min(best_cpu, (c1 - c0) / max(1, len(calls)))
        best_wall = min(best_wall, (w1 - w0) / max(1, len(calls)))
        if r == 0:
            for a, (codes, o) in zip(args, results, strict=True):
                h.update(codes.tobytes())
                h.update(o.tobytes())
                if codes[fastcert.C_Y_WRITTEN]:
                    h.update(a[11].tobytes())
            digest = h.hexdigest()
    return 1e6 * best_cpu, 1e6 * best_wall, digest


def main() -> int:
    """Record or replay (the module docstring)."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("action", choices=("record", "replay"))
    p.add_argument("file", help="the recording (pickle)")
    p.add_argument("--duration", type=float, default=20.0, help="record: simulated s per run (20)")
    p.add_argument("--repeat", type=int, default=5, help="replay: passes, best kept (5)")
    a = p.parse_args()
    if a.action == "record":
        rec = record(a.duration)
        with open(a.file, "wb") as f:
            pickle.dump(rec, f, protocol=pickle.HIGHEST_PROTOCOL)
        for name, calls in rec.items():
            print(f"{name}: {len(calls)} calls")
        return 0
    with open(a.file, "rb") as f:
        rec = pickle.load(f)
    fastcert.warm_up()
    cases = dict(RUNS)
    for name, calls in rec.items():
        pack = fastcert.pack_model(runner.build(load_case(PARAMS / cases[name])).model)
        cpu, wall, digest = replay(calls, a.repeat, pack)
        print(f"{name:24s} calls {len(calls):6d}  CPU {cpu:7.2f} us/call  wall {wall:7.2f} us/call  {digest[:16]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
