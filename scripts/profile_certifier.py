#!/usr/bin/env python3
"""Per-call cost of certify_configuration: numpy reference vs compiled kernel (fastcert).

Runs the paper's case for --segments winch segments with the tracker, records every
6-cable certify_configuration call the tracker makes (configuration, time interval,
guess), then replays the same calls through the reference and through
fastcert.certify_configuration_fast and prints the per-call times (best of --repeat
passes, CPU time of this process, so other load on the machine matters less), the
status agreement, and the tracker's wall time per segment with each.

    source .venv/bin/cdpr-env && python scripts/profile_certifier.py [--segments 130]
"""

from __future__ import annotations

import argparse
import time
from collections import Counter

import numpy as np

from cdpr_monitor import certify, fastcert, runner, tracker
from cdpr_monitor.params import load_case

reference = certify.certify_configuration_reference


def record(n_segments: int, fast: bool) -> tuple[list, list, float]:
    """Track n_segments; returns (segments, calls, CPU seconds of the tracking)."""
    setup = runner.build(load_case())
    impl = fastcert.certify_configuration_fast if fast else reference
    calls: list = []

    def rec(model, data, taut, seg, s_lo, s_hi, guess, inflation=2.0, method="gauss", validate=True,  # type: ignore[no-untyped-def]
            near_taut=0.0, backend="compiled"):  # the backend is `fast`'s
        if len(taut) == 6:
            calls.append((seg, taut, s_lo, s_hi, np.array(guess, dtype=np.float64), inflation, method, near_taut))
        if validate:
            seg.check(model.n_cables)
        return impl(model, data, taut, seg, s_lo, s_hi, guess, inflation, method, near_taut=near_taut)

    # the tracker calls the compiled front end directly for 1-6 cables, certify_configuration otherwise
    orig, orig_fast = tracker.certify_configuration, tracker.certify_configuration_fast
    tracker.certify_configuration = rec  # type: ignore[assignment]
    tracker.certify_configuration_fast = rec  # type: ignore[assignment]
    segs = []
    try:
        t0 = time.process_time()
        for _ in range(n_segments):
            seg = setup.controller.next_segment()
            setup.tracker.process(seg)
            segs.append(seg)
        cpu = time.process_time() - t0
    finally:
        tracker.certify_configuration = orig  # type: ignore[assignment]
        tracker.certify_configuration_fast = orig_fast  # type: ignore[assignment]
    return segs, calls, cpu


def replay(fn, model, calls, repeat: int, **kw) -> tuple[float, list]:  # type: ignore[no-untyped-def]
    best = np.inf
    out: list = []
    for _ in range(repeat):
        data = certify.Data(model)
        out = []
        t0 = time.process_time()
        for seg, taut, s_lo, s_hi, guess, inflation, method, near_taut in calls:
            out.append(fn(model, data, taut, seg, s_lo, s_hi, guess, inflation, method, near_taut=near_taut, **kw))
        best = min(best, time.process_time() - t0)
    return best / len(calls) * 1e6, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--segments", type=int, default=130, help="winch segments to track (1 ms each)")
    ap.add_argument("--repeat", type=int, default=3, help="replay passes (best is printed)")
    args = ap.parse_args()

    t0 = time.perf_counter()
    fastcert.warm_up()
    print(f"kernel ready (compiled or loaded from the numba cache) in {time.perf_counter() - t0:.2f} s")

    segs, calls, cpu_ref = record(args.segments, fast=False)
    _, calls_fast, cpu_fast = record(args.segments, fast=True)
    model = runner.build(load_case()).model
    print(f"{len(segs)} segments, {len(calls)} six-cable certify calls by the tracker "
          f"({len(calls) / len(segs):.1f} per segment)")
    us_ref, v_ref = replay(reference, model, calls, args.repeat)
    # as the tracker calls it (segment validated once per segment, not per call), and
    # with the per-call WinchSegment.check that the reference always makes
    us_fast, v_fast = replay(fastcert.certify_configuration_fast, model, calls, max(args.repeat, 5), validate=False)
    us_fast_v, _ = replay(fastcert.certify_configuration_fast, model, calls, max(args.repeat, 5), validate=True)
    same = sum(a.status == b.status for a, b in zip(v_ref, v_fast))
    statuses = Counter(v.status.name for v in v_ref)
    print(f"statuses (reference): {dict(statuses)}; fast agrees on {same}/{len(calls)}")
    print(f"reference certify_configuration: {us_ref:9.1f} us per call")
    print(f"fast      certify_configuration: {us_fast:9.1f} us per call   speed-up {us_ref / us_fast:5.1f}x "
          "(validate=False, as the tracker calls it)")
    print(f"fast      certify_configuration: {us_fast_v:9.1f} us per call   speed-up {us_ref / us_fast_v:5.1f}x "
          "(validate=True: WinchSegment.check on every call, as the reference)")
    print(f"tracker CPU per 1 ms segment: reference {cpu_ref / len(segs) * 1e3:.2f} ms, "
          f"fast {cpu_fast / len(segs) * 1e3:.2f} ms ({len(calls_fast)} calls)")


if __name__ == "__main__":
    main()
