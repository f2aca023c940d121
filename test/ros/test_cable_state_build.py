"""The certifier's CableState build (nodes.common.CableStateBuilder): every field as the
library's own functions give it, the certified position box checked against exact rational
arithmetic, and nothing of a previous report left in the reused message."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from cdpr_monitor import params, runner
from cdpr_monitor.certify import Status
from cdpr_monitor.kinematics import pose_from_unknowns, position_box, quaternion_from_rotation
from cdpr_monitor.params import configuration_label
from cdpr_monitor.tracker import SegmentReport, bounds_time_range
from cdpr_monitor.winch import WinchSegment

pytest.importorskip("cdpr_msgs")
from rclpy.serialization import deserialize_message, serialize_message

from cdpr_monitor.nodes import common
from cdpr_msgs.msg import CableState


@pytest.fixture(scope="module")
def reports() -> tuple[object, list[SegmentReport]]:
    """The paper case's first 0.3 s (its first changes included), a segment at rest (NEAR_TAUT)
    and a report without a verdict."""
    setup = runner.build(params.load_case())
    out = [setup.tracker.process(seg) for seg in setup.controller.segments(0.3)]
    assert any(r.events for r in out)
    out.append(SegmentReport(7, 0.5, 0.501, Status.FAILED, None, None, (), 0, "no configuration"))
    return setup.model, out


def _expected(rep: SegmentReport, n: int) -> dict[str, object]:
    """The fields of the CableState of ``rep`` from the library's functions (what the node
    published before the builder)."""
    v = rep.verdict
    bounds = bounds_time_range(rep) or (0.0, 0.0)
    out: dict[str, object] = {
        "sequence": rep.sequence, "t_start": rep.t_start, "t_end": rep.t_end, "status": int(rep.status),
        "reason": rep.reason, "taut_cables": [i + 1 for i in sorted(rep.taut)] if rep.taut else [],
        "configuration": configuration_label(rep.taut, n) if rep.taut else "", "subdivisions": rep.subdivisions,
        "bounds": bounds,
        "tensions": ((list(v.tensions.lo), list(v.tensions.hi)) if v is not None and v.tensions is not None
                     else ([], [])),
        "margins": ((list(v.margins.lo), list(v.margins.hi)) if v is not None and v.margins is not None
                    else ([], [])),
        "near": [i + 1 for i in v.near_taut] if v is not None and rep.status == Status.NEAR_TAUT else [],
        "tolerance": rep.near_taut_tolerance if rep.status == Status.NEAR_TAUT else 0.0,
    }
    return out


def _fields(msg: object) -> dict[str, object]:
    return {
        "sequence": msg.sequence, "t_start": msg.t_start, "t_end": msg.t_end, "status": msg.status,  # type: ignore[attr-defined]
        "reason": msg.reason, "taut_cables": list(msg.taut_cables), "configuration": msg.configuration,  # type: ignore[attr-defined]
        "subdivisions": msg.subdivisions, "bounds": (msg.bounds_t_start, msg.bounds_t_end),  # type: ignore[attr-defined]
        "tensions": (list(msg.tension_lower), list(msg.tension_upper)),  # type: ignore[attr-defined]
        "margins": (list(msg.slack_margin_lower), list(msg.slack_margin_upper)),  # type: ignore[attr-defined]
        "near": list(msg.near_taut_cables), "tolerance": msg.near_taut_tolerance,  # type: ignore[attr-defined]
    }


def test_fields_match_the_library(reports: tuple[object, list[SegmentReport]]) -> None:
    model, reps = reports
    builder = common.CableStateBuilder(model)  # type: ignore[arg-type]
    with_box = 0
    for rep in reps:
        msg, mid = builder.build(rep)
        assert _fields(msg) == _expected(rep, model.n_cables)  # type: ignore[attr-defined]
        assert common.seconds(msg.header.stamp) == pytest.approx(rep.t_start, abs=1e-9)
        assert msg.header.frame_id == common.FRAME
        v = rep.verdict
        if v is None or v.box is None:
            assert mid is None and msg.pose.orientation.w == 1.0 and msg.position_half_width.x == 0.0
            assert not np.asarray(msg.attachment_box_half_width).any()
            continue
        with_box += 1
        assert np.array_equal(np.asarray(msg.attachment_box_half_width), v.box.rad())
        # the certified half-widths: interval.matmul's enclosure, to a few ulps (summation order)
        ref = position_box(model, v.box).rad()  # type: ignore[arg-type]
        h = msg.position_half_width
        assert np.allclose([h.x, h.y, h.z], ref, rtol=1e-12, atol=0.0)
        # the mid pose (display): the SVD's pose of the box mid, to rounding
        p, rot = pose_from_unknowns(model, v.box.mid())  # type: ignore[arg-type]
        assert mid is not None
        assert np.allclose(mid.position, p, rtol=0.0, atol=1e-12)
        assert np.allclose(mid.rotation_matrix(), rot, rtol=0.0, atol=1e-12)
        q = msg.pose.orientation
        ref_q = quaternion_from_rotation(rot)
        assert np.allclose([q.x, q.y, q.z, q.w], ref_q, rtol=0.0, atol=1e-12)
        assert [msg.pose.position.x, msg.pose.position.y, msg.pose.position.z] == list(mid.position)
    assert with_box >= len(reps) - 2


def test_position_box_holds_exactly(reports: tuple[object, list[SegmentReport]]) -> None:
    """The platform origin o . X over the box, for every coefficient in the model's interval
    enclosure of o and every X in the box, computed exactly in rationals, lies in the box the
    half-widths are the radius of."""
    model, reps = reports
    boxes = common.BoxSummarizer(model)  # type: ignore[arg-type]
    o_lo = [Fraction(v) for v in model.origin_affine.lo]  # type: ignore[attr-defined]
    o_hi = [Fraction(v) for v in model.origin_affine.hi]  # type: ignore[attr-defined]
    checked = 0
    for rep in reps[::7]:
        v = rep.verdict
        if v is None or v.box is None:
            continue
        m, r = v.box.mid_rad()
        lo, hi = boxes.position_box(m.tolist(), r.tolist())
        for j in range(3):
            e_lo = e_hi = Fraction(0)
            for i in range(4):
                xl, xh = Fraction(v.box.lo[3 * i + j]), Fraction(v.box.hi[3 * i + j])
                corners = [a * b for a in (o_lo[i], o_hi[i]) for b in (xl, xh)]
                e_lo += min(corners)
                e_hi += max(corners)
            assert Fraction(lo[j]) <= e_lo and e_hi <= Fraction(hi[j])
            half = boxes.position_half_width(m.tolist(), r.tolist())[j]
            mid = Fraction(min(max(0.5 * (lo[j] + hi[j]), lo[j]), hi[j]))
            assert mid - Fraction(half) <= Fraction(lo[j]) and Fraction(hi[j]) <= mid + Fraction(half)
        checked += 1
    assert checked >= 10


def _comparable(msg: object) -> list[tuple[str, object]]:
    """Every field of a message as comparable values (floats by their bits, so NaN == NaN)."""
    import struct

    def norm(v: object) -> object:
        if isinstance(v, float):
            return struct.pack("<d", v)
        if hasattr(v, "get_fields_and_field_types"):
            return _comparable(v)
        if isinstance(v, (list, tuple)) or type(v).__name__ in ("array", "ndarray"):
            return [norm(x) for x in list(v)]  # type: ignore[call-overload]
        return v

    return [(name, norm(getattr(msg, name))) for name in msg.get_fields_and_field_types()]  # type: ignore[attr-defined]


def test_reused_message_keeps_nothing_of_the_previous(reports: tuple[object, list[SegmentReport]]) -> None:
    """Built into the same message after any other report, the bytes published are those of a
    fresh message."""
    model, reps = reports
    near = next(r for r in reps if r.verdict is not None)
    near = near.verdict._replace(near_taut=(0, 1))  # type: ignore[union-attr]
    rich = reps[150]._replace(status=Status.NEAR_TAUT, verdict=near, near_taut_tolerance=1e-8)
    order = [rich, reps[-1], reps[3], rich, *reps[::37], reps[-1]]
    shared = common.CableStateBuilder(model)  # type: ignore[arg-type]
    for rep in order:
        fresh = common.cable_state_msg(rep, model)  # type: ignore[arg-type]
        reused = shared.build(rep)[0]
        # field by field (NaN-aware): the serialized bytes may differ in CDR padding, which
        # rclpy's serializer leaves uninitialized
        assert _comparable(deserialize_message(serialize_message(reused), CableState)) == _comparable(fresh)
    msg = common.cable_state_msg(rich, model)  # type: ignore[arg-type]
    assert list(msg.near_taut_cables) == [1, 2] and msg.near_taut_tolerance == 1e-8


def test_far_from_rigid_unknowns_fall_back_to_the_svd(reports: tuple[object, list[SegmentReport]]) -> None:
    model, _ = reports
    boxes = common.BoxSummarizer(model)  # type: ignore[arg-type]
    x = np.arange(12, dtype=np.float64) * np.array([1.0, -2.0, 0.5] * 4)  # a reflection-like mess
    p, rot = pose_from_unknowns(model, x)  # type: ignore[arg-type]
    mid = boxes.mid_pose(x.tolist())
    assert np.allclose(mid.rotation_matrix(), rot, atol=1e-12) and np.allclose(mid.position, p, atol=1e-12)
    assert np.allclose(mid.rotation_matrix() @ mid.rotation_matrix().T, np.eye(3), atol=1e-12)


def test_reused_winch_state_is_a_fresh_one() -> None:
    """winch_sim fills one WinchState per segment: the bytes are those of a new message, and the
    certifier reads the segment back exactly."""
    from cdpr_msgs.msg import WinchState

    setup = runner.build(params.load_case())
    shared = WinchState()
    for seg in setup.controller.segments(0.02):
        data = serialize_message(common.winch_state_msg(seg, 10, shared))
        assert _comparable(deserialize_message(data, WinchState)) == _comparable(common.winch_state_msg(seg, 10))
        back = common.segment_from_cdr(data)
        assert back is not None and back.sequence == seg.sequence and back.start == seg.start
        assert np.array_equal(back.packed, seg.packed)


def test_serialized_cable_state_is_rclpy_s(reports: tuple[object, list[SegmentReport]]) -> None:
    """The bytes the certifier publishes (CableStateBuilder.serialize) deserialize to the
    message of CableStateBuilder.build (rclpy) with their exact size (rosbags), for every kind
    of report: with and without a box, empty arrays, NEAR_TAUT cables, reasons of every length
    (alignment) and non-ASCII text."""
    from geometry_msgs.msg import PoseStamped
    from rclpy.serialization import deserialize_message

    from cdpr_monitor import bagio
    from cdpr_msgs.msg import CableState

    store = bagio.typestore()
    model, reps = reports
    builder = common.CableStateBuilder(model)  # type: ignore[arg-type]
    rich = reps[150]._replace(status=Status.NEAR_TAUT, verdict=reps[150].verdict._replace(near_taut=(0, 3, 5)),  # type: ignore[union-attr]
                              near_taut_tolerance=1e-8)
    extra = [rich, rich._replace(taut=None), reps[-1]._replace(reason="contrainte non certifiée: τ ≥ 0 ✓")]
    extra += [reps[-1]._replace(reason="x" * k, sequence=2**40 + k) for k in range(9)]
    extra += [reps[5]._replace(reason="y" * k, taut=(0, 1, 2, 3, 4, 5, 6, 7)[: 5 + k % 4]) for k in range(9)]
    checked = 0
    for rep in [*reps, *extra]:
        data, mid = builder.serialize(rep)
        msg, mid2 = builder.build(rep)
        # the fields, and the exact size (rosbags refuses a wrong one; rmw_fastrtps leaves its
        # padding bytes unset and serialize_message adds trailing ones: bytes not compared)
        assert deserialize_message(data, CableState) == msg
        assert store.deserialize_cdr(data, "cdpr_msgs/msg/CableState").sequence == rep.sequence
        assert mid == mid2
        if mid is not None:
            pose = PoseStamped()
            pose.header.stamp = common.stamp(rep.t_end)
            pose.header.frame_id = common.FRAME
            pose.pose = msg.pose
            raw = common.pose_stamped_cdr(rep.t_end, mid)
            assert deserialize_message(raw, PoseStamped) == pose
            back = store.deserialize_cdr(raw, "geometry_msgs/msg/PoseStamped")
            assert back.pose.orientation.w == pose.pose.orientation.w
        assert common.header_sequence(data) == rep.sequence
        checked += 1
    assert checked == len(reps) + len(extra)


def test_five_cable_box_publishes_its_12_unknowns(reports: tuple[object, list[SegmentReport]]) -> None:
    """A 5-cable verdict's box carries the 5 multipliers of its combined system after the 12
    unknowns: the message holds the unknowns' half-widths and pose only."""
    from rclpy.serialization import deserialize_message

    from cdpr_monitor.interval import Interval
    from cdpr_msgs.msg import CableState

    model, reps = reports
    rep = reps[100]
    box = rep.verdict.box  # type: ignore[union-attr]
    wide = Interval(np.concatenate([box.lo, np.full(5, -3.0)]), np.concatenate([box.hi, np.full(5, 7.0)]))
    five = rep._replace(verdict=rep.verdict._replace(box=wide))  # type: ignore[union-attr]
    builder = common.CableStateBuilder(model)  # type: ignore[arg-type]
    msg, mid = builder.build(five)
    ref, ref_mid = common.CableStateBuilder(model).build(rep)  # type: ignore[arg-type]
    assert msg == ref and mid == ref_mid
    assert deserialize_message(builder.serialize(five)[0], CableState) == ref


def test_dds_delivers_the_same_bytes_for_the_message_object(
        reports: tuple[object, list[SegmentReport]], rclpy_context: object) -> None:
    """What a raw subscriber receives when rclpy publishes the message object (exact size, as
    the recorder stores it) and when the certifier publishes its bytes: the same length and the
    same bytes outside the padding (rmw_fastrtps leaves its padding bytes unset)."""
    import time

    from rclpy.node import Node

    from cdpr_msgs.msg import CableState
    from helpers.waiting import wait_for

    model, reps = reports
    chosen = [reps[0], reps[100], reps[-1], reps[-1]._replace(reason="abc")]
    builder = common.CableStateBuilder(model)  # type: ignore[arg-type]
    node = Node("cdr_round_trip", context=rclpy_context)  # type: ignore[arg-type]
    got: list[bytes] = []
    try:
        sub = node.create_subscription(CableState, "cdr_test", got.append, common.stream_qos(), raw=True)
        pub = node.create_publisher(CableState, "cdr_test", common.stream_qos())
        wait_for(lambda: pub.get_subscription_count() >= 1, 30.0, "matching")
        for rep in chosen:
            pub.publish(common.cable_state_msg(rep, model))  # type: ignore[arg-type]
            pub.publish(builder.serialize(rep)[0])

        def take() -> bool:
            with sub.handle:
                while (m := sub.handle.take_message(CableState, True)) is not None:
                    got.append(m[0])
            return len(got) >= 2 * len(chosen)

        t0 = time.monotonic()
        wait_for(take, 30.0, "the messages")
        assert time.monotonic() - t0 < 30.0
    finally:
        node.destroy_node()
    for k, rep in enumerate(chosen):
        wire, ours = got[2 * k], got[2 * k + 1]
        assert len(wire) == len(ours), rep.sequence
        assert ours == builder.serialize(rep)[0]
        # the same bytes where ours are not padding (padding is zero here, unset on the wire)
        assert all(a == b for a, b in zip(wire, ours) if b != 0), rep.sequence


def test_winch_messages_written_directly(rclpy_context: object) -> None:
    """winch_sim's serialized WinchState, Clock and JointState (common.WinchCdr): rclpy
    deserializes them to the message objects it would have published, rosbags accepts their size,
    the certifier reads the segment back exactly, and a DDS round trip of the message objects
    delivers the same length."""
    from rclpy.node import Node
    from rclpy.serialization import deserialize_message
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState

    from cdpr_monitor import bagio
    from cdpr_msgs.msg import WinchState
    from helpers.waiting import wait_for

    store = bagio.typestore()
    setup = runner.build(params.load_case())
    names = [f"cable_{i + 1}" for i in range(setup.model.n_cables)]
    cdr = common.WinchCdr(10, names)
    segs = list(setup.controller.segments(0.012))
    segs += [WinchSegment(s.sequence, s.start, s.duration, s.time_constant, s.length, s.velocity, s.commanded,
                          length_error=np.full(s.length.size, 1e-6 * (k + 1)),
                          velocity_error=np.arange(s.length.size) * 1e-4,
                          time_constant_range=(0.9 * s.time_constant, 1.1 * s.time_constant))
             for k, s in enumerate(segs[:3])]
    expected = []
    for seg in segs:
        winch, clock, joints = cdr.messages(seg)
        w = common.winch_state_msg(seg, 10)
        j = JointState(header=w.header, name=names, position=w.length, velocity=w.actuator_velocity)
        c = Clock(clock=w.header.stamp)
        assert deserialize_message(winch, WinchState) == w
        assert deserialize_message(clock, Clock) == c and deserialize_message(joints, JointState) == j
        for data, kind in ((winch, "cdpr_msgs/msg/WinchState"), (clock, "rosgraph_msgs/msg/Clock"),
                           (joints, "sensor_msgs/msg/JointState")):
            store.deserialize_cdr(data, kind)  # raises on a wrong size
        back = common.segment_from_cdr(winch)
        assert back is not None and np.array_equal(back.packed, seg.packed) and back.start == seg.start
        assert back.bounded == seg.bounded and back.time_constant_range == seg.time_constant_range
        assert all(np.array_equal(a, b) for a, b in zip(back.errors(), seg.errors(), strict=True))
        expected.append((w, j))
    node = Node("winch_cdr_round_trip", context=rclpy_context)  # type: ignore[arg-type]
    got: dict[str, list[bytes]] = {"w": [], "j": []}
    try:
        subs = {k: node.create_subscription(t, f"cdr_{k}", lambda _m: None, common.stream_qos(), raw=True)
                for k, t in (("w", WinchState), ("j", JointState))}
        pubs = {k: node.create_publisher(t, f"cdr_{k}", common.stream_qos())
                for k, t in (("w", WinchState), ("j", JointState))}
        wait_for(lambda: all(p.get_subscription_count() >= 1 for p in pubs.values()), 30.0, "matching")
        for w, j in expected[:3]:
            pubs["w"].publish(w)
            pubs["j"].publish(j)

        def take() -> bool:
            for k, t in (("w", WinchState), ("j", JointState)):
                with subs[k].handle:
                    while (m := subs[k].handle.take_message(t, True)) is not None:
                        got[k].append(m[0])
            return all(len(v) >= 3 for v in got.values())

        wait_for(take, 30.0, "the messages")
    finally:
        node.destroy_node()
    for k, seg in enumerate(segs[:3]):
        winch, _, joints = cdr.messages(seg)
        assert len(got["w"][k]) == len(winch) and len(got["j"][k]) == len(joints)
