"""The hand-written CDR writers and readers of nodes/cdr.py checked field by field against the
.msg definitions.

An independent reference serializer here reads the ``.msg`` files (msg_defs/ for cdpr_msgs, the
installed ``share/<package>/msg`` for the standard ones: field names, types, order, fixed and
unbounded arrays, strings, nested messages) and writes XCDR1 little endian by the rules
(encapsulation 00 01 00 00, each primitive aligned to its size relative to byte 4, strings as
uint32 length with the NUL, sequences as uint32 count then the elements, zero padding).  For
every hand-written writer, on random values (arrays of random sizes, strings of random length
and characters): its bytes equal the reference serializer's bytes of the rclpy-built message of
the same values (nodes/messages.py or the builder's message), and rclpy's
``deserialize_message`` of its bytes equals that message.  The readers (``winch_state_from_cdr``,
``header_sequence``) read the reference bytes of random messages back to their fields.
"""

from __future__ import annotations

import array
import dataclasses
import random
import struct
import sys
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, PoseStamped
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from cdpr_monitor import params, runner
from cdpr_monitor.nodes import cdr, messages
from cdpr_monitor.nodes.topics import FRAME
from cdpr_monitor.pose_summary import MidPose
from cdpr_monitor.verdict import SegmentReport, Status
from cdpr_monitor.winch import WinchSegment
from cdpr_msgs.msg import CableState, WinchState

pytestmark = pytest.mark.ros

REPO = Path(__file__).resolve().parents[2]
MSG_DEFS = REPO / "msg_defs"

#: primitive -> (struct code, size)
PRIMITIVES = {"bool": ("?", 1), "byte": ("B", 1), "char": ("B", 1), "uint8": ("B", 1), "int8": ("b", 1),
              "int16": ("h", 2), "uint16": ("H", 2), "int32": ("i", 4), "uint32": ("I", 4),
              "int64": ("q", 8), "uint64": ("Q", 8), "float32": ("f", 4), "float64": ("d", 8)}


class Field(NamedTuple):
    """One field of a .msg: base type ('float64', 'string', 'pkg/Type'), name, and array
    size (None: not an array; -1: unbounded or bounded sequence; n: fixed array)."""

    type: str
    name: str
    array: int | None


def _msg_file(full: str) -> Path:
    pkg, name = full.split("/")
    local = MSG_DEFS / pkg / "msg" / f"{name}.msg"
    if local.is_file():
        return local
    for root in (Path(sys.prefix) / "share", *(Path(p) / "share" for p in sys.path if p)):
        f = root / pkg / "msg" / f"{name}.msg"
        if f.is_file():
            return f
    raise FileNotFoundError(f"no .msg for {full}")


def parse_msg(full: str) -> list[Field]:
    """The fields of message type ``full`` ('pkg/Name') from its .msg file, in order (constants
    and comments skipped)."""
    pkg = full.split("/")[0]
    out = []
    for line in _msg_file(full).read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        kind, rest = line.split(None, 1)
        name = rest.split()[0]
        if "=" in name or (len(rest.split()) > 1 and rest.split()[1].startswith("=")):
            continue  # a constant
        size: int | None = None
        if "[" in kind:
            kind, bracket = kind.split("[", 1)
            bracket = bracket.rstrip("]")
            size = -1 if bracket == "" or bracket.startswith("<=") else int(bracket)
        kind = kind.split("<=")[0]  # bounded string
        if kind not in PRIMITIVES and kind not in ("string", "wstring"):
            kind = kind if "/" in kind else ("std_msgs/Header" if kind == "Header" else f"{pkg}/{kind}")
        out.append(Field(kind, name, size))
    return out


class Writer:
    """XCDR1 little endian, alignment relative to the start of the body (after the 4 bytes of
    encapsulation), zero padding."""

    def __init__(self) -> None:
        self.body = bytearray()

    def align(self, n: int) -> None:
        self.body += b"\x00" * (-len(self.body) % n)

    def primitive(self, kind: str, value: Any) -> None:
        code, size = PRIMITIVES[kind]
        self.align(size)
        self.body += struct.pack("<" + code, value)

    def string(self, text: str) -> None:
        data = text.encode()
        self.primitive("uint32", len(data) + 1)
        self.body += data + b"\x00"

    def value(self, kind: str, value: Any) -> None:
        if kind in PRIMITIVES:
            self.primitive(kind, value)
        elif kind == "string":
            self.string(value)
        else:
            self.message(kind, value)

    def message(self, full: str, msg: Any) -> None:
        for f in parse_msg(full):
            v = getattr(msg, f.name)
            if f.array is None:
                self.value(f.type, v)
                continue
            items = list(v)
            if f.array >= 0:
                assert len(items) == f.array, (full, f.name, len(items))
            else:
                self.primitive("uint32", len(items))
            for item in items:
                self.value(f.type, item)


def reference_cdr(full: str, msg: Any) -> bytes:
    """The serialized ``msg`` of type ``full`` written from its .msg definition."""
    w = Writer()
    w.message(full, msg)
    return b"\x00\x01\x00\x00" + bytes(w.body)


def _ros_name(cls: type) -> str:
    mod = cls.__module__.split(".")[0]
    return f"{mod}/{cls.__name__}"


@pytest.mark.parametrize("cls", [CableState, WinchState, PoseStamped, JointState, Clock],
                         ids=lambda c: c.__name__)
def test_the_msg_parser_reads_the_definitions_as_rosidl_does(cls: type) -> None:
    """The reference serializer's reading of the .msg (names, order, types) is what rosidl
    generated for the message class (``get_fields_and_field_types``)."""
    got = {}
    for f in parse_msg(_ros_name(cls)):
        base = {"float64": "double", "float32": "float", "bool": "boolean", "byte": "octet"}.get(f.type, f.type)
        got[f.name] = base if f.array is None else (f"sequence<{base}>" if f.array < 0 else f"{base}[{f.array}]")
    assert got == cls.get_fields_and_field_types()  # type: ignore[attr-defined]


# --------------------------------------------------------------------------- random values

def _text(rng: random.Random) -> str:
    alphabet = "abcXYZ 0123_-/:é°∆"
    return "".join(rng.choice(alphabet) for _ in range(rng.randrange(0, 23)))


def _floats(rng: random.Random, n: int) -> np.ndarray:
    return np.array([rng.uniform(-1e3, 1e3) * 10.0 ** rng.randrange(-12, 4) for _ in range(n)])


def _segment(rng: random.Random, top: int = 2**32) -> WinchSegment:
    """A random segment, sequence below ``top`` (uint32 outer_tick = sequence // inner_per_outer)."""
    n = rng.randrange(1, 13)
    seg = WinchSegment(sequence=rng.randrange(0, top), start=rng.uniform(0.0, 1e6), duration=rng.uniform(1e-6, 1.0),
                       time_constant=rng.uniform(1e-4, 1.0), length=np.abs(_floats(rng, n)) + 0.1,
                       velocity=_floats(rng, n), commanded=_floats(rng, n))
    if rng.random() < 0.6:
        seg = seg.with_bounds(np.abs(_floats(rng, n)) * 1e-6, np.abs(_floats(rng, n)) * 1e-6,
                              rng.choice((0.0, 0.1)))
    return seg


SEEDS = range(40)


@pytest.mark.parametrize("seed", SEEDS)
def test_winch_state_clock_joint_state_writers(seed: int) -> None:
    """WinchCdr.messages / joint_state (winch_sim, joint_input) against the .msg layout and the
    rclpy-built WinchState (messages.winch_state_msg), Clock and JointState."""
    rng = random.Random(seed)
    outer = (rng.randrange(0, 2**32), rng.random() < 0.5) if rng.random() < 0.5 else None
    seg = _segment(rng, 2**32 if outer is None else 2**64)
    n = seg.length.size
    inner = rng.randrange(1, 50)
    names = [_text(rng) or "j" for _ in range(n)]
    writer = cdr.WinchCdr(inner, names)
    last = rng.random() < 0.3
    winch, clock, joints = writer.messages(seg, outer, last)

    w = messages.winch_state_msg(seg if outer is None else dataclasses.replace(seg, sequence=0), inner, last=last)
    if outer is not None:
        w.sequence = seg.sequence
        w.outer_tick, w.outer_update = outer
    assert winch == reference_cdr("cdpr_msgs/WinchState", w)
    assert deserialize_message(winch, WinchState) == w
    c = Clock(clock=messages.stamp(seg.start))
    assert clock == reference_cdr("rosgraph_msgs/Clock", c) and deserialize_message(clock, Clock) == c
    j = JointState(name=names, position=seg.length.tolist(), velocity=seg.velocity.tolist())
    j.header.stamp, j.header.frame_id = messages.stamp(seg.start), FRAME
    assert joints == reference_cdr("sensor_msgs/JointState", j) and deserialize_message(joints, JointState) == j

    t = rng.uniform(0.0, 1e5)
    pos, vel = _floats(rng, n).tolist(), _floats(rng, n).tolist()
    joints2, clock2 = writer.joint_state(t, pos, vel)
    j2 = JointState(name=names, position=pos, velocity=vel)
    j2.header.stamp, j2.header.frame_id = messages.stamp(t), FRAME
    assert joints2 == reference_cdr("sensor_msgs/JointState", j2)
    assert clock2 == reference_cdr("rosgraph_msgs/Clock", Clock(clock=messages.stamp(t)))


@pytest.mark.parametrize("seed", SEEDS)
def test_winch_state_reader(seed: int) -> None:
    """winch_state_from_cdr and header_sequence read the .msg layout's bytes of a random
    WinchState (its frame_id of random length moves every later field) back to its fields."""
    rng = random.Random(seed)
    seg = _segment(rng)
    w = messages.winch_state_msg(seg, rng.randrange(1, 50), last=rng.random() < 0.5)
    w.header.frame_id = _text(rng)
    w.sequence = rng.randrange(0, 2**64)
    data = reference_cdr("cdpr_msgs/WinchState", w)
    got = cdr.winch_state_from_cdr(data)
    assert got is not None
    back, last = got
    ref = messages.segment_from_msg(w)
    assert last == w.last_segment and cdr.winch_state_last_segment(data) == w.last_segment
    assert (back.sequence, back.start, back.duration, back.time_constant) == (
        ref.sequence, ref.start, ref.duration, ref.time_constant)
    assert np.array_equal(back.packed, ref.packed)
    assert cdr.header_sequence(data) == w.sequence


@pytest.fixture(scope="module")
def reports() -> tuple[Any, list[SegmentReport]]:
    setup = runner.build(params.load_case())
    out = [setup.tracker.process(seg) for seg in setup.controller.segments(0.12)]
    out.append(SegmentReport(7, 0.5, 0.501, Status.FAILED, None, None, (), 0, "no configuration"))
    return setup.model, out


def _random_report(rng: random.Random, rep: SegmentReport, n: int) -> SegmentReport:
    taut = tuple(sorted(rng.sample(range(n), rng.randrange(0, n + 1))))
    status = rng.choice(list(Status)) if rep.verdict is not None else rep.status
    if rep.verdict is not None and rng.random() < 0.5:  # near-taut cables (NEAR_TAUT), 0 to 3 of them
        status = Status.NEAR_TAUT
        rep = rep._replace(verdict=rep.verdict._replace(near_taut=tuple(rng.sample(range(n), rng.randrange(0, 4)))))
    return rep._replace(sequence=rng.randrange(0, 2**63), t_start=rng.uniform(0.0, 1e5), t_end=rng.uniform(0.0, 1e5),
                        status=status, taut=taut, subdivisions=rng.randrange(0, 2**32), reason=_text(rng),
                        near_taut_tolerance=rng.uniform(0.0, 1e-6))


@pytest.mark.parametrize("seed", SEEDS)
def test_cable_state_and_pose_writers(reports: tuple[Any, list[SegmentReport]], seed: int) -> None:
    """CableStateBuilder.serialize and pose_stamped_cdr against the .msg layout and the
    rclpy-built CableState (CableStateBuilder.build) and PoseStamped."""
    model, reps = reports
    rng = random.Random(seed)
    builder = cdr.CableStateBuilder(model)
    for rep in rng.sample(reps, 5) + [reps[-1]]:
        rep = _random_report(rng, rep, model.n_cables)
        data, mid = builder.serialize(rep)
        msg, mid2 = builder.build(rep)
        assert data == reference_cdr("cdpr_msgs/CableState", msg), rep
        assert deserialize_message(data, CableState) == msg
        assert (mid is None) == (mid2 is None)
        if mid is None:
            continue
        t = rng.uniform(0.0, 1e5)
        pose = PoseStamped()
        pose.header.stamp, pose.header.frame_id = messages.stamp(t), FRAME
        p, o = pose.pose.position, pose.pose.orientation
        p.x, p.y, p.z = mid.position
        o.x, o.y, o.z, o.w = mid.quaternion
        raw = cdr.pose_stamped_cdr(t, mid)
        assert raw == reference_cdr("geometry_msgs/PoseStamped", pose)
        assert deserialize_message(raw, PoseStamped) == pose


def test_pose_writer_random_poses() -> None:
    rng = random.Random(7)
    for _ in range(50):
        q = np.array([rng.gauss(0, 1) for _ in range(4)])
        pos = _floats(rng, 3).tolist()
        quat = (q / np.linalg.norm(q)).tolist()
        mid = MidPose((pos[0], pos[1], pos[2]), (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
                      (quat[0], quat[1], quat[2], quat[3]))
        t = rng.uniform(0.0, 1e9)
        pose = PoseStamped()
        pose.header.stamp, pose.header.frame_id = messages.stamp(t), FRAME
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = mid.position
        o = pose.pose.orientation
        o.x, o.y, o.z, o.w = mid.quaternion
        raw = cdr.pose_stamped_cdr(t, mid)
        assert raw == reference_cdr("geometry_msgs/PoseStamped", pose)
        assert deserialize_message(raw, PoseStamped) == pose


def test_reference_serializer_is_rclpy_s_where_rclpy_is_exact() -> None:
    """The reference serializer agrees with rclpy's deserializer on a message with every kind
    of field (a check of the checker): strings, fixed and unbounded arrays, nested messages."""
    rng = random.Random(3)
    for _ in range(20):
        m = CableState()
        m.header.frame_id = _text(rng)
        m.header.stamp = Time(sec=rng.randrange(0, 2**31), nanosec=rng.randrange(0, 10**9))
        m.sequence, m.status, m.reason = rng.randrange(0, 2**64), rng.randrange(0, 256), _text(rng)
        m.taut_cables = array.array("B", [rng.randrange(0, 256) for _ in range(rng.randrange(0, 9))])
        m.configuration = _text(rng)
        m.attachment_box_half_width = _floats(rng, 12)
        m.tension_lower = array.array("d", _floats(rng, rng.randrange(0, 9)).tolist())
        m.slack_margin_upper = array.array("d", _floats(rng, rng.randrange(0, 3)).tolist())
        m.subdivisions = rng.randrange(0, 2**32)
        m.near_taut_cables = array.array("B", [rng.randrange(0, 256) for _ in range(rng.randrange(0, 3))])
        m.near_taut_tolerance = rng.uniform(-1, 1)
        assert deserialize_message(reference_cdr("cdpr_msgs/CableState", m), CableState) == m


def _random_marker(rng: random.Random) -> Any:
    from std_msgs.msg import ColorRGBA
    from visualization_msgs.msg import Marker, UVCoordinate

    m = Marker()
    m.header.stamp = Time(sec=rng.randrange(0, 2**31), nanosec=rng.randrange(0, 10**9))
    m.header.frame_id, m.ns, m.text, m.mesh_resource = _text(rng), _text(rng), _text(rng), _text(rng)
    m.id, m.type, m.action = rng.randrange(-2**31, 2**31), rng.randrange(0, 13), rng.choice((0, 2, 3))
    p, o = m.pose.position, m.pose.orientation
    p.x, p.y, p.z, o.x, o.y, o.z, o.w = _floats(rng, 7).tolist()
    m.scale.x, m.scale.y, m.scale.z = _floats(rng, 3).tolist()
    m.color = ColorRGBA(r=rng.random(), g=rng.random(), b=rng.random(), a=rng.random())
    m.lifetime.sec, m.lifetime.nanosec = rng.randrange(0, 100), rng.randrange(0, 10**9)
    m.frame_locked = rng.random() < 0.5
    m.points = [Point(x=x, y=y, z=z) for x, y, z in _floats(rng, 3 * rng.randrange(0, 4)).reshape(-1, 3).tolist()]
    m.colors = [ColorRGBA(r=rng.random(), a=rng.random()) for _ in range(rng.randrange(0, 3))]
    m.texture_resource = _text(rng)
    m.texture.header.frame_id, m.texture.format = _text(rng), _text(rng)
    m.texture.data = [rng.randrange(0, 256) for _ in range(rng.randrange(0, 7))]
    m.uv_coordinates = [UVCoordinate(u=rng.random(), v=rng.random()) for _ in range(rng.randrange(0, 3))]
    m.mesh_file.filename = _text(rng)
    m.mesh_file.data = [rng.randrange(0, 256) for _ in range(rng.randrange(0, 5))]
    m.mesh_use_embedded_materials = rng.random() < 0.5
    return m


@pytest.mark.parametrize("seed", SEEDS)
def test_marker_array_writer(seed: int) -> None:
    """MarkerArrayCdr (cable_markers) against the .msg layout (every Marker field: strings of
    random length, points, colours, texture, uv coordinates, mesh file) and rclpy's deserializer,
    once built and after the numbers it packs in place changed."""
    from visualization_msgs.msg import MarkerArray

    rng = random.Random(seed)
    msg = MarkerArray(markers=[_random_marker(rng) for _ in range(rng.randrange(0, 4))])
    writer = cdr.MarkerArrayCdr(msg)
    for _ in range(3):
        raw = writer.serialize(msg)
        assert raw == reference_cdr("visualization_msgs/MarkerArray", msg)
        # float32 fields (colours, uv) come back rounded: as from rclpy's own serialization
        assert deserialize_message(raw, MarkerArray) == deserialize_message(serialize_message(msg), MarkerArray)
        for m in msg.markers:  # what an update changes: stamps, poses, colours, points
            m.header.stamp = Time(sec=rng.randrange(0, 2**31), nanosec=rng.randrange(0, 10**9))
            p, o = m.pose.position, m.pose.orientation
            p.x, p.y, p.z, o.x, o.y, o.z, o.w = _floats(rng, 7).tolist()
            m.color.r, m.color.b = rng.random(), rng.random()
            for q in m.points:
                q.x, q.y, q.z = _floats(rng, 3).tolist()
    if msg.markers:
        msg.markers[0].points = [*msg.markers[0].points, Point()]
        with pytest.raises(ValueError, match="points"):
            writer.serialize(msg)


def test_cable_markers_bytes_are_the_message(reports: tuple[Any, list[SegmentReport]]) -> None:
    """CableMarkers.serialize (what the certifier publishes) is the serialized MarkerArray of
    CableMarkers.update for the same segment, pose and certified flag."""
    from visualization_msgs.msg import MarkerArray

    from cdpr_monitor.nodes.markers import CableMarkers
    from cdpr_monitor.pose_summary import BoxSummarizer

    model, reps = reports
    rng = random.Random(5)
    markers, boxes = CableMarkers(model), BoxSummarizer(model)
    for rep in reps:
        if rep.verdict is None or rep.verdict.box is None:
            continue
        mid = boxes.summary(rep.verdict.box).mid
        certified = rng.random() < 0.7
        rep = rep._replace(taut=tuple(sorted(rng.sample(range(model.n_cables), 6))), status=rng.choice(list(Status)))
        raw = markers.serialize(rep, np.array(mid.position), mid.rotation_matrix(), certified)
        msg = markers.update(rep, np.array(mid.position), mid.rotation_matrix(), certified)
        assert raw == reference_cdr("visualization_msgs/MarkerArray", msg)
        assert deserialize_message(raw, MarkerArray) == deserialize_message(serialize_message(msg), MarkerArray)


def test_winch_state_reader_known_layout_is_checked_before_use() -> None:
    """The reader keeps the last WinchState layout: a message of the same size whose frame_id
    length or array counts differ (so every later field moves) is read by its own layout."""
    base = WinchSegment(sequence=3, start=0.5, duration=0.001, time_constant=0.005, length=np.full(4, 2.0),
                        velocity=np.zeros(4), commanded=np.ones(4))
    for frame, n_err in (("world", 0), ("worl", 0), ("worldxxxx", 0), ("w", 1)):
        seg = base if not n_err else base.with_bounds(np.full(4, 1e-6), np.full(4, 1e-6), 0.0)
        w = messages.winch_state_msg(seg, 5)
        w.header.frame_id = frame
        for data in (reference_cdr("cdpr_msgs/WinchState", w), cdr.WinchCdr(5, ["a"] * 4).messages(seg)[0]):
            got = cdr.winch_state_from_cdr(data)
            assert got is not None
            want = messages.segment_from_msg(deserialize_message(data, WinchState))
            assert np.array_equal(got[0].packed, want.packed)
    # same size, other counts: 2 cables of frame "w" + 16 bytes ... against the last layout
    a = messages.winch_state_msg(base, 5)
    b = messages.winch_state_msg(dataclasses.replace(base, length=np.full(2, 3.0), velocity=np.zeros(2),
                                                     commanded=np.ones(2)), 5)
    b.header.frame_id = "w" * (len(a.header.frame_id) + 48)  # 6 doubles fewer, 48 bytes more of frame_id
    da, db = reference_cdr("cdpr_msgs/WinchState", a), reference_cdr("cdpr_msgs/WinchState", b)
    assert len(da) == len(db)
    for data, msg in ((da, a), (db, b), (da, a)):
        got = cdr.winch_state_from_cdr(data)
        assert got is not None and np.array_equal(got[0].length, np.asarray(msg.length))
