#!/usr/bin/env python3
"""CPU per tick of a 1 kHz pacing loop in a ROS process, by how it waits.

    source .venv/bin/cdpr-env && python scripts/bench_pacing.py [--ticks 4000] [--rounds 2]

Each way runs in a process of its own, ``--ticks`` ticks of 1 ms doing nothing else, and prints
the process's CPU (user + system, every thread) per tick between its 500th and its last:

- ``timer-events``: a node's 1 ms wall timer on ``rclpy.experimental.EventsExecutor``;
- ``timer-single``: the same on a ``SingleThreadedExecutor``;
- ``thread``: a thread waiting on a ``threading.Condition`` until each 1 ms deadline, beside an
  EventsExecutor spinning a node with a 50 ms timer (winch_sim's pacer since 2026-12-25);
- ``sleep``: a plain ``time.sleep`` to each deadline, no ROS (the floor).

CPU time, not wall time; this machine's speed per core moves by up to 1.5x within minutes, so the
ways alternate, round after round.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys

WAYS = ("timer-events", "timer-single", "thread", "sleep")

LOOP = r"""
import sys, threading, time
way, n = sys.argv[1], int(sys.argv[2])
first = 500
marks = []

def tick(k):
    if k in (first, n - 1):
        marks.append(time.process_time())

if way == "sleep":
    t0 = time.monotonic()
    for k in range(n):
        tick(k)
        d = t0 + k * 1e-3 - time.monotonic()
        if d > 0:
            time.sleep(d)
else:
    import rclpy
    from cdpr_monitor.nodes import common
    rclpy.init(args=["bench_pacing", "--ros-args", "--log-level", "warn"])
    node = rclpy.create_node("bench_pacing")
    if way.startswith("timer"):
        count = [0]
        def on_tick():
            tick(count[0])
            count[0] += 1
        common.wall_timer(node, 0.001, on_tick)
        kind = way.split("-")[1]
    else:
        common.wall_timer(node, 0.05, lambda: None)
        cond = threading.Condition()
        def pace():
            t0 = time.monotonic()
            with cond:
                for k in range(n):
                    tick(k)
                    d = t0 + k * 1e-3 - time.monotonic()
                    if d > 0:
                        cond.wait(d)
        threading.Thread(target=pace, daemon=True).start()
        kind = "events"
    executor = common.make_executor(kind, node.context)
    executor.add_node(node)
    while len(marks) < 2:
        executor.spin_once(timeout_sec=0.1)
print((marks[1] - marks[0]) / (n - 1 - first) * 1e6, flush=True)
"""


def main() -> int:
    """Run the rounds, print the table; returns the exit code."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ticks", type=int, default=4000, help="ticks per run (default 4000: 4 s)")
    parser.add_argument("--rounds", type=int, default=2, help="rounds, each way once per round (default 2)")
    args = parser.parse_args()
    if args.ticks < 1000:
        parser.error("--ticks: at least 1000 (the first 500 are left out)")
    env = dict(os.environ, ROS_DOMAIN_ID=str(200 + os.getpid() % 30), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    figures: dict[str, list[float]] = {w: [] for w in WAYS}
    for r in range(args.rounds):
        for w in WAYS:
            out = subprocess.run([sys.executable, "-c", LOOP, w, str(args.ticks)], env=env, check=True,
                                 stdout=subprocess.PIPE, text=True).stdout
            figures[w].append(float(out.split()[-1]))
            print(f"[bench_pacing] round {r + 1}: {w:12s} {figures[w][-1]:7.1f} us per tick", flush=True)
    print(f"[bench_pacing] 1 kHz, {args.ticks} ticks per run, {args.rounds} rounds (CPU of the process per tick)")
    print(f"  {'way':13s} {'best us':>8s} {'median us':>10s}")
    for w in WAYS:
        print(f"  {w:13s} {min(figures[w]):8.1f} {statistics.median(figures[w]):10.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
