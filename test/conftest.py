"""Shared pytest fixtures of both halves of the test suite (keep this file small and ROS-free).

``test/lib``: the library alone (no rclpy, no cdpr_msgs, no colcon build needed);
``test/ros``: the nodes, messages, processes and the colcon install (its own conftest.py sets
up the ROS environment). Helpers live in ``test/helpers`` (``from helpers.waiting import
wait_for``), the independent oracles in ``test/oracles``; this file puts ``test/`` on the path
for both (pytest's default import mode inserts the directory of a conftest.py without
``__init__.py``).

``CDPR_TEST_NO_ROS=1`` refuses every import of ROS (rclpy, the message packages,
``cdpr_monitor.nodes``) in the test process: scripts/test.sh runs ``test/lib`` so first, which
proves that half needs no ROS build.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from helpers.no_ros import refuse_ros

REPO_ROOT = Path(__file__).resolve().parents[1]

if os.environ.get("CDPR_TEST_NO_ROS"):
    refuse_ros()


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
def venv_dir(repo_root: Path) -> Path:
    """The project's virtual environment (.venv at the repository top)."""
    return repo_root / ".venv"
