"""Topic names, QoS profiles and graph names of the cdpr_monitor suite.

Topic names are relative (they follow the node's namespace) except ``/diagnostics`` and
``/clock``; frame "world" (REP 103).
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

FRAME = "world"

# topic name -> message type (``pkg/msg/Type``) of every topic of the suite
TOPIC_WINCH_STATE = "winch_state"
TOPIC_JOINT_STATES = "joint_states"
TOPIC_CABLE_STATE = "cable_state"
TOPIC_CHANGE = "configuration_change"
TOPIC_ALARM = "slack_alarm"
TOPIC_POSE = "platform_pose"
TOPIC_MARKERS = "cable_markers"
TOPIC_DIAGNOSTICS = "/diagnostics"
TOPIC_CLOCK = "/clock"
TOPIC_READY = "ready"  # diagnostic_msgs/DiagnosticStatus, TRANSIENT_LOCAL: see ReadyAnnouncer
# std_msgs/Float64MultiArray: a ros2_control velocity controller's command topic (winch_sim
# output standard, joint_input); remap it to your controller's (``<controller>/commands``)
TOPIC_COMMANDS = "velocity_controller/commands"
# cdpr_msgs/Withdrawal, TRANSIENT_LOCAL: verdicts and changes withdrawn (docs/nodes.md, "Stream rules")
TOPIC_WITHDRAWAL = "withdrawal"

SUITE_TOPICS: dict[str, str] = {
    TOPIC_WINCH_STATE: "cdpr_msgs/msg/WinchState",
    TOPIC_JOINT_STATES: "sensor_msgs/msg/JointState",
    TOPIC_CABLE_STATE: "cdpr_msgs/msg/CableState",
    TOPIC_CHANGE: "cdpr_msgs/msg/ConfigurationChange",
    TOPIC_ALARM: "cdpr_msgs/msg/SlackAlarm",
    TOPIC_POSE: "geometry_msgs/msg/PoseStamped",
    TOPIC_MARKERS: "visualization_msgs/msg/MarkerArray",
    TOPIC_DIAGNOSTICS: "diagnostic_msgs/msg/DiagnosticArray",
    TOPIC_CLOCK: "rosgraph_msgs/msg/Clock",
    TOPIC_COMMANDS: "std_msgs/msg/Float64MultiArray",
    TOPIC_WITHDRAWAL: "cdpr_msgs/msg/Withdrawal",
    # TRANSIENT_LOCAL: a planner's plans, winch_sim's replies, trajectory_checker's forecasts
    # (names also in plan_follower.TOPIC_PLAN / TOPIC_PLAN_STATUS, forecast_alarms.TOPIC_FORECAST)
    "planned_trajectory": "trajectory_msgs/msg/MultiDOFJointTrajectory",
    "plan_status": "diagnostic_msgs/msg/DiagnosticStatus",
    "forecast": "cdpr_msgs/msg/Forecast",
}

STREAM_DEPTH = 1000

def stream_qos(depth: int = STREAM_DEPTH) -> QoSProfile:
    """Per-segment data streams: RELIABLE, KEEP_LAST(depth), VOLATILE.

    The writer keeps the last ``depth`` samples for retransmission: a reliable reader more than
    ``depth`` samples behind loses the oldest (the writer never blocks on a slow reader); a
    ``cable_state`` reader tells what it lost from the sequence jumps (docs/nodes.md, "QoS for
    consumers").
    """
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )


def input_qos() -> QoSProfile:
    """What the certifier asks of ``winch_state``: RELIABLE, KEEP_ALL (nothing dropped)."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL,
        depth=STREAM_DEPTH,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )


def latched_qos(depth: int = 100) -> QoSProfile:
    """``configuration_change``: RELIABLE, KEEP_LAST(depth), TRANSIENT_LOCAL (late joiners get
    the last ``depth`` changes)."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )


def ready_qos() -> QoSProfile:
    """``ready``: RELIABLE, KEEP_LAST(100), TRANSIENT_LOCAL (a winch that starts later still gets
    every ready message of the nodes alive; it goes away with its node)."""
    return latched_qos(100)


UNKNOWN_NODE_NAMES = frozenset({"_NODE_NAME_UNKNOWN_", "_NODE_NAMESPACE_UNKNOWN_"})


def endpoint_node_name(info: object) -> str:
    """The fully qualified node name (``/ns/name``) of a ``TopicEndpointInfo``, '' if the graph
    does not know the node (see :data:`UNKNOWN_NODE_NAMES`)."""
    name, ns = str(getattr(info, "node_name", "")), str(getattr(info, "node_namespace", ""))
    if not name or name in UNKNOWN_NODE_NAMES or ns in UNKNOWN_NODE_NAMES:
        return ""
    return f"{ns.rstrip('/')}/{name}"
