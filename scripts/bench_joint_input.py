"""Cost of cdpr_monitor.joint_input per JointState sample (ROS-free: the conversion alone, no DDS).

    .venv/bin/cdpr-python scripts/bench_joint_input.py [--seconds 2] [--repeat 5]

Feeds the paper case's winch states, encoded as a ros2_control robot publishes them (20-bit
encoders, a command every outer-loop update), to a JointStateConverter with and without bounds
and prints the best time per sample of ``--repeat`` runs.
"""

from __future__ import annotations

import argparse
import time

from cdpr_monitor import joint_input as ji
from cdpr_monitor import params, runner


def main() -> None:
    """Print the time per sample with bounds on and off."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=2.0, help="simulated seconds of samples (1 kHz)")
    ap.add_argument("--repeat", type=int, default=5, help="runs; the best is printed")
    args = ap.parse_args()
    setup = runner.build(params.load_case(None))
    segs = list(setup.controller.segments(args.seconds + setup.controller.inner_period))
    n_outer = setup.controller.inner_per_outer
    joints = [f"winch_{i + 1}" for i in range(setup.model.n_cables)]
    for bounds in (True, False):
        st = ji.JointInputSettings.create(joints, setup.controller.time_constant, length_scale=0.0625,
                                          counts_per_revolution=2.0**20, bounds=bounds,
                                          time_constant_range=(0.0045, 0.0055) if bounds else None)
        samples = []
        for k, s in enumerate(segs):
            e = ji.encode(st, s.length, s.velocity, s.commanded)
            samples.append((k * 1_000_000, e.position.tolist(), e.velocity.tolist(),
                            e.command.tolist() if k % n_outer == 0 else None))
        best = float("inf")
        for _ in range(args.repeat):
            conv = ji.JointStateConverter(st)
            t0 = time.perf_counter()
            for ns, pos, vel, cmd in samples:
                if cmd is not None:
                    conv.command(cmd)
                conv.joint_state(ns, joints, pos, vel)
            best = min(best, (time.perf_counter() - t0) / len(samples))
        print(f"bounds {'on ' if bounds else 'off'}: {best * 1e6:6.1f} us per JointState sample "
              f"(best of {args.repeat} runs of {len(samples)} samples)")


if __name__ == "__main__":
    main()
