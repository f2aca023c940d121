"""Fixtures of the ROS half of the tests (test/ros): the nodes, the messages, processes and the
colcon install. scripts/test.sh sources .venv/bin/cdpr-env (venv + install/setup.bash) before
calling pytest. Helpers: ``helpers.ros`` (Suite, Listener), ``helpers.procs`` (Proc),
``helpers.waiting`` (wait_for, settle).
"""

from __future__ import annotations

import os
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

from helpers.ros import Suite  # noqa: E402  (after the environment above is set)


@pytest.fixture(scope="session")
def install_dir(repo_root: Path) -> Path:
    """The colcon install base (install/ at the repository top)."""
    path = repo_root / "install"
    if not (path / "setup.bash").is_file():
        pytest.fail("install/setup.bash missing: run scripts/setup.sh first")
    return path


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
