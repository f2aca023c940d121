#!/usr/bin/env python3
"""CPU per segment of the certifier node's worker path, replayed without a winch.

Serializes the first --segments WinchStates of the paper case (what winch_sim publishes),
creates a Certifier node (own DDS domain, loopback) and, with --readers K, a process holding K
RELIABLE subscriptions on cable_state and one on platform_pose (what the probe, the recorder,
winch_sim's acknowledgements and an extra subscriber add), then feeds every serialized message
through what the certifier's worker thread does with it (``common.segment_from_cdr``,
``Certifier._handle``: stream checks, tracker, CableState build, publications).  Prints the CPU
time (``time.thread_time`` of this thread, best of --repeat passes, each pass a new node and
tracker on the same segments) per segment in all and split by stage (wrapped functions; the
stages' sum is below the total by the wrapper-free rest of ``_handle``).

    source .venv/bin/cdpr-env && python scripts/profile_node.py [--segments 2000] [--readers 4] \
        [--gap 0.7 [--batch 2] [--busy]]

``--gap`` sleeps between segments, as the live worker idles between two WinchStates of a 1 kHz
winch (``--batch K``: K segments back to back, then K gaps; ``--busy``: a process sweeping 8 MiB of
memory beside it, as the other nodes do to the caches): on this machine kind the same work then
costs 1.3-2 times the CPU of the back-to-back passes (docs/performance.md, "Live costs twice
offline").

CPU time, not wall time: other load on the machine matters little (the DDS threads that send
to the readers run beside this thread and are not counted; ``process`` CPU is printed too).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from collections import defaultdict
from typing import Any

READERS = """
import sys, rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy
from cdpr_msgs.msg import CableState
from geometry_msgs.msg import PoseStamped
rclpy.init(args=sys.argv)
node = rclpy.create_node("profile_readers")
qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE)
n = [0]
def on(_data):
    n[0] += 1
subs = [node.create_subscription(CableState, "cable_state", on, qos, raw=True) for _ in range(int(sys.argv[1]))]
subs.append(node.create_subscription(PoseStamped, "platform_pose", on, qos, raw=True))
try:
    while rclpy.ok():  # (a timeout: a SIGINT whose wake-up rclpy.spin loses under load still ends it)
        rclpy.spin_once(node, timeout_sec=0.1)
except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
    pass
"""


BUSY = """
import time
buf = bytearray(8 << 20)
while True:  # touch one byte per 64-byte line, then rest: a process that keeps evicting the caches
    for i in range(0, len(buf), 4096):
        buf[i:i + 4096:64] = bytes(64)
    time.sleep(0.0005)
"""


def main() -> int:
    """Replay, print the table; returns the exit code."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--segments", type=int, default=2000)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--readers", type=int, default=0, help="cable_state readers in another process")
    parser.add_argument("--gap", type=float, default=0.0,
                        help="wall ms slept between two segments (0: none): the live worker sleeps between "
                        "segments and other processes run meanwhile; with --busy, caches then start cold")
    parser.add_argument("--batch", type=int, default=1,
                        help="with --gap: segments handled one after the other per wake-up (the sleep is "
                        "--batch times --gap)")
    parser.add_argument("--busy", action="store_true",
                        help="with --gap: a process sweeping 8 MiB of memory runs beside it (what the other "
                        "nodes do to the caches between two segments)")
    args = parser.parse_args()
    os.environ.setdefault("ROS_DOMAIN_ID", str(150 + os.getpid() % 50))
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

    import rclpy
    from rclpy.serialization import serialize_message

    from cdpr_monitor import params, runner, stream, tracker
    from cdpr_monitor.nodes import certifier as certifier_module
    from cdpr_monitor.nodes import common

    case = params.load_case()
    ctl = runner.build(case).controller
    data = [serialize_message(common.winch_state_msg(ctl.next_segment(), ctl.inner_per_outer))
            for _ in range(args.segments)]

    gap = args.gap * 1e-3
    busy = None
    if args.busy:
        busy = subprocess.Popen([sys.executable, "-c", BUSY])
    readers = None
    if args.readers:
        readers = subprocess.Popen([sys.executable, "-c", READERS, str(args.readers), "--ros-args",
                                    "--log-level", "warn"])
    rclpy.init(args=["profile_node", "--ros-args", "--log-level", "warn"])
    spent: dict[str, float] = defaultdict(float)
    clock = time.thread_time

    def timed(name: str, fn: Any) -> Any:
        def wrapper(*a: Any, **k: Any) -> Any:
            t0 = clock()
            try:
                return fn(*a, **k)
            finally:
                spent[name] += clock() - t0
        return wrapper

    # the stages (module attributes the certifier looks up at call time)
    patches = [
        (common, "segment_from_cdr", "decode (segment_from_cdr)"),
        (common, "cable_state_msg", "CableState build"),  # before CableStateBuilder
        (common, "mid_pose", "mid pose"),
        (getattr(common, "CableStateBuilder", None), "build", "CableState build (with mid pose)"),
        (getattr(common, "CableStateBuilder", None), "serialize", "CableState CDR (with mid pose)"),
        (stream.StreamMonitor, "accept", "stream accept"),
        (tracker.Tracker, "process", "tracker"),
    ]
    patches = [p for p in patches if p[0] is not None and hasattr(p[0], p[1])]
    originals = [(obj, attr, getattr(obj, attr)) for obj, attr, _ in patches]
    for (obj, attr, name), (_, _, fn) in zip(patches, originals):
        setattr(obj, attr, timed(name, fn))
    best: dict[str, float] | None = None
    try:
        for _ in range(args.repeat):
            spent.clear()
            node = certifier_module.Certifier()
            for attr, name in (("state_pub", "publish cable_state"), ("pose_pub", "publish platform_pose"),
                               ("marker_pub", "publish cable_markers"), ("alarm_pub", "publish slack_alarm"),
                               ("change_pub", "publish configuration_change")):
                pub = getattr(node, attr)
                pub.publish = timed(name, pub.publish)  # type: ignore[method-assign]
            t_wait = time.monotonic()
            while args.readers and node.state_pub.get_subscription_count() < args.readers \
                    and time.monotonic() - t_wait < 60:
                time.sleep(0.05)
            common.freeze_gc()
            spent.clear()  # not the kernel's warm-up in the constructor
            p0, t0 = time.process_time(), clock()
            k = 0
            for raw in data:
                seg = common.segment_from_cdr(raw)
                node._handle(seg, time.time())
                if gap and (k := k + 1) % args.batch == 0:
                    time.sleep(gap * args.batch)
            total = clock() - t0
            proc = time.process_time() - p0
            figures = {"total (worker thread)": total, "process (all threads)": proc, **spent}
            node.destroy_node()
            if best is None or figures["total (worker thread)"] < best["total (worker thread)"]:
                best = figures
    finally:
        for obj, attr, fn in originals:
            setattr(obj, attr, fn)
        rclpy.try_shutdown()
        for proc in (readers, busy):
            if proc is not None:
                proc.terminate()
                proc.wait()
    assert best is not None
    n = args.segments
    print(f"[profile_node] {n} segments of the paper case, {args.readers} cable_state reader(s), "
          f"gap {args.gap:g} ms per segment, {args.batch} per wake-up"
          f"{' beside a cache-sweeping process' if busy else ''}, "
          f"best of {args.repeat} (CPU us per segment)")
    for name, v in best.items():
        print(f"  {name:32s} {1e6 * v / n:8.1f}")
    rest = best["total (worker thread)"] - sum(v for k, v in best.items() if k not in (
        "total (worker thread)", "process (all threads)"))
    print(f"  {'rest of _handle':32s} {1e6 * rest / n:8.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
