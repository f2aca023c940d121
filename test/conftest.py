"""Shared pytest fixtures of the cdpr_monitor test suite (keep this file small).

The suite runs against the colcon install: scripts/test.sh sources .venv/bin/cdpr-env
(venv + install/setup.bash) before calling pytest.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

# ROS 2 isolation, set before any rclpy.init(): a per-session domain id (from the pid) so
# that concurrent test runs on one machine do not talk to each other, and discovery on
# loopback only. ROS_LOCALHOST_ONLY is deprecated in Jazzy (a warning if set):
# ROS_AUTOMATIC_DISCOVERY_RANGE replaces it.
os.environ["ROS_DOMAIN_ID"] = str(1 + os.getpid() % 100)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_LOCALHOST_ONLY", None)
os.environ.pop("ROS_STATIC_PEERS", None)
# Fast DDS over UDP loopback only: its shared-memory transport leaves segments in /dev/shm
# when a process dies, and stale ones made a new subscriber in a later run receive nothing
# (seen here: test_certifier_restarted_mid_run failed until /dev/shm/fastrtps_* was cleared).
os.environ["FASTDDS_BUILTIN_TRANSPORTS"] = "UDPv4"

REPO_ROOT = Path(__file__).resolve().parents[1]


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
    """test_nodes.Suite: nodes spun on one executor in a thread, closed after the test."""
    from test_nodes import Suite

    s = Suite()
    try:
        yield s
    finally:
        s.close()
