"""What counts as ROS for the ROS-free half of the tests (test/lib), and the import guard that
``CDPR_TEST_NO_ROS=1`` installs (test/conftest.py): every import of rclpy, a message package,
the rosidl runtime or ``cdpr_monitor.nodes`` then fails. ROS-free itself."""

from __future__ import annotations

import importlib.abc
import sys
from typing import Any

#: top-level modules of ROS 2 (the PyPI wheels and the colcon build); ``*_msgs`` and ``rosidl_*`` too
ROS_MODULES = ("rclpy", "rpyutils", "rosbag2_py", "launch", "launch_ros", "ament_index_python",
               "rcl_interfaces", "builtin_interfaces", "cdpr_msgs")
#: the helpers of the ROS half
ROS_HELPERS = ("helpers.ros", "helpers.procs")


def is_ros_module(name: str) -> bool:
    """A module of ROS 2, of the node layer (``cdpr_monitor.nodes``) or a ROS helper of the tests."""
    top = name.split(".")[0]
    return (top in ROS_MODULES or top.endswith("_msgs") or top.startswith("rosidl_")
            or any(name == m or name.startswith(m + ".") for m in ("cdpr_monitor.nodes", *ROS_HELPERS)))


class RefuseRos(importlib.abc.MetaPathFinder):
    """Makes every import of a ROS module fail, naming the variable that asked for it."""

    def find_spec(self, name: str, path: Any = None, target: Any = None) -> None:
        if is_ros_module(name):
            raise ModuleNotFoundError(f"No module named {name!r}: CDPR_TEST_NO_ROS is set (the ROS-free half "
                                      "of the tests imports no ROS)", name=name)


def refuse_ros() -> None:
    """Install :class:`RefuseRos` first on ``sys.meta_path`` (once)."""
    if not any(isinstance(f, RefuseRos) for f in sys.meta_path):
        sys.meta_path.insert(0, RefuseRos())
