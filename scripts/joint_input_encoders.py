"""What encoder resolution certifies the paper case through joint_input (offline, no DDS).

    .venv/bin/cdpr-python scripts/joint_input_encoders.py [--duration 0.2] [--bits 12 16 20 24] [--spread 0.1]

The paper case's winches are encoded as a ros2_control robot publishes them (a drum radius of
0.0625 m, positions truncated to whole encoder counts, exact velocities, a command per outer-loop
update), converted by ``cdpr_monitor.joint_input`` with a time-constant range of +- spread, and
certified by the tracker; prints, per resolution, the length error per count, the segments per
status and the configuration changes (certified or not) against the exact run's.
"""

from __future__ import annotations

import argparse
import math
from collections import Counter

from cdpr_monitor import joint_input as ji
from cdpr_monitor import params, runner
from cdpr_monitor.params import configuration_label


def main() -> None:
    """Print one block per encoder resolution."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=0.2, help="simulated seconds of the circle")
    ap.add_argument("--bits", type=int, nargs="+", default=[12, 16, 20, 24], help="encoder bits per revolution")
    ap.add_argument("--spread", type=float, default=0.1, help="time-constant range: t_a (1 +- spread)")
    args = ap.parse_args()
    case = params.load_case(None)
    exact = runner.build(case)
    truth = list(exact.controller.segments(args.duration + exact.controller.inner_period))
    events = [e for s in truth[:-1] for e in exact.tracker.process(s).events]
    t_a = exact.controller.time_constant
    print(f"exact run: {len(truth) - 1} segments, changes " + ", ".join(
        f"[{e.t_lower:.7f}, {e.t_upper:.7f}] -> {configuration_label(e.after)}" for e in events))
    for bits in args.bits:
        st = ji.JointInputSettings.create(
            [f"winch_{i + 1}" for i in range(exact.model.n_cables)], t_a, length_scale=0.0625,
            counts_per_revolution=2.0**bits,
            time_constant_range=(t_a * (1 - args.spread), t_a * (1 + args.spread)) if args.spread else None)
        conv = ji.JointStateConverter(st)
        tracker = runner.build(case).tracker
        status: Counter[str] = Counter()
        changes = []
        for k, s in enumerate(truth):
            e = ji.encode(st, s.length, s.velocity, s.commanded)
            if k % exact.controller.inner_per_outer == 0:
                conv.command(e.command.tolist())
            out = conv.joint_state(k * 1_000_000, st.joints, e.position.tolist(), e.velocity.tolist())
            if out.segment is None:  # the first sample (its segment ends at the next one)
                continue
            rep = tracker.process(out.segment)
            status[rep.status.name] += 1
            changes += rep.events
        per_count = 0.0625 * 2 * math.pi / 2.0**bits
        print(f"{bits}-bit encoder ({per_count:.2e} m per count), t_a +- {args.spread:.0%}: "
              + ", ".join(f"{k} {v}" for k, v in sorted(status.items())))
        for c in changes:
            print(f"    [{c.t_lower:.7f}, {c.t_upper:.7f}] -> {configuration_label(c.after) if c.after else '?'} "
                  f"{c.cause.name} {'certified' if c.certified else 'not certified'}")


if __name__ == "__main__":
    main()
