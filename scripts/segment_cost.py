"""The costliest segments of a case: CPU per segment and certifications, with the changes in them.

    taskset -c 0 .venv/bin/cdpr-python scripts/segment_cost.py [--params CASE.yaml] [--duration 3] [--top 8] [--busy 15]

Tracks the case's first ``--duration`` simulated seconds offline (``runner.run_case``, the compiled
kernel, after one warm-up run), then prints the plain segments' median and 99th-percentile time and
the ``--top`` costliest segments: sequence, time, certifications (``SegmentReport.work``), the
configuration changes located in them; and how many segments took more than ``--busy``
certifications (those that hold a change, or a failed pose test) and how many they took in all,
the most in one.  What a live certifier falls behind by at those segments
(docs/performance.md, "Node suite").  Times are wall (``time.perf_counter``) per ``Tracker.process``.
"""

from __future__ import annotations

import argparse

import numpy as np

from cdpr_monitor import params, runner
from cdpr_monitor.params import configuration_label


def main() -> None:
    """Track the case and print its costliest segments."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--params", default="params/paper_case.yaml", help="case file (default: the paper's circle)")
    p.add_argument("--duration", type=float, default=3.0, help="simulated s (default 3)")
    p.add_argument("--top", type=int, default=8, help="segments listed (default 8)")
    p.add_argument("--busy", type=int, default=15, help="segments counted above this many certifications (default 15)")
    a = p.parse_args()
    case = params.load_case(a.params)
    runner.run_case(case, min(a.duration, 0.2))  # warm-up: kernel loaded, first calls made
    res = runner.run_case(case, a.duration, keep=True)
    ms = np.asarray(res.latencies) * 1e3
    print(f"{a.params}, {a.duration:g} s: {len(ms)} segments, {res.certifications} certifications, "
          f"{len(res.events)} changes; per segment p50 {np.percentile(ms, 50):.3f} ms, "
          f"p99 {np.percentile(ms, 99):.3f} ms, max {ms.max():.2f} ms")
    work = [rep.work for rep in res.reports]
    busy = [w for w in work if w > a.busy]
    print(f"  segments with more than {a.busy} certifications: {len(busy)}, {sum(busy)} certifications; "
          f"the most in one segment: {max(work)}")
    for i in np.argsort(-ms)[: a.top]:
        rep = res.reports[i]
        changes = ", ".join(
            f"{configuration_label(e.before)} -> {configuration_label(e.after) if e.after else '?'} "
            f"at {e.t_lower:.7f} s" for e in rep.events
        )
        print(f"  segment {rep.sequence} [{rep.t_start:.3f}, {rep.t_end:.3f}] s: {ms[i]:.2f} ms, "
              f"{rep.work} certifications" + (f"; {changes}" if changes else ""))


if __name__ == "__main__":
    main()
