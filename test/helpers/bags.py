"""Made-up bags for the bag tests (rosbags' type store and cdpr_monitor.bagio; no ROS graph
needed, ROS-free)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cdpr_monitor import bagio


def winch(store, seq: int):
    """A rosbags ``cdpr_msgs/msg/WinchState`` of sequence ``seq`` (8 cables, made-up values)."""
    T = store.types
    header = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=0, nanosec=seq), frame_id="world")
    arr = np.full(8, float(seq))
    return T["cdpr_msgs/msg/WinchState"](header=header, sequence=seq, segment_start=seq * 1e-3,
                                         segment_duration=1e-3, actuator_time_constant=5e-3, length=arr + 10.0,
                                         actuator_velocity=arr, commanded_velocity=-arr, outer_tick=seq // 10,
                                         outer_update=seq % 10 == 0, length_error=np.zeros(0),
                                             velocity_error=np.zeros(0), actuator_time_constant_min=0.0,
                                             actuator_time_constant_max=0.0, last_segment=False)


def write(path: Path, n: int, **kwargs) -> bagio.BagWriter:
    """A bag at ``path`` with ``n`` WinchStates on /winch_state, 1 ms apart (not closed)."""
    store = bagio.typestore()
    w = bagio.BagWriter(path, **kwargs)
    w.add_topic("/winch_state", "cdpr_msgs/msg/WinchState", bagio.qos_yaml([bagio.qos_dict(depth=1000)]))
    for k in range(n):
        w.write("/winch_state", store.serialize_cdr(winch(store, k), "cdpr_msgs/msg/WinchState"), 1_000_000 * k)
    return w
