"""Messages of the suite built from the library's results (and back): times, labels, WinchState,
ConfigurationChange, Pose, GAP CableStates, Withdrawals and the diagnostics array.

Times in message headers are *simulated* time (the segment times), frame "world".
"""

from __future__ import annotations

import array
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Pose

from cdpr_msgs.msg import CableState, ConfigurationChange, WinchState, Withdrawal

from ..certify import Status
from ..kinematics import quaternion_from_rotation as _quaternion
from ..params import configuration_label
from ..records import Change as ChangeRecord
from ..records import change_of_event, withdrawn_of
from ..stream import WithdrawnVerdict
from ..tracker import ConfigurationChange as Change
from ..tracker import SegmentReport
from ..winch import WinchSegment, bounds_from_fields
from .topics import FRAME


def diagnostic_array(node: Any, status: DiagnosticStatus) -> DiagnosticArray:
    """The ``/diagnostics`` message of ``node``: header stamp from the node's clock (ROS time:
    the simulated time of ``/clock`` with ``use_sim_time``, else the system time), ``frame_id``
    :data:`FRAME`, the one status."""
    out = DiagnosticArray()
    out.header.stamp = node.get_clock().now().to_msg()
    out.header.frame_id = FRAME
    out.status = [status]
    return out


def stamp(t: float) -> Time:
    """builtin_interfaces/Time of a non-negative time in s (floor to the nanosecond)."""
    ns = max(0, math.floor(t * 1e9 + 0.5))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def seconds(t: Time) -> float:
    """A ``builtin_interfaces/Time`` in s."""
    return float(t.sec) + 1e-9 * float(t.nanosec)


def one_based(indices: Sequence[int] | None) -> list[int]:
    """Zero-based cable indices as sorted one-based cable numbers (the messages' convention)."""
    return [int(i) + 1 for i in sorted(indices)] if indices else []


def label(indices: Sequence[int] | None, n_cables: int) -> str:
    """The configuration label of zero-based cable indices ("" for none)."""
    return configuration_label(indices, n_cables) if indices else ""


# --------------------------------------------------------------------------- WinchState


def winch_state_msg(seg: WinchSegment, inner_per_outer: int, msg: WinchState | None = None,
                    last: bool = False) -> WinchState:
    """The WinchState of a segment: a new message, or ``msg`` with every field overwritten (a
    publisher that serializes it at once can reuse one message); ``last``: ``last_segment``."""
    if msg is None:
        msg = WinchState()
    ns = max(0, math.floor(seg.start * 1e9 + 0.5))  # as stamp(), in place
    st = msg.header.stamp
    st.sec, st.nanosec = ns // 1_000_000_000, ns % 1_000_000_000
    msg.header.frame_id = FRAME
    msg.sequence = int(seg.sequence)
    msg.segment_start = float(seg.start)
    msg.segment_duration = float(seg.duration)
    msg.actuator_time_constant = float(seg.time_constant)
    msg.length = array.array("d", seg.length.tolist())
    msg.actuator_velocity = array.array("d", seg.velocity.tolist())
    msg.commanded_velocity = array.array("d", seg.commanded.tolist())
    msg.outer_tick = int(seg.sequence // inner_per_outer)
    msg.outer_update = bool(seg.sequence % inner_per_outer == 0)
    le, ve, rng = seg.length_error, seg.velocity_error, seg.time_constant_range
    msg.length_error = array.array("d") if le is None else array.array("d", le.tolist())
    msg.velocity_error = array.array("d") if ve is None else array.array("d", ve.tolist())
    msg.actuator_time_constant_min, msg.actuator_time_constant_max = (0.0, 0.0) if rng is None else rng
    msg.last_segment = bool(last)
    return msg


def _float64s(values: Any) -> np.ndarray:
    if isinstance(values, array.array) and values.typecode == "d":
        return np.frombuffer(values, dtype=np.float64).copy()
    return np.array(values, dtype=np.float64)


def segment_from_msg(msg: WinchState) -> WinchSegment:
    """The segment of a WinchState (with its measurement bounds, if any), unchecked
    (:meth:`cdpr_monitor.stream.StreamMonitor.validate` checks it)."""
    return WinchSegment(
        sequence=int(msg.sequence),
        start=float(msg.segment_start),
        duration=float(msg.segment_duration),
        time_constant=float(msg.actuator_time_constant),
        length=_float64s(msg.length),
        velocity=_float64s(msg.actuator_velocity),
        commanded=_float64s(msg.commanded_velocity),
        **bounds_from_fields(msg.length_error, msg.velocity_error,
                             msg.actuator_time_constant_min, msg.actuator_time_constant_max),
    )


# --------------------------------------------------------------------------- verdicts


def change_msg(ev: Change, n_cables: int) -> ConfigurationChange:
    """The ConfigurationChange of a tracker event (fields from
    :func:`cdpr_monitor.records.change_of_event`)."""
    return _change_msg(change_of_event(ev, n_cables))


def _change_msg(f: ChangeRecord) -> ConfigurationChange:
    """The ConfigurationChange of a change record."""
    msg = ConfigurationChange()
    msg.header.stamp = stamp(f.t_lower)
    msg.header.frame_id = FRAME
    msg.t_lower = f.t_lower
    msg.t_upper = f.t_upper
    msg.configuration_before = f.before
    msg.configuration_after = f.after
    msg.taut_before = list(f.taut_before)
    msg.taut_after = list(f.taut_after)
    msg.cause = f.cause
    msg.cable = f.cable
    msg.certified = f.certified
    msg.reason = f.reason
    msg.cables_taut = list(f.became_taut)
    msg.cables_slack = list(f.became_slack)
    return msg


def pose_msg(position: np.ndarray, rotation: np.ndarray) -> Pose:
    """A ``geometry_msgs/Pose`` of a position (m, world frame) and a rotation matrix (platform to world)."""
    pose = Pose()
    p, o = pose.position, pose.orientation
    p.x, p.y, p.z = np.asarray(position, dtype=np.float64).tolist()
    o.x, o.y, o.z, o.w = _quaternion(rotation)
    return pose


def gap_state_msg(sequence: int, t_start: float, t_end: float, reason: str) -> CableState:
    """CableState with status GAP: nothing is certified for this segment.

    The interval is ordered: a segment of negative or NaN duration (refused data) gives
    ``t_end = t_start`` (an empty span at its stated start), never ``t_end < t_start``."""
    if math.isfinite(t_start) and not t_end >= t_start:
        t_end = t_start
    msg = CableState()
    msg.header.stamp = stamp(t_start if math.isfinite(t_start) else 0.0)
    msg.header.frame_id = FRAME
    msg.sequence = int(sequence)
    msg.t_start = float(t_start)
    msg.t_end = float(t_end)
    msg.status = int(Status.GAP)
    msg.reason = reason
    return msg


def withdrawal_msg(rep: SegmentReport | None, sequence: int, revealed_by: int, reason: str,
                   n_cables: int) -> Withdrawal:
    """The Withdrawal of the verdict on segment ``sequence`` (its report ``rep``, with the
    configuration changes published with it; None if the report is not known: then only the
    sequence is named), revealed by segment ``revealed_by`` (fields from
    :func:`cdpr_monitor.records.withdrawn_of`)."""
    f = withdrawn_of(WithdrawnVerdict(int(sequence), int(revealed_by), reason, rep), n_cables)
    msg = Withdrawal()
    msg.header.frame_id = FRAME
    msg.sequences = list(f.sequences)
    msg.revealed_by = f.revealed_by
    msg.reason = f.reason
    if rep is not None:
        msg.t_start, msg.t_end = f.t_start, f.t_end
        msg.statuses = [int(s) for s in f.statuses]
        msg.changes = [_change_msg(c) for c in f.changes]
        msg.header.stamp = stamp(f.t_start if math.isfinite(f.t_start) else 0.0)
    return msg


#: what rclpy's graph look-ups give for the node of an endpoint whose participant is not known
#: (not discovered yet, or a DDS writer that is no ROS node)
