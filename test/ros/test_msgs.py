"""cdpr_msgs: the five message types import, carry their constants, and round-trip
through rclpy publish/subscribe on loopback."""

from __future__ import annotations

import time

import pytest

from cdpr_msgs.msg import CableState, ConfigurationChange, SlackAlarm, WinchState, Withdrawal


def _header(msg, sec: int, nanosec: int) -> None:
    msg.header.stamp.sec = sec
    msg.header.stamp.nanosec = nanosec
    msg.header.frame_id = "world"


def make_winch_state() -> WinchState:
    m = WinchState()
    _header(m, 12, 500_000_000)
    m.sequence = 2**40 + 7
    m.segment_start = 12.5
    m.segment_duration = 0.01
    m.actuator_time_constant = 0.05
    m.length = [1.5, 2.25, 3.0, 3.75, 4.5, 5.25, 6.0, 6.75]
    m.actuator_velocity = [0.1, -0.2, 0.3, -0.4, 0.5, -0.6, 0.7, -0.8]
    m.commanded_velocity = [0.0, 0.125, -0.25, 0.375, -0.5, 0.625, -0.75, 0.875]
    m.outer_tick = 3
    m.outer_update = True
    return m


def make_cable_state() -> CableState:
    m = CableState()
    _header(m, 1, 2)
    m.sequence = 42
    m.t_start = 1.000000002
    m.t_end = 1.01
    m.status = CableState.UNCERTAIN
    m.reason = "enclosure too wide"
    m.taut_cables = [3, 4, 5, 6, 7, 8]
    m.configuration = "345678"
    m.pose.position.x = 0.25
    m.pose.position.y = -0.5
    m.pose.position.z = 1.75
    m.pose.orientation.x = 0.0
    m.pose.orientation.y = 0.0
    m.pose.orientation.z = 0.6
    m.pose.orientation.w = 0.8
    m.position_half_width.x = 1e-6
    m.position_half_width.y = 2e-6
    m.position_half_width.z = 3e-6
    m.attachment_box_half_width = [1e-6 * (i + 1) for i in range(12)]
    m.tension_lower = [0.0, 0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0]
    m.tension_upper = [0.0, 0.0, 11.0, 21.0, 31.0, 41.0, 51.0, 61.0]
    m.slack_margin_lower = [0.01, 0.02, -1e-9, -1e-9, -1e-9, -1e-9, -1e-9, -1e-9]
    m.slack_margin_upper = [0.02, 0.03, 1e-9, 1e-9, 1e-9, 1e-9, 1e-9, 1e-9]
    m.subdivisions = 16
    return m


def make_configuration_change() -> ConfigurationChange:
    m = ConfigurationChange()
    _header(m, 5, 0)
    m.t_lower = 5.0
    m.t_upper = 5.001
    m.configuration_before = "345678"
    m.configuration_after = "2345678"
    m.taut_before = [3, 4, 5, 6, 7, 8]
    m.taut_after = [2, 3, 4, 5, 6, 7, 8]
    m.cause = ConfigurationChange.CABLE_BECAME_TAUT
    m.cable = 2
    m.certified = True
    m.reason = "slack margin of cable 2 reached zero"
    m.cables_taut = [2]
    m.cables_slack = []
    return m


def make_slack_alarm() -> SlackAlarm:
    m = SlackAlarm()
    _header(m, 7, 250)
    m.t = 7.00000025
    m.cables = [1, 2, 3]
    m.kind = SlackAlarm.CONTROL_LOST
    m.severity = SlackAlarm.ERROR
    m.message = "only 5 cables taut"
    m.t_lower = m.t_upper = 7.00000025
    return m


def make_withdrawal() -> Withdrawal:
    m = Withdrawal()
    _header(m, 0, 92_000_000)
    m.sequences = [92]
    m.t_start = 0.092
    m.t_end = 0.093
    m.statuses = [CableState.FEASIBLE]
    m.changes = [make_configuration_change()]
    m.revealed_by = 93
    m.reason = "segment 93: actuator_velocity of cable 4 starts at ..."
    return m


FACTORIES = {
    WinchState: make_winch_state,
    CableState: make_cable_state,
    ConfigurationChange: make_configuration_change,
    SlackAlarm: make_slack_alarm,
    Withdrawal: make_withdrawal,
}


def test_constants():
    assert (CableState.FEASIBLE, CableState.UNCERTAIN, CableState.OVERCONSTRAINED,
            CableState.FAILED, CableState.UNFEASIBLE, CableState.GAP) == (0, 1, 2, 3, 4, 5)
    assert (ConfigurationChange.CABLE_BECAME_TAUT, ConfigurationChange.TENSION_REACHED_ZERO,
            ConfigurationChange.UNKNOWN) == (0, 1, 2)
    assert (SlackAlarm.UNEXPECTED_SLACK, SlackAlarm.CONTROL_LOST, SlackAlarm.VERDICT_UNCERTAIN,
            SlackAlarm.DATA_FAULT) == (0, 1, 2, 3)
    assert (SlackAlarm.INFO, SlackAlarm.WARN, SlackAlarm.ERROR) == (0, 1, 2)


def test_fields_and_types():
    fields = WinchState.get_fields_and_field_types()
    assert fields["header"] == "std_msgs/Header"
    assert fields["sequence"] == "uint64"
    assert fields["length"] == "sequence<double>"
    assert fields["outer_update"] == "boolean"
    fields = CableState.get_fields_and_field_types()
    assert fields["pose"] == "geometry_msgs/Pose"
    assert fields["position_half_width"] == "geometry_msgs/Vector3"
    assert fields["attachment_box_half_width"] == "double[12]"
    assert fields["taut_cables"] == "sequence<uint8>"
    assert fields["subdivisions"] == "uint32"
    assert CableState().attachment_box_half_width.shape == (12,)
    assert set(ConfigurationChange.get_fields_and_field_types()) == {
        "header", "t_lower", "t_upper", "configuration_before", "configuration_after",
        "taut_before", "taut_after", "cause", "cable", "certified", "reason", "cables_taut", "cables_slack"}
    assert set(SlackAlarm.get_fields_and_field_types()) == {
        "header", "t", "cables", "kind", "severity", "message", "t_lower", "t_upper", "certified", "lead_time"}
    assert SlackAlarm.FORECAST == 6 and SlackAlarm().lead_time == 0.0
    from cdpr_msgs.msg import Forecast

    assert (Forecast.FORECAST, Forecast.WITHDRAWN, Forecast.NOT_FORECAST) == (0, 1, 2)
    assert Forecast.get_fields_and_field_types()["changes"] == "sequence<cdpr_msgs/ConfigurationChange>"
    fields = Withdrawal.get_fields_and_field_types()
    assert fields["sequences"] == "sequence<uint64>" and fields["statuses"] == "sequence<uint8>"
    assert fields["changes"] == "sequence<cdpr_msgs/ConfigurationChange>"
    assert set(fields) == {"header", "sequences", "t_start", "t_end", "statuses", "changes", "revealed_by",
                           "reason"}


@pytest.mark.parametrize("msg_type", list(FACTORIES), ids=lambda t: t.__name__)
def test_serialization_round_trip(msg_type):
    from rclpy.serialization import deserialize_message, serialize_message

    msg = FACTORIES[msg_type]()
    assert deserialize_message(serialize_message(msg), msg_type) == msg


@pytest.mark.ros
def test_publish_subscribe_loopback(rclpy_context):
    """One context, one node publishing and subscribing every type, RELIABLE QoS."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                     history=HistoryPolicy.KEEP_LAST)
    node = rclpy.create_node("test_cdpr_msgs_loopback", context=rclpy_context)
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(node)
    try:
        received: dict[type, list] = {t: [] for t in FACTORIES}
        pubs = {}
        for msg_type in FACTORIES:
            topic = f"/test_cdpr_msgs/{msg_type.__name__}"
            pubs[msg_type] = node.create_publisher(msg_type, topic, qos)
            node.create_subscription(msg_type, topic, received[msg_type].append, qos)
        sent = {t: f() for t, f in FACTORIES.items()}

        deadline = time.monotonic() + 20.0
        next_publish = 0.0
        while time.monotonic() < deadline and not all(received.values()):
            if time.monotonic() >= next_publish:  # re-publish until matched and delivered
                for msg_type, pub in pubs.items():
                    if not received[msg_type]:
                        pub.publish(sent[msg_type])
                next_publish = time.monotonic() + 0.2
            executor.spin_once(timeout_sec=0.05)

        missing = [t.__name__ for t, got in received.items() if not got]
        assert not missing, f"nothing received on loopback within 20 s for {missing}"
        for msg_type, got in received.items():
            msg = got[0]
            assert isinstance(msg, msg_type)
            assert msg == sent[msg_type], msg_type.__name__
        cs = received[CableState][0]
        assert list(cs.taut_cables) == [3, 4, 5, 6, 7, 8]
        assert cs.attachment_box_half_width[11] == 12e-6
        assert received[WinchState][0].sequence == 2**40 + 7
        assert received[SlackAlarm][0].header.frame_id == "world"
    finally:
        executor.shutdown()
        node.destroy_node()
