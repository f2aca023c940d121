"""The two nodes the node-suite benchmark adds (:func:`cdpr_tools.benchmarks.suite`): a
winch_sim that notes when it publishes each segment, and a probe that notes when each
CableState arrives and collects ``/diagnostics``.  Imports rclpy and the nodes: import it only
where ROS is set up (the benchmark imports it when the suite runs)."""

from __future__ import annotations

import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node

from cdpr_monitor.nodes import common
from cdpr_monitor.nodes.recorder import message_class
from cdpr_monitor.nodes.winch_sim import WinchSim

__all__ = ["Probe", "TimedWinchSim"]


class TimedWinchSim(WinchSim):
    """winch_sim noting the wall time (``time.monotonic()`` s) of each publication by sequence."""

    def __init__(self, **kwargs: Any) -> None:
        self.pub_wall: dict[int, float] = {}
        super().__init__(**kwargs)

    def _publish(self, seg: Any, last: bool = False) -> None:
        self.pub_wall[self.published] = time.monotonic()
        super()._publish(seg, last)


class Probe(Node):
    """cable_state (the latency) and /diagnostics (the certifier's figures and publication
    counts): what a probe adds to the machine's load is part of what it measures.

    Its cable_state subscription is TRANSIENT_LOCAL, as the certifier's publisher (the last
    ``STREAM_DEPTH`` CableStates): DDS matches the certifier's writer to it some time after the
    graph shows both, and the CableStates published in between would otherwise never reach it
    (counted as unaccounted segments though the certifier published them).
    :attr:`cable_state_writers` counts the publishers matched to it (a benchmark starts the winch
    once the certifier's is: :meth:`ready_for`)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("bench_probe", **kwargs)
        self.rx_wall: dict[int, float] = {}  # sequence -> time.monotonic() s of its first CableState
        self.diagnostics: list[dict[str, str]] = []
        self.counts: dict[str, int] = {}
        qos = common.stream_qos()
        # raw: the probe reads the sequence only (it shares the executor with the suite)
        self._state_sub = self.create_subscription(
            message_class(common.SUITE_TOPICS[common.TOPIC_CABLE_STATE]), common.TOPIC_CABLE_STATE, self._on_state,
            common.latched_qos(common.STREAM_DEPTH), raw=True)
        self.create_subscription(DiagnosticArray, common.TOPIC_DIAGNOSTICS, self._on_diag, qos)

    def _on_state(self, data: bytes) -> None:
        self.rx_wall.setdefault(common.header_sequence(data), time.monotonic())

    @property
    def cable_state_writers(self) -> int:
        """Publishers matched to the cable_state subscription now (DDS's count, no spinning)."""
        return int(self._state_sub.get_publisher_count())

    def ready_for(self, readers: int) -> bool:
        """Whether the graph shows ``readers`` cable_state subscriptions (this one included) and
        DDS has matched a publisher (the certifier's) to this one: the winch may start."""
        return self.count_subscribers(common.TOPIC_CABLE_STATE) >= readers and self.cable_state_writers >= 1

    def _on_diag(self, msg: DiagnosticArray) -> None:
        self.counts["/diagnostics"] = self.counts.get("/diagnostics", 0) + 1
        for st in msg.status:
            self.diagnostics.append({kv.key: kv.value for kv in st.values})
