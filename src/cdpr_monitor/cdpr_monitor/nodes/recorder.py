"""recorder: records topics to a bag in the rosbag2 MCAP layout (raw CDR, no deserialization).

Subscribes with ``raw=True`` to each configured topic (default: every topic of the suite and
``/diagnostics``) and writes the serialized messages through :class:`cdpr_monitor.bagio.BagWriter`
(chunked, zstd, full ``ros2msg`` schemas, metadata.yaml written at start, at each split and at
close).  SIGINT / SIGTERM close the bag cleanly; after ``kill -9`` the bag is readable up to its
last complete chunk (``cdpr_monitor.bagio.iter_raw``, ``bagio.recover``): the header, schemas and
channels are on disk from the start and the open chunk is written every ``flush_period``.

The end of a run: once it recorded a WinchState with ``last_segment`` true, a stop signal first
waits (at most :data:`TAIL_TIMEOUT` s) for the certifier's CableState of that segment and for the
topics to go quiet, so that a launch that shuts everything down at once when the winch has
exited does not cut the bag's tail.  A recorder that joins a stream already under way (its first
WinchState is not segment 0) says so at WARN: the bag lacks the segments before it.

In a namespace other than ``/`` (one recorder per robot) the two global topics are kept to the
robot's own: a ``/diagnostics`` message keeps only the statuses of its namespace's nodes (status
``name`` starting with ``<namespace>/``, as the suite's nodes name them, or ``hardware_id``
ending with ``@<namespace>``) and is dropped if none is left; ``/clock`` (which carries no
sender) is recorded only while every ``/clock`` publisher in the graph is a node of the
namespace, and dropped (counted, logged) while another one is there.
"""

from __future__ import annotations

import argparse
import bisect
import datetime
import importlib
import pathlib
import sys
import time
from collections.abc import Sequence
from typing import Any

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message

from .. import bagio
from ..node_params import RecorderParams
from ..settings import RECORDER
from . import common
from .parameters import parameters_of, read_parameters

DEFAULT_TOPICS = list(common.SUITE_TOPICS)
if tuple(DEFAULT_TOPICS) != RECORDER.default("topics"):  # pragma: no cover (the two lists of the suite's topics)
    raise ImportError("recorder: settings.RECORDER's topics default is not nodes/topics.py's SUITE_TOPICS")
TAIL_TIMEOUT = 2.0  # s wall: at a stop after the end of a run, wait at most this long for its tail
TAIL_QUIET = 0.1  # s wall: ... and until nothing arrived for this long


def message_class(typename: str) -> Any:
    """The Python class of ``pkg/msg/Type``."""
    pkg, kind, name = typename.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


def default_output() -> str:
    """The default bag folder, ``bags/rosbag2_<date-time>`` (local time, as ``ros2 bag record``)."""
    return f"bags/rosbag2_{datetime.datetime.now().strftime('%Y_%m_%d-%H_%M_%S')}"


def _qos_dict(qos: QoSProfile) -> dict[str, Any]:
    return bagio.qos_dict(
        history="keep_all" if qos.history == HistoryPolicy.KEEP_ALL else "keep_last",
        depth=qos.depth,
        reliability="best_effort" if qos.reliability == ReliabilityPolicy.BEST_EFFORT else "reliable",
        durability="transient_local" if qos.durability == DurabilityPolicy.TRANSIENT_LOCAL else "volatile",
        deadline_ns=qos.deadline.nanoseconds,
        lifespan_ns=qos.lifespan.nanoseconds,
        lease_ns=qos.liveliness_lease_duration.nanoseconds,
    )


#: the parameters declared in :data:`cdpr_monitor.settings.RECORDER`
#: (:class:`~cdpr_monitor.node_params.RecorderParams`)
PARAMETERS: common.ParameterTable = parameters_of(RecorderParams.SETTINGS)


@common.released_if_construction_fails
class Recorder(Node):
    """Raw-subscription recorder writing a rosbag2-layout MCAP bag."""

    def __init__(self, **kwargs: object) -> None:
        shared = kwargs.pop("shared_parameters", ())
        super().__init__("recorder", **kwargs)  # type: ignore[arg-type]
        self.params = p = read_parameters(self, RecorderParams, shared)  # type: ignore[arg-type]
        self.output = pathlib.Path(p.output or default_output())
        try:
            self.writer = bagio.BagWriter(
                self.output,
                compression=p.compression,
                chunk_size=p.chunk_size,
                max_file_size=p.max_bag_size,
                max_file_duration=int(p.max_bag_duration * 1e9),
            )
        except FileExistsError as err:
            raise common.ParameterError(f"parameter 'output': {err}") from None
        except OSError as err:
            raise common.ParameterError(
                f"parameter 'output': cannot create the bag folder {self.output}: "
                f"{err.strerror or err}" + (f" ({err.filename})" if err.filename else "")) from None
        self.counts: dict[str, int] = {}
        # the run's end as recorded: sequence of the last WinchState with last_segment (None while a
        # run goes on), the last CableState sequence recorded, the first WinchState's sequence
        self._winch_topic = self.resolve_topic_name(common.TOPIC_WINCH_STATE)
        self._state_topic = self.resolve_topic_name(common.TOPIC_CABLE_STATE)
        self.run_end: int | None = None
        self.last_cable_state = -1
        self.first_winch_state: int | None = None
        self.dropped: dict[str, int] = {}  # another robot's /diagnostics and /clock (namespaced recorder)
        ns = self.get_namespace()
        self.own_namespace = "" if ns == "/" else ns.rstrip("/")
        self._foreign_clock: list[str] = []  # /clock publishers of other namespaces (see _on_discovery_timer)
        if self.own_namespace:
            self.writer.set_custom_data("namespace", self.own_namespace)
        self._rx_clock = self.get_clock()
        # polling: the subscriptions live on a node of their own that no executor spins, and a
        # timer of this node takes what they hold (one wake-up per period instead of one per message)
        self._inbox: Node | None = None
        if p.poll_period > 0:
            # no global arguments: a `-r __node:=x` remap must not rename it to x as well
            self._inbox = Node(f"_{self.get_name()}_inbox", context=self.context, namespace=self.get_namespace(),
                               start_parameter_services=False, enable_rosout=False, use_global_arguments=False)
        self._held: list[tuple[int, int, str, bytes]] = []  # taken, not yet written (see _poll)
        self.subscriptions_by_topic: dict[str, Any] = {}
        self.pending: list[str] = []
        for topic in p.topics:
            name = self.resolve_topic_name(topic)
            typename = common.SUITE_TOPICS.get(topic) or common.SUITE_TOPICS.get(name.lstrip("/"))
            if typename is None and name in common.SUITE_TOPICS:
                typename = common.SUITE_TOPICS[name]
            if typename is None:
                self.pending.append(name)
            else:
                self._subscribe(name, typename, self._qos_for(topic))
        self.discovery_timer = common.wall_timer(self, p.discovery_period, self._on_discovery_timer)
        # polling and flushing on the steady clock: wall seconds also with use_sim_time (a /clock that
        # has not started or has stopped must not stop the recording)
        self.poll_timer = common.wall_timer(self, p.poll_period, self._poll) if self._inbox is not None else None
        self.flush_timer = common.wall_timer(self, p.flush_period, self._on_flush_timer) \
            if p.flush_period > 0 else None
        self.get_logger().info(
            f"recording {len(self.subscriptions_by_topic)} topics to {self.output}"
            + (f"; waiting for {self.pending}" if self.pending else "")
        )
        # last: bag open, subscriptions up (winch_sim's wait_for_recorder waits for this)
        watched = {key: self.subscriptions_by_topic.get(self.resolve_topic_name(key))
                   for key in (common.TOPIC_WINCH_STATE, common.TOPIC_CABLE_STATE)}
        self.ready = common.ReadyAnnouncer(self, common.ROLE_RECORDER, {k: v for k, v in watched.items() if v})

    @staticmethod
    def _qos_for(topic: str) -> QoSProfile:
        if topic.lstrip("/") in (common.TOPIC_CHANGE, common.TOPIC_ALARM, common.TOPIC_WITHDRAWAL,
                                 "planned_trajectory", "plan_status", "forecast"):
            # the TRANSIENT_LOCAL topics (certifier, planner, winch_sim's replies, forecasts)
            return QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1000,
                              reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        return common.input_qos()

    def _subscribe(self, name: str, typename: str, qos: QoSProfile) -> None:
        offered = common.latched_qos() if qos.durability == DurabilityPolicy.TRANSIENT_LOCAL else common.stream_qos()
        self.writer.add_topic(name, typename, bagio.qos_yaml([_qos_dict(offered)]))
        owner = self._inbox if self._inbox is not None else self
        self.subscriptions_by_topic[name] = owner.create_subscription(
            message_class(typename), name, self._writer_callback(name), qos, raw=True
        )

    def _writer_callback(self, name: str) -> Any:
        def on_message(data: bytes) -> None:
            self._record(name, data)

        return on_message

    def _record(self, topic: str, data: bytes, log_time: int | None = None, publish_time: int | None = None) -> None:
        if self.writer.closed:
            return
        if self.own_namespace and topic in (common.TOPIC_DIAGNOSTICS, common.TOPIC_CLOCK):
            kept = self._own(topic, data)
            if kept is None:
                self.dropped[topic] = self.dropped.get(topic, 0) + 1
                return
            data = kept
        self.writer.write(topic, data, self._rx_clock.now().nanoseconds if log_time is None else log_time,
                          publish_time)
        self.counts[topic] = self.counts.get(topic, 0) + 1
        if topic == self._winch_topic:
            self._on_winch_state(data)
        elif topic == self._state_topic:
            self.last_cable_state = common.header_sequence(data)

    def _on_winch_state(self, data: bytes) -> None:
        """Follow the runs in the recorded WinchStates: the end of a run (``last_segment``), and
        a first WinchState that is not segment 0 (the recorder joined late: said at WARN)."""
        seq = common.header_sequence(data)
        if self.first_winch_state is None:
            self.first_winch_state = seq
            if seq > 0:
                self.get_logger().warning(
                    f"joined late: the first {self._winch_topic} recorded is segment {seq}, segments 0..{seq - 1} "
                    "are not in the bag (the stream began before this recorder was ready; winch_sim waits for a "
                    "recorder unless wait_for_recorder is false)")
        self.run_end = seq if common.winch_state_last_segment(data) else None

    def _poll(self, final: bool = False) -> None:
        """Take every message the subscriptions hold and write them in log-time order.

        Log time = the DDS reception time of the message (system clock, what the callback's
        ``now()`` would have been less the executor's delay), or ``now()`` on simulated time;
        publish time = its source timestamp.  Messages received after this poll began may still
        be taken here (on another topic) and be older than one a later poll takes: they are
        held back until the next poll, so the file is in log-time order, as with callbacks."""
        if self.writer.closed:
            return
        cut = time.time_ns()
        sim = bool(getattr(self._rx_clock, "ros_time_is_active", False))
        now = self._rx_clock.now().nanoseconds if sim else 0
        batch = self._held
        for name, sub in self.subscriptions_by_topic.items():
            with sub.handle:
                take = sub.handle.take_message
                kind = sub.msg_type
                while (got := take(kind, True)) is not None:
                    data, info = got
                    batch.append((int(info["received_timestamp"]), int(info["source_timestamp"]), name, data))
        if not batch:
            return
        batch.sort(key=lambda m: m[0])
        keep = len(batch) if final or sim else bisect.bisect_right(batch, cut, key=lambda m: m[0])
        for received, sent, name, data in batch[:keep]:
            self._record(name, data, now if sim else received, sent)
        self._held = batch[keep:]

    def _own(self, topic: str, data: bytes) -> bytes | None:
        """What of a /diagnostics or /clock message belongs to this recorder's robot (None:
        nothing); see the module docstring."""
        if topic == common.TOPIC_CLOCK:
            return None if self._foreign_clock else data
        from diagnostic_msgs.msg import DiagnosticArray

        msg = deserialize_message(bytes(data), DiagnosticArray)
        ns = self.own_namespace
        mine = [s for s in msg.status if s.name.startswith(ns + "/") or s.hardware_id.endswith("@" + ns)]
        if not mine:
            return None
        if len(mine) == len(msg.status):
            return data
        msg.status = mine
        return bytes(serialize_message(msg))

    def _on_flush_timer(self) -> None:
        if not self.writer.closed:
            self.writer.flush()

    def _type_hashes(self) -> None:
        """Type hashes of the recorded topics from their publishers in the graph (looked up while
        the node runs: at close the context may be gone)."""
        for name, topic in self.writer.topics.items():
            if not topic.type_hash:
                infos = self.get_publishers_info_by_topic(name)
                if infos:
                    self.writer.set_type_hash(name, str(infos[0].topic_type_hash))

    def _on_discovery_timer(self) -> None:
        self._type_hashes()
        if self.own_namespace and common.TOPIC_CLOCK in self.subscriptions_by_topic:
            foreign = sorted({f"{str(i.node_namespace).rstrip('/')}/{i.node_name}"
                              for i in self.get_publishers_info_by_topic(common.TOPIC_CLOCK)
                              if str(i.node_namespace).rstrip("/") != self.own_namespace})
            if foreign != self._foreign_clock:
                if foreign:
                    self.get_logger().warning(
                        f"/clock not recorded while other robots' nodes publish it ({', '.join(foreign)}): "
                        "its messages do not say who sent them")
                else:
                    self.get_logger().info("/clock recorded again (only this namespace's nodes publish it)")
            self._foreign_clock = foreign
        if not self.pending:
            return
        known = dict(self.get_topic_names_and_types())
        for name in list(self.pending):
            types = known.get(name)
            if types:
                infos = self.get_publishers_info_by_topic(name)
                reliable = all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos)
                latched = bool(infos) and all(
                    i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
                qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1000,
                                 reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                                 durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)
                self._subscribe(name, types[0], qos)
                self.pending.remove(name)
                self.get_logger().info(f"recording {name} ({types[0]})")

    def _tail_recorded(self) -> bool:
        """Nothing to wait for at a stop: no run ended, or the CableState of its last segment is
        recorded (or nobody publishes cable_state)."""
        end = self.run_end
        return (end is None or self.last_cable_state >= end or self._state_topic not in self.subscriptions_by_topic
                or self.count_publishers(self._state_topic) == 0)

    def _await_tail(self) -> None:
        """After the end of a run: take messages until the last segment's CableState is recorded
        and nothing arrived for TAIL_QUIET s, at most TAIL_TIMEOUT s (see the module's doc)."""
        if self.run_end is None or self._inbox is None:
            return
        t_end = time.monotonic() + TAIL_TIMEOUT
        quiet_since = time.monotonic()
        while time.monotonic() < t_end:
            before = self.writer.message_count + len(self._held)
            self._poll()
            now = time.monotonic()
            if self.writer.message_count + len(self._held) != before:
                quiet_since = now
            if self._tail_recorded() and now - quiet_since >= TAIL_QUIET:
                return
            time.sleep(0.01)
        if not self._tail_recorded():
            self.get_logger().warning(f"closing without the CableState of the run's last segment {self.run_end} "
                                      f"(waited {TAIL_TIMEOUT:g} s)")

    def close(self) -> None:
        """Close the bag (summary, footer, final metadata.yaml); idempotent."""
        if self.writer.closed:
            return
        if self._inbox is not None:
            try:
                self._await_tail()
            except Exception as err:  # context already shut down: close with what was taken
                self.get_logger().warning(f"waiting for the run's tail failed: {err!r}")
            try:
                self._poll(final=True)  # what arrived since the last poll
            except Exception as err:  # context already shut down: what was taken is written
                self.get_logger().warning(f"last poll failed: {err!r}")
                for received, sent, name, data in self._held:
                    self._record(name, data, received, sent)
                self._held = []
        try:
            self._type_hashes()  # publishers that appeared since the last discovery period
        except Exception as err:  # context already shut down: the hashes found so far stay
            self.get_logger().warning(f"type hash look-up failed: {err!r}")
        self.writer.close()
        dropped = ", ".join(f"{n} {t}" for t, n in sorted(self.dropped.items()))
        self.get_logger().info(f"closed {self.output}: {self.writer.message_count} messages"
                               + (f" (not recorded, another robot's: {dropped})" if dropped else ""))

    def destroy_node(self) -> None:
        """Close the bag (complete metadata), then destroy the node."""
        self.close()
        if self._inbox is not None:
            self._inbox.destroy_node()
        super().destroy_node()


def main(args: Sequence[str] | None = None) -> int:
    """``ros2 run cdpr_monitor recorder``; returns the exit code (2 for a bad parameter or path)."""
    parser = argparse.ArgumentParser(prog="recorder", description=__doc__.split("\n\n")[0])
    parser.add_argument("-o", "--output", default=None, help="bag folder (same as -p output:=...)")
    common.add_executor_argument(parser)
    common.add_case_arguments_help(parser)
    opts, ros_args = parser.parse_known_args(list(sys.argv[1:] if args is None else args))
    if opts.output:
        ros_args = [*ros_args] if "--ros-args" in ros_args else [*ros_args, "--ros-args"]
        ros_args += ["-p", f"output:={opts.output}"]
    return common.run_main("recorder", ros_args, Recorder, opts.executor)


if __name__ == "__main__":
    sys.exit(main())
