#!/usr/bin/env python3
"""CPU per message of a Python subscriber of a 1 kHz topic, by the way it spins.

    source .venv/bin/cdpr-env && python scripts/bench_subscriber.py [--messages 4000] [--rounds 3]

A publisher process sends ``--messages`` CableStates (a real one, serialized: what the certifier
publishes per segment) at 1 kHz on a private DDS domain; a subscriber process (raw, RELIABLE,
KEEP_LAST 100, a callback that counts) spins in one of these ways, each round every way once, in
turn:

- ``spin_once``: ``while rclpy.ok(): rclpy.spin_once(node, timeout_sec=0.1)`` (the global
  executor: a SingleThreadedExecutor that adds and removes the node at every call);
- ``single``: a ``SingleThreadedExecutor`` built once, ``executor.spin_once(timeout_sec=0.1)``
  in the same loop (what ``rclpy.spin(node)`` does, with a timeout);
- ``events``: ``rclpy.experimental.EventsExecutor`` built once, the same loop (what the suite's
  nodes use, and the README's and docs/nodes.md's examples);
- ``poll``: no executor for the subscription: the messages taken every 10 ms from its handle (the
  recorder's ``poll_period``, public rclpy objects, rclpy's own ``wait_for_message`` way);
- ``handoff``: an EventsExecutor in the main thread whose callback queues the message for a worker
  thread woken by a ``threading.Event`` (the certifier's intake until 2026-12-25, fifteenth session);
- ``worker``: the subscription on a node of its own spun by a second EventsExecutor in the worker
  thread, its callback run there (the certifier's intake now); the main thread spins the first
  EventsExecutor (the node's timers and services) as in ``handoff``.

Prints, per way, the subscriber process's CPU (user + system, every thread, ``time.process_time``)
between its 500th message and its ``messages - 200``-th, per message (us), best and median over the
rounds, and the cores that makes at 1 kHz.  CPU time, not wall time: other load matters little,
but this machine's speed per core moves by up to 1.5x within minutes: compare the ways within one
run (interleaved), not across runs.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys

WAYS = ("spin_once", "single", "events", "poll", "handoff", "worker")

PUBLISHER = r"""
import sys, time, rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy
from cdpr_msgs.msg import CableState
from cdpr_monitor import params, runner
from cdpr_monitor.nodes import common

n, readers = int(sys.argv[1]), 1
setup = runner.build(params.load_case())
seg = setup.controller.next_segment()
rep = setup.tracker.process(seg)
data, _ = common.CableStateBuilder(setup.model).serialize(rep)
rclpy.init(args=["bench_subscriber_pub", "--ros-args", "--log-level", "warn"])
node = rclpy.create_node("bench_subscriber_pub")
qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE)
pub = node.create_publisher(CableState, "bench_cable_state", qos)
t_wait = time.monotonic()
while pub.get_subscription_count() < readers and time.monotonic() - t_wait < 60:
    time.sleep(0.02)
time.sleep(1.0)
t0 = time.monotonic()
for k in range(n):
    while time.monotonic() < t0 + k * 1e-3:
        time.sleep(0.0002)
    pub.publish(data)
time.sleep(0.5)
print(len(data), flush=True)
"""

SUBSCRIBER = r"""
import sys, time, rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy
from cdpr_msgs.msg import CableState

way, n = sys.argv[1], int(sys.argv[2])
first, last = 500, n - 200
rclpy.init(args=["bench_subscriber_sub", "--ros-args", "--log-level", "warn"])
node = rclpy.create_node("bench_subscriber_sub")
got = [0]
marks = []

def on_message(_data):
    got[0] += 1
    if got[0] in (first, last):
        marks.append(time.process_time())

qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE)
deadline = time.monotonic() + n * 1e-3 + 90.0
def going():
    return rclpy.ok() and len(marks) < 2 and time.monotonic() < deadline

if way == "poll":
    from rclpy.node import Node
    inbox = Node("bench_subscriber_inbox", start_parameter_services=False, enable_rosout=False)
    sub = inbox.create_subscription(CableState, "bench_cable_state", on_message, qos, raw=True)
    while going():
        with sub.handle:
            while (taken := sub.handle.take_message(sub.msg_type, True)) is not None:
                on_message(taken[0])
        time.sleep(0.01)
elif way in ("handoff", "worker"):
    import collections, threading
    from rclpy.experimental import EventsExecutor
    from rclpy.node import Node
    main_ex = EventsExecutor()
    main_ex.add_node(node)
    if way == "handoff":
        pending = collections.deque()
        arrived = threading.Event()
        def on_arrival(data):
            pending.append(data)
            arrived.set()
        node.create_subscription(CableState, "bench_cable_state", on_arrival, qos, raw=True)
        def work():
            while going():
                if not arrived.wait(0.1):
                    continue
                arrived.clear()
                while pending:
                    on_message(pending.popleft())
    else:
        inbox = Node("bench_subscriber_inbox", start_parameter_services=False, enable_rosout=False)
        inbox.create_subscription(CableState, "bench_cable_state", on_message, qos, raw=True)
        worker_ex = EventsExecutor()
        worker_ex.add_node(inbox)
        def work():
            while going():
                worker_ex.spin_once(timeout_sec=0.1)
    th = threading.Thread(target=work, daemon=True)
    th.start()
    while going():
        main_ex.spin_once(timeout_sec=0.1)
    th.join()
else:
    node.create_subscription(CableState, "bench_cable_state", on_message, qos, raw=True)
    if way == "spin_once":
        while going():
            rclpy.spin_once(node, timeout_sec=0.1)
    else:
        if way == "single":
            from rclpy.executors import SingleThreadedExecutor as Executor
        else:
            from rclpy.experimental import EventsExecutor as Executor
        executor = Executor()
        executor.add_node(node)
        while going():
            executor.spin_once(timeout_sec=0.1)
print((marks[1] - marks[0]) / (last - first) * 1e6 if len(marks) == 2 else float("nan"), got[0], flush=True)
"""


def one(way: str, messages: int, env: dict[str, str]) -> tuple[float, int, int]:
    """One publisher and one subscriber spinning ``way``: (CPU us per message, messages received,
    message bytes)."""
    sub = subprocess.Popen([sys.executable, "-c", SUBSCRIBER, way, str(messages)], env=env,
                           stdout=subprocess.PIPE, text=True)
    pub = subprocess.run([sys.executable, "-c", PUBLISHER, str(messages)], env=env, stdout=subprocess.PIPE,
                         text=True, check=True)
    out, _ = sub.communicate(timeout=120)
    us, got = out.split()[-2:]
    return float(us), int(got), int(pub.stdout.split()[-1])


def main() -> int:
    """Run the rounds, print the table; returns the exit code."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--messages", type=int, default=4000, help="messages per run (default 4000: 4 s)")
    parser.add_argument("--rounds", type=int, default=3, help="rounds, each way once per round (default 3)")
    parser.add_argument("--ways", default=",".join(WAYS), help=f"comma-separated, of {', '.join(WAYS)}")
    args = parser.parse_args()
    if args.messages < 1000:
        parser.error("--messages: at least 1000 (the first 500 and the last 200 are left out)")
    ways = [w for w in args.ways.split(",") if w]
    if any(w not in WAYS for w in ways):
        parser.error(f"--ways: of {', '.join(WAYS)}")
    env = dict(os.environ, ROS_DOMAIN_ID=str(200 + os.getpid() % 30), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    figures: dict[str, list[float]] = {w: [] for w in ways}
    size = 0
    for r in range(args.rounds):
        for w in ways:
            us, got, size = one(w, args.messages, env)
            figures[w].append(us)
            print(f"[bench_subscriber] round {r + 1}: {w:9s} {us:7.1f} us per message ({got} received)", flush=True)
    print(f"[bench_subscriber] a {size}-byte CableState at 1 kHz, {args.messages} messages per run, "
          f"{args.rounds} rounds (CPU of the subscriber process per message)")
    print(f"  {'way':10s} {'best us':>8s} {'median us':>10s} {'cores at 1 kHz (median)':>24s}")
    for w in ways:
        best, med = min(figures[w]), statistics.median(figures[w])
        print(f"  {w:10s} {best:8.1f} {med:10.1f} {med * 1e-3:24.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
