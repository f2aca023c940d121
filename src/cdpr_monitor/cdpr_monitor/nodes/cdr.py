"""Serialized (CDR, XCDR1) messages written and read directly: the CableState builder (message
and bytes), PoseStamped, the winch_sim's WinchState / joint_states writers, and the WinchState
reader of the certifier's intake.
"""

from __future__ import annotations

import array
import math
import struct
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from cdpr_msgs.msg import CableState

from ..model import Model
from ..pose_summary import BoxSummarizer, MidPose
from ..records import state_of_report
from ..tracker import SegmentReport
from ..winch import WinchSegment, bounds_from_fields
from .topics import FRAME


class CableStateBuilder:
    """The CableState of each segment report, built into one message object that is reused.

    Every field is written on every call (nothing of the previous report stays); publishing
    serializes the message at once, so filling it again after ``publish`` returns is safe.  A
    caller that keeps messages uses :func:`cable_state_msg` (a new message each call).  Labels
    and taut-cable lists are cached per configuration, arrays assigned as ``array.array`` in
    one go (building a fresh CableState and its sub-messages took about 20 us, the numpy
    calls and the SVD of the mid pose about 60 us more)."""

    def __init__(self, model: Model, msg: CableState | None = None) -> None:
        self.n_cables = model.n_cables
        self.boxes = BoxSummarizer(model)
        self.msg = CableState() if msg is None else msg
        self.msg.header.frame_id = FRAME
        self._zeros12 = np.zeros(12, dtype=np.float64)
        self._labels: dict[tuple[int, ...], array.array[int]] = {}
        self._cdr_labels: dict[tuple[int, ...], bytes] = {}
        self._layouts: dict[tuple[Any, ...], _StateLayout] = {}

    def _taut_array(self, taut: tuple[int, ...]) -> array.array[int]:
        got = self._labels.get(taut)
        if got is None:
            got = self._labels[taut] = array.array("B", taut)
        return got

    def build(self, report: SegmentReport) -> tuple[CableState, MidPose | None]:
        """The message of ``report`` (the builder's own) and the mid pose of its box (None
        without a certified box); the fields from :func:`cdpr_monitor.records.state_of_report`."""
        f = state_of_report(report, self.n_cables)
        msg = self.msg
        st = msg.header.stamp
        st.sec, st.nanosec = _stamp_ns(f.t_start)
        msg.sequence = f.sequence
        msg.t_start = f.t_start
        msg.t_end = f.t_end
        msg.status = f.status
        msg.reason = f.reason
        msg.configuration, msg.taut_cables = f.configuration, self._taut_array(f.taut)
        msg.subdivisions = f.subdivisions
        msg.bounds_t_start, msg.bounds_t_end = f.bounds_t_start, f.bounds_t_end
        v = report.verdict
        pose = msg.pose
        p, o, h = pose.position, pose.orientation, msg.position_half_width
        mid = None
        if v is not None and v.box is not None:
            box = self.boxes.summary(v.box)
            mid = box.mid
            p.x, p.y, p.z = mid.position
            o.x, o.y, o.z, o.w = mid.quaternion
            h.x, h.y, h.z = box.position_half_width
            msg.attachment_box_half_width[:] = box.half_width
        else:
            p.x = p.y = p.z = o.x = o.y = o.z = 0.0
            o.w = 1.0
            h.x = h.y = h.z = 0.0
            msg.attachment_box_half_width[:] = self._zeros12
        msg.tension_lower = array.array("d", f.tension_lo.tolist()) if f.tension_lo.size else _EMPTY_D
        msg.tension_upper = array.array("d", f.tension_hi.tolist()) if f.tension_hi.size else _EMPTY_D
        msg.slack_margin_lower = array.array("d", f.margin_lo.tolist()) if f.margin_lo.size else _EMPTY_D
        msg.slack_margin_upper = array.array("d", f.margin_hi.tolist()) if f.margin_hi.size else _EMPTY_D
        msg.near_taut_cables = array.array("B", f.near_taut) if f.near_taut else _EMPTY_B
        msg.near_taut_tolerance = f.near_taut_tolerance
        return msg, mid

    def serialize(self, report: SegmentReport) -> tuple[bytes, MidPose | None]:
        """The serialized CableState of ``report`` (the bytes ``serialize_message`` gives of
        :meth:`build`'s message, written directly) and the mid pose of its box (or None).

        One ``Struct.pack`` of the numbers with the constant parts of the message's layout,
        compiled once per reason, configuration, array sizes and near-taut cables
        (:func:`_state_layout`; at most :data:`MAX_LAYOUTS` kept)."""
        f = state_of_report(report, self.n_cables)
        v = report.verdict
        tl, th, ml, mh = f.tension_lo.tolist(), f.tension_hi.tolist(), f.margin_lo.tolist(), f.margin_hi.tolist()
        key = (f.reason, f.taut, len(tl), len(th), len(ml), len(mh), f.near_taut)
        lay = self._layouts.get(key)
        if lay is None:
            if len(self._layouts) >= MAX_LAYOUTS:
                self._layouts.clear()
            lay = self._layouts[key] = _state_layout(f.reason, self._cdr_label(f.taut, f.configuration),
                                                     (len(tl), len(th), len(ml), len(mh)), f.near_taut)
        mid = None
        if v is not None and v.box is not None:
            box = self.boxes.summary(v.box)
            mid = box.mid
            fields = (*mid.position, *mid.quaternion, *box.position_half_width, *box.half_width.tolist())
        else:
            fields = _NO_BOX
        a0, a1, a2, a3 = lay.arrays
        sec, nanosec = _stamp_ns(f.t_start)
        data = lay.struct.pack(_CDR_HEAD, sec, nanosec, lay.frame, f.sequence, f.t_start, f.t_end, f.bounds_t_start,
                               f.bounds_t_end, f.status, lay.label, *fields, a0, *tl, a1, *th, a2, *ml, a3, *mh,
                               lay.near, f.subdivisions, lay.tail, f.near_taut_tolerance)
        return data, mid

    def _cdr_label(self, taut: tuple[int, ...], text: str) -> bytes:
        """The serialized ``taut_cables`` (one-based ``taut``) + ``configuration`` (``text``):
        uint8[], then a string aligned to 4; cached per configuration."""
        got = self._cdr_labels.get(taut)
        if got is None:
            part = bytearray(_U32.pack(len(taut)) + bytes(taut))
            part += b"\x00" * (-len(part) % 4)  # the string after it is aligned to 4 (part starts aligned)
            part += _cdr_string(text)
            got = self._cdr_labels[taut] = bytes(part)
        return got


# --------------------------------------------------------------------------- CDR out
#
# The certifier publishes its CableState and PoseStamped of every segment as serialized bytes
# (``Publisher.publish(bytes)``): rclpy's conversion of a message object to C and its
# serialization cost about 55 us more per CableState at 1 kHz than publishing the bytes
# (measured with cold caches, one message per ms).  Layout: XCDR1 little endian as rmw_fastrtps
# writes it (encapsulation 00 01 00 00), each primitive aligned to its size relative to byte 4,
# strings as uint32 length (NUL included), bytes, NUL; sequences as uint32 count then the
# elements (an empty one without alignment after its count); padding bytes are zeros here
# (rmw_fastrtps leaves them unset).  ``serialize_message`` is no reference for the length: its
# buffers carry trailing bytes where a message holds empty sequences (docs/nodes.md, "Pitfall").
# test/ros/test_cable_state_build.py checks every field with rclpy's deserializer and the exact size
# with rosbags' (which refuses a wrong length), and the bytes a DDS round trip of the message
# object delivers.

_CDR_HEAD = b"\x00\x01\x00\x00"
_STAMP = struct.Struct("<iI")
_U32 = struct.Struct("<I")
_F64 = struct.Struct("<d")
_POSE7 = struct.Struct("<7d")


def _cdr_string(text: str) -> bytes:
    """A CDR string without its alignment: uint32 length (with the NUL), bytes, NUL."""
    data = text.encode()
    return _U32.pack(len(data) + 1) + data + b"\x00"


def _cdr_header(sec: int, nanosec: int, frame: bytes) -> bytearray:
    """Encapsulation and std_msgs/Header (``frame`` = :func:`_cdr_string` of the frame id)."""
    out = bytearray(_CDR_HEAD)
    out += _STAMP.pack(sec, nanosec)
    out += frame
    return out


def _align(out: bytearray, n: int) -> None:
    pad = -(len(out) - 4) % n
    if pad:
        out += b"\x00" * pad


_FRAME_CDR = _cdr_string(FRAME)


def stamp_ns(t: float) -> tuple[int, int]:
    """(sec, nanosec) of the header stamp of time ``t`` (s), as ``messages.stamp``."""
    ns = max(0, math.floor(t * 1e9 + 0.5))  # as stamp()
    return ns // 1_000_000_000, ns % 1_000_000_000


_stamp_ns = stamp_ns


def pose_stamped_cdr(t: float, mid: MidPose) -> bytes:
    """Serialized geometry_msgs/PoseStamped of the mid pose at time ``t`` (s; frame "world")."""
    out = _cdr_header(*_stamp_ns(t), _FRAME_CDR)
    _align(out, 8)
    out += _POSE7.pack(*mid.position, *mid.quaternion)
    return bytes(out)


class _StateLayout(NamedTuple):
    """A precompiled CableState layout: everything between the numbers, for one ``reason``,
    configuration, array sizes and near-taut cables (:func:`_state_layout`): the message is one
    ``Struct.pack`` of the numbers and these constant byte strings (padding included)."""

    struct: struct.Struct
    frame: bytes  # encapsulation ... padding before the uint64 sequence (after the stamp)
    label: bytes  # padding, reason, taut_cables, configuration, padding before the pose
    arrays: tuple[bytes, bytes, bytes, bytes]  # per float64[]: padding, count, padding
    near: bytes  # padding before subdivisions
    tail: bytes  # near_taut_cables (padding, count, bytes), padding before near_taut_tolerance


def _pad(at: int, n: int) -> bytes:
    """Zero bytes that align body offset ``at`` (bytes after the encapsulation) to ``n``."""
    return b"\x00" * (-at % n)


def _state_layout(reason: str, label: bytes, sizes: tuple[int, int, int, int],
                  near_taut: tuple[int, ...]) -> _StateLayout:
    """The layout of a CableState with these variable-size fields (``label``: the serialized
    ``taut_cables`` and ``configuration``, :meth:`CableStateBuilder._cdr_label`), by the rules of
    "CDR out" (the body offset ``at`` is counted from the byte after the encapsulation)."""
    fmt = ["<"]
    at = 8  # stamp (int32 sec, uint32 nanosec)
    frame = _FRAME_CDR + _pad(8 + len(_FRAME_CDR), 8)
    at += len(frame)
    fmt += ["4siI", f"{len(frame)}s", "Q4dB"]
    at += 41
    text = _pad(at, 4) + _cdr_string(reason)
    text += _pad(at + len(text), 4) + label
    text += _pad(at + len(text), 8)
    at += len(text)
    fmt += [f"{len(text)}s", "22d"]
    at += 22 * 8
    arrays = []
    for n in sizes:
        head = _pad(at, 4) + _U32.pack(n)
        if n:
            head += _pad(at + len(head), 8)
        arrays.append(head)
        at += len(head) + 8 * n
        fmt += [f"{len(head)}s", f"{n}d"]
    near = _pad(at, 4)
    at += len(near) + 4
    fmt += [f"{len(near)}s", "I"]
    tail = _pad(at, 4) + _U32.pack(len(near_taut)) + bytes(near_taut)
    tail += _pad(at + len(tail), 8)
    fmt += [f"{len(tail)}s", "d"]
    return _StateLayout(struct.Struct("".join(fmt)), frame, text, (arrays[0], arrays[1], arrays[2], arrays[3]),
                        near, tail)


#: CableState layouts a builder keeps (one per reason, configuration, sizes; a stream whose
#: reasons keep changing recompiles, about 10 us each)
MAX_LAYOUTS = 256


def _cdr_doubles(out: bytearray, values: list[float]) -> None:
    _align(out, 4)
    out += _U32.pack(len(values))
    if values:  # an empty sequence has no alignment after its count (as on the wire)
        _align(out, 8)
        out += struct.pack(f"<{len(values)}d", *values)


_SEQ_3D = struct.Struct("<Q3d")
_TICK = struct.Struct("<I?")
_2D = struct.Struct("<2d")


def _no_bounds_cdr(offset: int) -> bytes:
    """The bound fields of an exact WinchState (two empty arrays, two 0.0) serialized after
    ``offset`` bytes of message (relative alignment)."""
    out = bytearray(offset)
    _cdr_doubles(out, [])
    _cdr_doubles(out, [])
    _align(out, 8)
    out += _2D.pack(0.0, 0.0)
    return bytes(out[offset:])


_NO_BOUNDS = [_no_bounds_cdr(k) for k in range(8)]


class WinchCdr:
    """The serialized WinchState, rosgraph_msgs/Clock and sensor_msgs/JointState that winch_sim
    publishes per segment, written directly (see "CDR out"; rclpy's conversion of the three
    message objects was most of winch_sim's cost per segment).  ``joint_names``: the JointState
    names (constant)."""

    def __init__(self, inner_per_outer: int, joint_names: Sequence[str]) -> None:
        self.inner_per_outer = int(inner_per_outer)
        names = bytearray(_U32.pack(len(joint_names)))
        for name in joint_names:
            names += b"\x00" * (-len(names) % 4)  # each string aligned to 4 (relative to its start)
            names += _cdr_string(name)
        self._names = bytes(names)

    def messages(self, seg: WinchSegment, outer: tuple[int, bool] | None = None,
                 last: bool = False, joints: bool = True) -> tuple[bytes, bytes, bytes]:
        """(WinchState, Clock, JointState) of ``seg``: what :func:`winch_state_msg` gives,
        the clock at the segment start, and the joints (lengths, actuator velocities) stamped so
        (``b""`` unless ``joints``: not written when not published).
        ``outer``: the WinchState's ``(outer_tick, outer_update)`` where they do not follow from
        the sequence and ``inner_per_outer`` (joint_input); ``last``: its ``last_segment`` (the
        end of the run)."""
        sec, nanosec = _stamp_ns(seg.start)
        length, velocity = seg.length.tolist(), seg.velocity.tolist()
        out = _cdr_header(sec, nanosec, _FRAME_CDR)
        _align(out, 8)
        out += _SEQ_3D.pack(int(seg.sequence), float(seg.start), float(seg.duration), float(seg.time_constant))
        _cdr_doubles(out, length)
        _cdr_doubles(out, velocity)
        _cdr_doubles(out, seg.commanded.tolist())
        _align(out, 4)
        k = int(seg.sequence)
        out += _TICK.pack(*(outer or (k // self.inner_per_outer, k % self.inner_per_outer == 0)))
        if seg.bounded:
            le, ve, rng = seg.length_error, seg.velocity_error, seg.time_constant_range
            _cdr_doubles(out, [] if le is None else le.tolist())
            _cdr_doubles(out, [] if ve is None else ve.tolist())
            _align(out, 8)
            out += _2D.pack(*((0.0, 0.0) if rng is None else rng))
        else:
            out += _NO_BOUNDS[len(out) % 8]
        out += b"\x01" if last else b"\x00"  # bool last_segment
        clock = _CDR_HEAD + _STAMP.pack(sec, nanosec)
        return bytes(out), clock, self._joints(sec, nanosec, length, velocity) if joints else b""

    def _joints(self, sec: int, nanosec: int, position: list[float], velocity: list[float]) -> bytes:
        joints = _cdr_header(sec, nanosec, _FRAME_CDR)
        _align(joints, 4)
        joints += self._names
        _cdr_doubles(joints, position)
        _cdr_doubles(joints, velocity)
        _cdr_doubles(joints, [])  # effort
        return bytes(joints)

    def joint_state(self, t: float, position: Sequence[float], velocity: Sequence[float]) -> tuple[bytes, bytes]:
        """(JointState, Clock) at time ``t`` (s) with these positions and velocities (the
        ``joint_names`` order): what winch_sim publishes with ``output standard``."""
        sec, nanosec = _stamp_ns(t)
        return (self._joints(sec, nanosec, list(position), list(velocity)),
                _CDR_HEAD + _STAMP.pack(sec, nanosec))


# --------------------------------------------------------------------------- MarkerArray

_3I = struct.Struct("<3i")
_3D = struct.Struct("<3d")
_4F = struct.Struct("<4f")
_2F = struct.Struct("<2f")
_BOOL = struct.Struct("<?")


class _Body:
    """A serialized message being written (see "CDR out"): each value aligned to its size
    relative to the byte after the encapsulation; :meth:`put` returns where the value went."""

    def __init__(self) -> None:
        self.out = bytearray(_CDR_HEAD)

    def put(self, s: struct.Struct, *values: Any, align: int) -> int:
        _align(self.out, align)
        at = len(self.out)
        self.out += s.pack(*values)
        return at

    def string(self, text: str) -> None:
        _align(self.out, 4)
        self.out += _cdr_string(text)

    def octets(self, data: Any) -> None:
        self.put(_U32, len(data), align=4)
        self.out += bytes(data)

    def header(self, header: Any) -> int:
        at = self.put(_STAMP, header.stamp.sec, header.stamp.nanosec, align=4)
        self.string(header.frame_id)
        return at


class _MarkerPlaces(NamedTuple):
    """Where the numbers of one Marker that change from one publication to the next are in the
    serialized MarkerArray: its header stamp, pose, colour and each point."""

    stamp: int
    pose: int
    color: int
    points: tuple[int, ...]


def _marker(body: _Body, m: Any) -> _MarkerPlaces:
    """visualization_msgs/Marker ``m`` written into ``body`` (every field, in the .msg order)."""
    stamp = body.header(m.header)
    body.string(m.ns)
    body.put(_3I, m.id, m.type, m.action, align=4)
    p, o = m.pose.position, m.pose.orientation
    pose = body.put(_POSE7, p.x, p.y, p.z, o.x, o.y, o.z, o.w, align=8)
    body.put(_3D, m.scale.x, m.scale.y, m.scale.z, align=8)
    c = m.color
    color = body.put(_4F, c.r, c.g, c.b, c.a, align=4)
    body.put(_STAMP, m.lifetime.sec, m.lifetime.nanosec, align=4)
    body.put(_BOOL, m.frame_locked, align=1)
    body.put(_U32, len(m.points), align=4)
    points = tuple(body.put(_3D, q.x, q.y, q.z, align=8) for q in m.points)
    body.put(_U32, len(m.colors), align=4)
    for c in m.colors:
        body.put(_4F, c.r, c.g, c.b, c.a, align=4)
    body.string(m.texture_resource)
    body.header(m.texture.header)
    body.string(m.texture.format)
    body.octets(m.texture.data)
    body.put(_U32, len(m.uv_coordinates), align=4)
    for uv in m.uv_coordinates:
        body.put(_2F, uv.u, uv.v, align=4)
    body.string(m.text)
    body.string(m.mesh_resource)
    body.string(m.mesh_file.filename)
    body.octets(m.mesh_file.data)
    body.put(_BOOL, m.mesh_use_embedded_materials, align=1)
    return _MarkerPlaces(stamp, pose, color, points)


class MarkerArrayCdr:
    """The serialized visualization_msgs/MarkerArray of one MarkerArray object that a caller
    updates in place (the certifier's ``cable_markers``): written in full once, from ``msg``
    as it is when this is built; then :meth:`serialize` packs only the numbers that may change
    (each marker's header stamp, pose, colour and points) into a copy of those bytes.  What
    else the markers hold (how many, their points, strings, ids, types, scales) must stay as it
    was: :meth:`serialize` refuses (ValueError) a message whose marker or point counts changed.
    rclpy's conversion and serialization of the 9 markers of the CoGiRo case cost about 0.3 ms
    per publication."""

    def __init__(self, msg: Any) -> None:
        body = _Body()
        body.put(_U32, len(msg.markers), align=4)
        self.places = tuple(_marker(body, m) for m in msg.markers)
        self.template = bytes(body.out)

    def serialize(self, msg: Any) -> bytes:
        """The serialized ``msg`` (the MarkerArray this was built from, updated since)."""
        out = bytearray(self.template)
        markers = msg.markers
        if len(markers) != len(self.places):
            raise ValueError(f"MarkerArrayCdr: {len(markers)} markers, built for {len(self.places)}")
        pack3, pose7, color4, stamp2 = _3D.pack_into, _POSE7.pack_into, _4F.pack_into, _STAMP.pack_into
        for m, at in zip(markers, self.places):
            st = m.header.stamp
            stamp2(out, at.stamp, st.sec, st.nanosec)
            p, o = m.pose.position, m.pose.orientation
            pose7(out, at.pose, p.x, p.y, p.z, o.x, o.y, o.z, o.w)
            c = m.color
            color4(out, at.color, c.r, c.g, c.b, c.a)
            points = m.points
            if len(points) != len(at.points):
                raise ValueError(f"MarkerArrayCdr: marker {m.id} has {len(points)} points, built for {len(at.points)}")
            for q, where in zip(points, at.points):
                pack3(out, where, q.x, q.y, q.z)
        return bytes(out)


_EMPTY_D: array.array[float] = array.array("d")
_EMPTY_B: array.array[int] = array.array("B")
_NO_BOX = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0) + (0.0,) * 15  # identity pose, zero half-widths


def cable_state_msg(report: SegmentReport, model: Model) -> CableState:
    """The CableState of a segment report (a new message; see :class:`CableStateBuilder`)."""
    return CableStateBuilder(model).build(report)[0]


def header_sequence(data: bytes | bytearray | memoryview) -> int:
    """``sequence`` of a serialized (CDR) CableState or WinchState without deserializing it.

    Both start with ``std_msgs/Header header`` (int32 sec, uint32 nanosec, string frame_id)
    then ``uint64 sequence``: 4 bytes of encapsulation header (byte 1: 1 = little endian), then
    the fields aligned to their size relative to byte 4.  About 1 us against about 40 us for
    ``deserialize_message`` of a CableState (what a winch acknowledgement at 1 kHz costs)."""
    endian = "<" if data[1] & 1 else ">"
    (n,) = struct.unpack_from(endian + "I", data, 12)
    offset = 12 + n  # relative to byte 4: 4 + 4 + 4 + n
    offset += -offset % 8
    (seq,) = struct.unpack_from(endian + "Q", data, 4 + offset)
    return int(seq)


_FLOAT64 = np.dtype(np.float64)


def segment_from_cdr(data: bytes | bytearray | memoryview) -> WinchSegment | None:
    """The segment of a serialized WinchState (:func:`winch_state_from_cdr` without its
    ``last_segment``), or None where the direct reader does not apply."""
    got = winch_state_from_cdr(data)
    return None if got is None else got[0]


class _WinchStateLayout(NamedTuple):
    """Where the fields of a serialized WinchState are (byte offsets into the data)."""

    endian: str
    head: int  # uint64 sequence, float64 start, duration, actuator_time_constant
    arrays: tuple[tuple[int, int], ...]  # (offset, count) of length, actuator_velocity,
    # commanded_velocity, length_error, velocity_error
    time_constant_bounds: int  # float64 actuator_time_constant_min, _max
    last_segment: int | None  # bool last_segment (None: absent, a publisher built before it)
    count_places: tuple[int, ...] = ()  # uint32 counts of the five arrays


def _winch_state_layout(data: bytes | bytearray | memoryview) -> _WinchStateLayout | None:
    """The field offsets of a serialized (CDR, XCDR1) WinchState, or None where the layout does
    not add up or the encapsulation is another one.  After the 4 encapsulation bytes, alignments
    relative to byte 4: Header (int32, uint32, string), uint64 sequence, 3 float64, 3 x (uint32
    count, float64[count] aligned to 8), uint32 outer_tick, bool outer_update, 2 x float64[]
    (length_error, velocity_error), 2 float64, bool last_segment."""
    if len(data) < 16 or data[0] != 0 or data[1] > 1:
        return None
    endian = "<" if data[1] & 1 else ">"
    size = len(data) - 4
    (n,) = struct.unpack_from(endian + "I", data, 12)
    off = 12 + n
    off += -off % 8
    if off + 32 > size:
        return None
    head = 4 + off
    off += 32
    arrays = []
    places: list[int] = []
    for k in range(5):
        if k == 3:
            off += -off % 4
            if off + 5 > size:
                return None
            off += 5  # uint32 outer_tick, bool outer_update
        off += -off % 4
        if off + 4 > size:
            return None
        places.append(4 + off)
        (count,) = struct.unpack_from(endian + "I", data, 4 + off)
        off += 4
        if count:
            off += -off % 8
            if off + 8 * count > size:
                return None
        arrays.append((4 + off, int(count)))
        off += 8 * count
    off += -off % 8
    if off + 16 > size:
        return None
    bounds = 4 + off
    off += 16
    return _WinchStateLayout(endian, head, tuple(arrays), bounds, 4 + off if off < size else None, tuple(places))


class _KnownLayout(NamedTuple):
    """A WinchState layout seen before, and what identifies it: the message size, the
    encapsulation byte, and the frame_id length and the five array counts as ``check`` reads
    them (every offset of a layout follows from these, in order)."""

    size: int
    endian: int
    check: struct.Struct
    expect: tuple[int, ...]
    layout: _WinchStateLayout


def _known(data: bytes | bytearray | memoryview, layout: _WinchStateLayout) -> _KnownLayout:
    """The :class:`_KnownLayout` of ``layout``, read from ``data``."""
    fmt, at = layout.endian, 0
    for place in (12, *layout.count_places):  # the frame_id's length, then the array counts
        fmt += f"{place - at}xI"
        at = place + 4
    check = struct.Struct(fmt)
    return _KnownLayout(len(data), data[1], check, check.unpack_from(data), layout)


#: the WinchState layout of the last message read (a stream keeps one): replaced at once, as a whole
_last_layout: list[_KnownLayout | None] = [None]


def _layout_of(data: bytes | bytearray | memoryview) -> _WinchStateLayout | None:
    """:func:`_winch_state_layout`, or the last one if ``data`` has it (its size, encapsulation,
    frame_id length and array counts): one ``unpack_from`` instead of the walk."""
    known = _last_layout[0]
    if known is not None and len(data) == known.size and data[1] == known.endian and data[0] == 0 \
            and known.check.unpack_from(data) == known.expect:
        return known.layout
    layout = _winch_state_layout(data)
    if layout is not None:
        _last_layout[0] = _known(data, layout)
    return layout


def winch_state_from_cdr(data: bytes | bytearray | memoryview) -> tuple[WinchSegment, bool] | None:
    """The segment and ``last_segment`` (end of the run) of a serialized (CDR, XCDR1) WinchState
    read directly with ``struct`` and ``numpy.frombuffer``, or None where this reader does not
    apply (another encapsulation, an empty array, sizes that do not add up): then deserialize it
    with rclpy.

    What :func:`segment_from_msg` of ``deserialize_message(data, WinchState)`` gives, at a
    fraction of the cost (measured: rclpy's deserialization and the message's construction were
    the certifier's largest cost after the tracker and the publications).  ``last_segment`` is
    False in the WinchStates of publishers built before it was added (see
    :func:`_winch_state_layout`)."""
    layout = _layout_of(data)
    if layout is None or any(count == 0 for _, count in layout.arrays[:3]):
        return None
    seq, start, duration, t_a = struct.unpack_from(layout.endian + "Q3d", data, layout.head)
    dtype = np.dtype(layout.endian + "f8")
    arrays: list[Any] = []
    for k, (offset, count) in enumerate(layout.arrays):
        if k >= 3 and count == 0:
            arrays.append(_EMPTY_D)
            continue
        view = np.frombuffer(data, dtype=dtype, count=count, offset=offset)
        # WinchSegment copies the state arrays; the error arrays are kept: copied here
        arrays.append(view if k < 3 and dtype == _FLOAT64 else view.astype(np.float64))
    t_min, t_max = struct.unpack_from(layout.endian + "2d", data, layout.time_constant_bounds)
    last = layout.last_segment is not None and data[layout.last_segment] != 0
    errors = arrays[3:]
    bounds = bounds_from_fields(errors[0], errors[1], t_min, t_max) if (
        len(errors[0]) or len(errors[1]) or t_min != 0.0 or t_max != 0.0) else {}
    return WinchSegment(sequence=int(seq), start=float(start), duration=float(duration), time_constant=float(t_a),
                        length=arrays[0], velocity=arrays[1], commanded=arrays[2], **bounds), bool(last)


def winch_state_last_segment(data: bytes | bytearray | memoryview) -> bool:
    """``last_segment`` of a serialized (CDR, XCDR1) WinchState without building its segment
    (the recorder reads it from each one it records): False where it is absent or the layout
    does not add up (see :func:`_winch_state_layout`)."""
    layout = _winch_state_layout(data)
    return layout is not None and layout.last_segment is not None and bool(data[layout.last_segment])


