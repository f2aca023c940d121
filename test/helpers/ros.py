"""The in-process ROS helpers of the ROS half of the tests: :class:`Suite` (nodes spun by one
executor in a thread), :class:`Listener` (keeps the certifier's outputs), graph matching.
Import it only after test/ros/conftest.py has set the ROS environment (a domain of the
session's own, loopback discovery): pytest loads that conftest before any test module there."""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.context import Context
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node

from cdpr_monitor.nodes import common
from cdpr_msgs.msg import CableState, ConfigurationChange, SlackAlarm


class Suite:
    """A context with nodes spun by a MultiThreadedExecutor in a background thread."""

    def __init__(self) -> None:
        self.context = Context()
        rclpy.init(context=self.context)
        self.executor = MultiThreadedExecutor(num_threads=3, context=self.context)
        self.nodes: list[Node] = []
        self.thread: threading.Thread | None = None
        self._stop = threading.Event()

    def add(self, factory: Callable[..., Node], **kwargs: Any) -> Any:
        node = factory(context=self.context, **kwargs)
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def start(self) -> None:
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        while not self._stop.is_set():
            self.executor.spin_once(timeout_sec=0.05)

    def remove(self, node: Node) -> None:
        """Take ``node`` out and destroy it, with the spinning paused: destroying a node (or
        one of its entities) while the executor waits on it in the other thread raises
        InvalidHandle there, and the spin thread dies (nothing heard after)."""
        spinning = self.thread is not None
        if spinning:
            self._pause()
        self.executor.remove_node(node)
        self.nodes.remove(node)
        node.destroy_node()
        if spinning:
            self.start()

    def _pause(self) -> None:
        self._stop.set()
        assert self.thread is not None
        self.thread.join(timeout=10.0)
        assert not self.thread.is_alive(), "the spin thread did not return"
        self.thread = None
        self._stop.clear()

    def close(self) -> None:
        # the spinning thread has returned before the executor is shut down and the nodes and
        # the context go away (Executor.shutdown while spin() waits destroys the guard
        # condition it waits on: an AttributeError in the spin thread)
        self._stop.set()
        if self.thread is not None:
            self.thread.join(timeout=10.0)
        self.executor.shutdown(timeout_sec=5.0)
        for n in reversed(self.nodes):
            n.destroy_node()
        rclpy.try_shutdown(context=self.context)


class Listener(Node):
    """Keeps every message of the certifier's outputs."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("test_listener", **kwargs)
        self.states: list[CableState] = []
        self.changes: list[ConfigurationChange] = []
        self.alarms: list[SlackAlarm] = []
        self.diagnostics: list[DiagnosticArray] = []
        # as docs/nodes.md ("QoS for consumers") tells a lossless consumer: TRANSIENT_LOCAL, so
        # that what the certifier published before its graph showed this node still arrives
        # (discovery takes as long as a busy machine makes it)
        latched = common.latched_qos(common.STREAM_DEPTH)
        self.create_subscription(CableState, common.TOPIC_CABLE_STATE, self.states.append, latched)
        self.create_subscription(ConfigurationChange, common.TOPIC_CHANGE, self.changes.append, common.latched_qos())
        self.create_subscription(SlackAlarm, common.TOPIC_ALARM, self.alarms.append, latched)
        self.create_subscription(DiagnosticArray, common.TOPIC_DIAGNOSTICS, self.diagnostics.append,
                                 common.stream_qos())

    def hears_one(self) -> bool:
        """Every subscription matched with at least one publisher (a certifier's four topics)."""
        return all(sub.get_publisher_count() >= 1 for sub in self.subscriptions)


def endpoint_gids(node: Node, entity: Any) -> set[bytes]:
    """The graph's endpoints that ``entity`` can match: the publishers on a subscription's
    topic, the subscriptions on a publisher's topic (their GIDs, as ``node`` sees them)."""
    from rclpy.subscription import Subscription

    topic = entity.topic_name
    infos = (node.get_publishers_info_by_topic(topic) if isinstance(entity, Subscription)
             else node.get_subscriptions_info_by_topic(topic))
    return {bytes(i.endpoint_gid) for i in infos}


def matched_with_new(node: Node, entity: Any, old: set[bytes]) -> bool:
    """True once an endpoint not in ``old`` (e.g. of a process started after ``old`` was taken)
    is in the graph and ``entity`` (a Publisher or Subscription of ``node``) is matched with
    every endpoint of the graph: what it publishes now reaches the new one, or it hears it.
    (A process killed with SIGKILL stays in the graph until its lease runs out: counted too.)"""
    from rclpy.subscription import Subscription

    now = endpoint_gids(node, entity)
    matched = entity.get_publisher_count() if isinstance(entity, Subscription) else entity.get_subscription_count()
    return bool(now - old) and matched >= len(now)
