"""How close the suite's publishers come to the continuity rule's rounding allowance, and what the
stream check costs per segment (ROS-free).

    .venv/bin/cdpr-python scripts/continuity_margins.py [--seconds 20] [--rest 5]

For the paper circle (then ``--rest`` s at rest), the high-gain circle and joint_input's exact
pass-through of the circle (``bounds`` false, unquantised encoders, ns stamps), prints over all
consecutive segment pairs the largest distance of the next start (lengths and velocities) from
the outward-rounded enclosure of the previous model end, the largest difference from the float
model end, and the largest time difference, each as a fraction of its allowance
(:func:`cdpr_monitor.stream.rounding_allowances`; 1 = at the limit, the float fast path accepts
up to 0.5), the allowances' sizes, and the best time per segment of ``StreamMonitor.accept``.
"""

from __future__ import annotations

import argparse
import itertools
import math
import pathlib
import time
from typing import Any

import numpy as np

from cdpr_monitor import joint_input as ji
from cdpr_monitor import params, runner
from cdpr_monitor.stream import Plausibility, StreamMonitor, rounding_allowances
from cdpr_monitor.winch import WinchSegment, length_enclosure, velocity_enclosure


def _ratio(num: np.ndarray, den: np.ndarray) -> float:
    safe = np.where(den > 0, den, 1.0)
    return float(np.max(np.where(den > 0, num / safe, np.where(num > 0, np.inf, 0.0))))


def figures(segs: list[WinchSegment]) -> dict[str, float]:
    """The largest fractions of the allowances and the largest allowances over the pairs."""
    out = {"enclosure": 0.0, "float": 0.0, "time": 0.0, "length_allowance": 0.0, "velocity_allowance": 0.0,
           "time_allowance": 0.0}
    for a, b in itertools.pairwise(segs):
        d_t, r_allow, v_allow = rounding_allowances(a)
        out["time"] = max(out["time"], abs(b.start - a.end) / d_t)
        dt = a.duration
        for enc, value, fl, allow in ((length_enclosure(a, dt, dt), b.length, a.length_at(dt), r_allow),
                                      (velocity_enclosure(a, dt, dt), b.velocity, a.velocity_at(dt), v_allow)):
            al = np.asarray(allow)
            dist = np.maximum(0.0, np.maximum(enc.lo - value, value - enc.hi))
            out["enclosure"] = max(out["enclosure"], _ratio(dist, al))
            out["float"] = max(out["float"], _ratio(np.abs(value - fl), al))
        out["length_allowance"] = max(out["length_allowance"], max(r_allow))
        out["velocity_allowance"] = max(out["velocity_allowance"], max(v_allow))
        out["time_allowance"] = max(out["time_allowance"], d_t)
    return out


def pass_through(segs: list[WinchSegment], per: int) -> list[WinchSegment]:
    """joint_input's exact segments of what winch_sim publishes with ``output standard``."""
    n = segs[0].length.size
    sim = ji.JointInputSettings.create([f"winch_{i + 1}" for i in range(n)], segs[0].time_constant,
                                       length_scale=0.0625, length_offset=0.0, counts_per_revolution=0.0,
                                       bounds=False)
    conv = ji.JointStateConverter(sim)
    out = []
    for k, seg in enumerate(segs):
        enc = ji.encode(sim, seg.length, seg.velocity, seg.commanded)
        if k % per == 0:
            conv.command(enc.command.tolist())
        o = conv.joint_state(max(0, math.floor(seg.start * 1e9 + 0.5)), list(sim.joints), enc.position.tolist(),
                             enc.velocity.tolist())
        if o.segment is not None:
            out.append(o.segment)
    return out


def cost(case: Any, segs: list[WinchSegment], repeat: int = 3) -> tuple[float, int]:
    """Best time per segment of StreamMonitor.accept (s) and how many it accepted."""
    best, accepted = math.inf, 0
    for _ in range(repeat):
        mon = StreamMonitor(case.robot.n_cables, Plausibility.of_robot(case.robot))
        t0 = time.perf_counter()
        for s in segs:
            mon.accept(s)
        best = min(best, (time.perf_counter() - t0) / len(segs))
        accepted = mon.accepted
    return best, accepted


def main() -> None:
    """Print the figures of the three streams."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=20.0, help="simulated s of the circle")
    ap.add_argument("--rest", type=float, default=5.0, help="simulated s at rest after the paper circle")
    args = ap.parse_args()
    paper = params.load_case()
    high = params.load_case(str(pathlib.Path(__file__).resolve().parents[1] / "params" / "case_paper_high_gain.yaml"))
    setup = runner.build(paper)
    circle = list(setup.controller.segments(args.seconds + args.rest))
    streams = [
        (f"paper circle {args.seconds:g} s + {args.rest:g} s rest", paper, circle),
        (f"high-gain circle {args.seconds:g} s", high, list(runner.build(high).controller.segments(args.seconds))),
        (f"joint_input exact pass-through {args.seconds:g} s", paper,
         pass_through(circle[: round(args.seconds / setup.controller.inner_period) + 1],
                      setup.controller.inner_per_outer)),
    ]
    for name, case, segs in streams:
        f = figures(segs)
        per, accepted = cost(case, segs)
        print(f"{name}: {len(segs)} segments, {accepted} accepted; of the allowance: enclosure {f['enclosure']:.3g}, "
              f"float {f['float']:.3g}, time {f['time']:.3g}; largest allowances {f['length_allowance']:.2g} m, "
              f"{f['velocity_allowance']:.2g} m/s, {f['time_allowance']:.2g} s; accept {per * 1e6:.1f} us/segment")


if __name__ == "__main__":
    main()
