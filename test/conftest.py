"""Shared pytest fixtures of the cdpr_monitor test suite (keep this file small).

The suite runs against the colcon install: scripts/test.sh sources .venv/bin/cdpr-env
(venv + install/setup.bash) before calling pytest.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

# ROS 2 isolation, set before any rclpy.init(): a per-session domain id (claimed with a lock
# file) so that concurrent test runs on one machine do not talk to each other, and discovery on
# loopback only. ROS_LOCALHOST_ONLY is deprecated in Jazzy (a warning if set):
# ROS_AUTOMATIC_DISCOVERY_RANGE replaces it.


def _claim_domain() -> tuple[int, Any]:
    """A ROS_DOMAIN_ID in 1..100 that no other test session on this machine holds: an exclusive
    lock on one file per id in the temporary directory, held until this process exits (two
    sessions that picked the same id from their pids heard each other's nodes: a bringup counted
    another session's JointStates).  Starts at 1 + pid mod 100; if every id is held, that one."""
    import fcntl
    import tempfile

    first = os.getpid() % 100
    for i in range(100):
        domain = 1 + (first + i) % 100
        lock = open(os.path.join(tempfile.gettempdir(), f"cdpr_monitor_ros_domain_{domain}.lock"), "a")  # noqa: SIM115
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            lock.close()
            continue
        return domain, lock
    return 1 + first, None


_DOMAIN, _DOMAIN_LOCK = _claim_domain()
os.environ["ROS_DOMAIN_ID"] = str(_DOMAIN)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_LOCALHOST_ONLY", None)
os.environ.pop("ROS_STATIC_PEERS", None)
# Fast DDS over UDP loopback only: its shared-memory transport leaves segments in /dev/shm
# when a process dies, and stale ones made a new subscriber in a later run receive nothing
# (seen here: test_certifier_restarted_mid_run failed until /dev/shm/fastrtps_* was cleared).
os.environ["FASTDDS_BUILTIN_TRANSPORTS"] = "UDPv4"

# (imported after the environment above is set: hence E402)
import rclpy  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.executors import MultiThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402

from cdpr_monitor.nodes import common  # noqa: E402
from cdpr_msgs.msg import CableState, ConfigurationChange, SlackAlarm  # noqa: E402

REPO_ROOT = Path(__file__).resolve().parents[1]


# --------------------------------------------------------------------------- helpers of the ROS tests
# (imported by the test files as ``from conftest import Suite, Listener, wait_for, settle``)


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


def wait_until(cond: Callable[[], object], timeout: float, interval: float = 0.02) -> bool:
    """True as soon as ``cond()`` is true, False once ``timeout`` s have passed without it (``cond``
    is asked every ``interval`` s; an exception it raises ends the wait)."""
    t_end = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > t_end:
            return False
        time.sleep(interval)
    return True


def wait_for(cond: Callable[[], object], timeout: float, what: str, interval: float = 0.02) -> None:
    """Wait until ``cond()`` is true; AssertionError naming ``what`` after ``timeout`` s."""
    if not wait_until(cond, timeout, interval):
        raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def settle(value: Callable[[], object], quiet: float = 0.3, timeout: float = 10.0, what: str = "") -> None:
    """Wait until ``value()`` has not changed for ``quiet`` s (e.g. a message count once
    the last late message has arrived); fails after ``timeout`` s of changes."""
    t_end = time.monotonic() + timeout
    last, since = value(), time.monotonic()
    while time.monotonic() - since < quiet:
        if time.monotonic() > t_end:
            raise AssertionError(f"{what or 'value'} still changing after {timeout} s (last {last!r})")
        time.sleep(0.02)
        now = value()
        if now != last:
            last, since = now, time.monotonic()


@pytest.fixture(scope="session", autouse=True)
def compiled_kernel() -> None:
    """The numba kernel loaded (from the cache scripts/setup.sh compiled, or compiled) once per
    test session, before the first test: its start-up is not charged to whichever test runs
    first."""
    from cdpr_monitor import fastcert

    fastcert.warm_up()


@pytest.fixture(scope="session")
def repo_root() -> Path:
    """The repository's top directory."""
    return REPO_ROOT


@pytest.fixture(scope="session")
def install_dir(repo_root: Path) -> Path:
    """The colcon install base (install/ at the repository top)."""
    path = repo_root / "install"
    if not (path / "setup.bash").is_file():
        pytest.fail("install/setup.bash missing: run scripts/setup.sh first")
    return path


@pytest.fixture(scope="session")
def venv_dir(repo_root: Path) -> Path:
    """The project's virtual environment (.venv at the repository top)."""
    return repo_root / ".venv"


@pytest.fixture
def rclpy_context():
    """An initialized rclpy Context of its own, shut down after the test."""
    import rclpy
    from rclpy.context import Context

    context = Context()
    rclpy.init(context=context)
    try:
        yield context
    finally:
        if context.ok():
            rclpy.shutdown(context=context)


@pytest.fixture
def suite():
    """A :class:`Suite`: nodes spun on one executor in a thread, closed after the test."""
    s = Suite()
    try:
        yield s
    finally:
        s.close()
