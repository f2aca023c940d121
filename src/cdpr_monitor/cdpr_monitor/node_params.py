"""The nodes' parameters as typed, frozen objects: one class per node, one attribute per parameter.

GENERATED from :data:`cdpr_monitor.settings.NODES` by ``python -m cdpr_monitor.settingsgen --write``:
do not edit (``test/lib/test_node_params.py`` checks that it is current).  A node reads its
parameters once into one of these (:func:`cdpr_monitor.nodes.parameters.read_parameters`) and
replaces it on a live update (:meth:`~cdpr_monitor.settings.NodeParams.replaced`); the values are
checked against their declarations when an object is built.  ROS-free.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from .settings import NODES, NodeParams, SettingGroup

__all__ = [
    "CertifierParams",
    "JointInputParams",
    "RecorderParams",
    "TrajectoryCheckerParams",
    "WinchSimParams",
]


@dataclass(frozen=True)
class WinchSimParams(NodeParams):
    """The winch_sim node's parameters (:data:`cdpr_monitor.settings.NODES`)."""

    SETTINGS: ClassVar[SettingGroup] = NODES["winch_sim"]

    #: case file (YAML); '' = params/paper_case.yaml
    case_file: str = NODES["winch_sim"].default("case_file")
    #: robot file replacing the case's ('' = the case's)
    robot_file: str = NODES["winch_sim"].default("robot_file")
    #: controller file replacing the case's ('' = the case's)
    controller_file: str = NODES["winch_sim"].default("controller_file")
    #: trajectory + initial state file replacing the case's ('' = the case's)
    trajectory_file: str = NODES["winch_sim"].default("trajectory_file")
    #: (1/s, [0, 10000]) outer-loop gain K, 1/s (0 = the controller file's)
    gain: float = NODES["winch_sim"].default("gain")
    #: (s, [0, 10]) first-order actuator time constant t_a, s (0 = the file's)
    actuator_time_constant: float = NODES["winch_sim"].default("actuator_time_constant")
    #: (s, [0, 1]) inner loop (segment) period, s (0 = the file's)
    inner_period: float = NODES["winch_sim"].default("inner_period")
    #: (s, [0, 10]) outer loop period, s; integer multiple >= 2 of inner_period (0 = the file's)
    outer_period: float = NODES["winch_sim"].default("outer_period")
    #: (s, [0, 1e+06]) simulated time to run, s (0 = the trajectory's duration)
    duration: float = NODES["winch_sim"].default("duration")
    #: ([0, 1000], live) real-time factor (1 = real time); 0 = as fast as the certifier acknowledges (flow
    #: control on cable_state)
    rate: float = NODES["winch_sim"].default("rate")
    #: publish /clock (rosgraph_msgs/Clock) with the segment start times
    publish_clock: bool = NODES["winch_sim"].default("publish_clock")
    #: ([1, 1e+06], live) output winch_state: publish joint_states (the cable lengths, for robot_state_publisher
    #: and RViz) every n-th segment and with the last (10: 100 Hz at 1 kHz; every WinchState carries the same
    #: lengths; 1 = every segment: one more message per segment for every subscriber, the recorder's included);
    #: output standard publishes every sample (joint_input reads them)
    joint_states_every: int = NODES["winch_sim"].default("joint_states_every")
    #: ([0, 1e+06], live) flow-control window: segments published ahead of the last cable_state acknowledgement;
    #: 0 = unlimited (only with rate > 0)
    max_in_flight: int = NODES["winch_sim"].default("max_in_flight")
    #: ([0, 1000]) start once this many certifiers said ready (kernel loaded, subscribed) on 'ready' and their
    #: winch_state subscriptions (and, with flow control, cable_state publishers) are matched; 0 = do not wait
    #: for any
    wait_for_certifiers: int = NODES["winch_sim"].default("wait_for_certifiers")
    #: also wait for a ready recorder (bag open, subscribed), so that the bag holds the run from segment 0
    #: whatever the start order; false = do not (no recorder, or a recorder that may join late: it then says so)
    wait_for_recorder: bool = NODES["winch_sim"].default("wait_for_recorder")
    #: (s, [0, 3600]) with wait_for_recorder: once everything else is there, start without a recorder after this
    #: many wall s, with a warning; 0 = wait as long as it takes
    recorder_timeout: float = NODES["winch_sim"].default("recorder_timeout")
    #: exit once the run is over: every segment published (the last with last_segment true) and, when certifiers
    #: were waited for, acknowledged; false = stay up idle, the stream publishers withdrawn (a next run by
    #: another publisher is no second publisher)
    exit_when_done: bool = NODES["winch_sim"].default("exit_when_done")
    #: ([0, 1000]) and for at least this many winch_state subscriptions (any node; joint_states with output
    #: standard)
    wait_for_subscribers: int = NODES["winch_sim"].default("wait_for_subscribers")
    #: (s, [0, 60]) wall time to wait once all the above are there (discovery of the other topics), s
    start_delay: float = NODES["winch_sim"].default("start_delay")
    #: (one of winch_state, standard) winch_state (cdpr_msgs/WinchState and joint_states of the cable lengths)
    #: or standard (what a ros2_control robot publishes: joint_states in rad with quantised encoder positions,
    #: velocity commands on velocity_controller/commands; joint_input converts them, and the start then also
    #: waits for a ready joint_input)
    output: str = NODES["winch_sim"].default("output")
    #: output standard: the winch joint names of cables 1..m; [] = winch_1..winch_m
    joints: tuple[str, ...] = NODES["winch_sim"].default("joints")
    #: (m/rad) output standard: cable length per joint angle, m/rad (drum radius): one value or one per joint
    length_scale: tuple[float, ...] = NODES["winch_sim"].default("length_scale")
    #: (m) output standard: cable length at joint position 0, m: one value or one per joint
    length_offset: tuple[float, ...] = NODES["winch_sim"].default("length_offset")
    #: output standard: encoder counts per joint revolution (positions are truncated to whole counts); 0 = not
    #: quantised: one value or one per joint
    counts_per_revolution: tuple[float, ...] = NODES["winch_sim"].default("counts_per_revolution")
    #: (one of file, topic) file (the trajectory file's trajectory) or topic (plans received as
    #: trajectory_msgs/MultiDOFJointTrajectory on planned_trajectory; the platform holds the trajectory file's
    #: start pose until the first, and each plan's last pose after it; duration 0 = no set end)
    trajectory_source: str = NODES["winch_sim"].default("trajectory_source")
    #: trajectory_source topic: the one joint name a plan must have (the platform)
    plan_joint: str = NODES["winch_sim"].default("plan_joint")
    #: (m, [0, 100]) trajectory_source topic: largest jump of the desired position accepted at a plan's start, m
    plan_position_tolerance: float = NODES["winch_sim"].default("plan_position_tolerance")
    #: (rad, [0, 3.15]) trajectory_source topic: largest jump of the desired orientation accepted at a plan's
    #: start (angle of the relative rotation), rad
    plan_orientation_tolerance: float = NODES["winch_sim"].default("plan_orientation_tolerance")


@dataclass(frozen=True)
class CertifierParams(NodeParams):
    """The certifier node's parameters (:data:`cdpr_monitor.settings.NODES`)."""

    SETTINGS: ClassVar[SettingGroup] = NODES["certifier"]

    #: case file (YAML); '' = params/paper_case.yaml
    case_file: str = NODES["certifier"].default("case_file")
    #: robot file replacing the case's ('' = the case's)
    robot_file: str = NODES["certifier"].default("robot_file")
    #: trajectory + initial state file replacing the case's ('' = the case's)
    trajectory_file: str = NODES["certifier"].default("trajectory_file")
    #: tracker settings file replacing the case's ('' = the case's)
    tracker_file: str = NODES["certifier"].default("tracker_file")
    #: taut cables at segment 0, e.g. '345678'; '' = the case's initial state; 'acquire' = certify it from the
    #: first segment. A declared configuration is certified at the first segment's start before anything is
    #: published in its name; if it does not hold there it is refused (ERROR DATA_FAULT alarm naming the failing
    #: cables) and the configuration is acquired instead
    initial_configuration: str = NODES["certifier"].default("initial_configuration")
    #: (s, [0, 1]) allowed mismatch between a segment's start and the previous end beyond what rounding
    #: explains, s (0: the exact model, docs/nodes.md 'Stream rules')
    time_tolerance: float = NODES["certifier"].default("time_tolerance")
    #: (s, [0.01, 60]) period of /diagnostics, s (wall)
    diagnostics_period: float = NODES["certifier"].default("diagnostics_period")
    #: (s, [0, 1e+06], live) wall-clock lag behind the winch above which diagnostics WARN, s
    lag_warning: float = NODES["certifier"].default("lag_warning")
    #: ([1, 1e+06], live) publish cable_markers every n-th segment (20: 50 Hz at 1 kHz, plenty for RViz /
    #: Foxglove; 1 = every segment, which costs about a quarter of a millisecond per segment)
    markers_every: int = NODES["certifier"].default("markers_every")
    #: ([1, 1e+06], live) publish platform_pose every n-th certified segment (10: 100 Hz at 1 kHz, for RViz /
    #: Foxglove; every CableState carries the same pose, the certified box's midpoint; 1 = every one: one more
    #: message per segment for every subscriber, the recorder's included)
    pose_every: int = NODES["certifier"].default("pose_every")
    #: (m, [0, 1]) allowed mismatch between a segment's start lengths and the previous segment's model at its
    #: end beyond what rounding and the measurement bounds explain, m (0: the exact model)
    length_tolerance: float = NODES["certifier"].default("length_tolerance")
    #: (m/s, [0, 10]) allowed mismatch between a segment's start actuator velocities and the previous segment's
    #: model at its end beyond what rounding and the measurement bounds explain, m/s (0: the exact model)
    velocity_tolerance: float = NODES["certifier"].default("velocity_tolerance")
    #: (s, [0, 3600]) wall s without winch_state (once a stream has started) after which the stream is reported
    #: stalled (DATA_FAULT WARN, diagnostics WARN); 0 = never
    stall_timeout: float = NODES["certifier"].default("stall_timeout")
    #: ([1, 1e+08]) WinchStates waiting for the worker at most (about 0.3 kB each); beyond, arrivals are dropped
    #: and reported (DATA_FAULT, GAP states, segments_dropped)
    max_queue: int = NODES["certifier"].default("max_queue")
    #: ([0, 98]) SCHED_FIFO priority of the worker thread that certifies the segments (Linux; 0 = the normal
    #: scheduler). Lets a certifier that fell behind catch up on a loaded machine. Needs CAP_SYS_NICE or an
    #: rtprio limit; if refused, the worker runs normally and the log and /diagnostics (worker_scheduling) say
    #: so
    thread_priority: int = NODES["certifier"].default("thread_priority")
    #: (us, [-1, 1e+08]) while the certifier is active, hold a Linux PM QoS request of this many us on
    #: /dev/cpu_dma_latency (as cyclictest does): 0 = idle CPUs poll instead of halting, so that a 1 kHz stream
    #: finds them awake with warm caches (less CPU per segment and lower latency, at the cost of power, and of
    #: host CPU on a virtual machine). Machine-wide while held. Needs write access to /dev/cpu_dma_latency
    #: (root); if refused, nothing is held and the log and /diagnostics (cpu_dma_latency) say so; -1 = leave the
    #: machine as it is
    cpu_dma_latency: int = NODES["certifier"].default("cpu_dma_latency")
    #: ([1, 100000]) configuration changes, and withdrawals, kept for late subscribers (TRANSIENT_LOCAL depth)
    change_history: int = NODES["certifier"].default("change_history")
    #: ([1, 1e+06]) at most this many GAP CableStates per gap (one per missing segment)
    max_gap_states: int = NODES["certifier"].default("max_gap_states")
    #: ([1, 100000]) slack alarms kept for subscribers that match later, e.g. after a restart (TRANSIENT_LOCAL
    #: depth)
    alarm_history: int = NODES["certifier"].default("alarm_history")
    #: (s, [0, 600]) wall s the worker holds its first publication after start until every subscription the ROS
    #: graph shows on cable_state, slack_alarm and configuration_change is matched (the segments queue
    #: meanwhile, nothing is lost); 0 = do not wait
    start_hold: float = NODES["certifier"].default("start_hold")
    #: configure and activate the node (a managed, lifecycle node) when it starts, so that it certifies at once;
    #: false = stay unconfigured until a lifecycle manager (or ros2 lifecycle set) configures and activates it
    #: through ~/change_state
    autostart: bool = NODES["certifier"].default("autostart")


@dataclass(frozen=True)
class RecorderParams(NodeParams):
    """The recorder node's parameters (:data:`cdpr_monitor.settings.NODES`)."""

    SETTINGS: ClassVar[SettingGroup] = NODES["recorder"]

    #: topics to record (relative names follow the node's namespace); types of the suite's topics are known,
    #: others are taken from the graph when they appear
    topics: tuple[str, ...] = NODES["recorder"].default("topics")
    #: bag folder to create ('' = bags/rosbag2_<date-time>)
    output: str = NODES["recorder"].default("output")
    #: (one of zstd, lz4, none) chunk compression: zstd, lz4 or none
    compression: str = NODES["recorder"].default("compression")
    #: (B, [1024, 1.07374e+09]) chunk size, bytes (uncompressed); kill -9 loses at most the open chunk
    chunk_size: int = NODES["recorder"].default("chunk_size")
    #: (s, [0, 3600]) write the open chunk to the file at least every this many s (wall), so that kill -9 loses
    #: at most this much; 0 = only when a chunk is full
    flush_period: float = NODES["recorder"].default("flush_period")
    #: (B, [0, 1.1259e+15]) split files at this size, bytes (0 = never)
    max_bag_size: int = NODES["recorder"].default("max_bag_size")
    #: (s, [0, 1e+09]) split files after this much time, s (0 = never)
    max_bag_duration: float = NODES["recorder"].default("max_bag_duration")
    #: (s, [0, 1]) take the recorded topics' messages in batches every this many s (wall, also on sim time;
    #: their subscriptions belong to the hidden node _<name>_inbox, which nobody spins); 0 = one callback per
    #: message (several times the CPU per message at 1 kHz)
    poll_period: float = NODES["recorder"].default("poll_period")
    #: (s, [0.01, 3600]) period of the graph look-up for topics of unknown type and for type hashes, s
    discovery_period: float = NODES["recorder"].default("discovery_period")


@dataclass(frozen=True)
class JointInputParams(NodeParams):
    """The joint_input node's parameters (:data:`cdpr_monitor.settings.NODES`)."""

    SETTINGS: ClassVar[SettingGroup] = NODES["joint_input"]

    #: case file (YAML); '' = params/paper_case.yaml
    case_file: str = NODES["joint_input"].default("case_file")
    #: robot file replacing the case's ('' = the case's)
    robot_file: str = NODES["joint_input"].default("robot_file")
    #: controller file replacing the case's ('' = the case's)
    controller_file: str = NODES["joint_input"].default("controller_file")
    #: winch joint names in cable order (the JointState names of cables 1..m); [] = winch_1..winch_m (m: the
    #: robot file's cables)
    joints: tuple[str, ...] = NODES["joint_input"].default("joints")
    #: the velocity controller's joints, in the order of its commands' data; [] = joints
    command_joints: tuple[str, ...] = NODES["joint_input"].default("command_joints")
    #: (m/rad) cable length per joint angle, m/rad (the drum radius; negative if the cable pays out for a
    #: negative angle): one value for every joint or one per joint
    length_scale: tuple[float, ...] = NODES["joint_input"].default("length_scale")
    #: (m) cable length at joint position 0, m: one value or one per joint
    length_offset: tuple[float, ...] = NODES["joint_input"].default("length_offset")
    #: encoder counts per joint revolution (the position is a whole number of counts; the length error counts
    #: one whole count); 0 = positions not quantised: one value or one per joint
    counts_per_revolution: tuple[float, ...] = NODES["joint_input"].default("counts_per_revolution")
    #: (m) bound on the error of length_offset + length_scale * position beyond quantisation (calibration, drum
    #: radius), m: one value or one per joint
    calibration_error: tuple[float, ...] = NODES["joint_input"].default("calibration_error")
    #: (m/s) bound on the error of the JointState velocity (times length_scale), m/s: one value or one per joint
    #: (estimated velocities get their own derived error)
    velocity_error: tuple[float, ...] = NODES["joint_input"].default("velocity_error")
    #: (one of auto, joint_states, estimate) start velocities: joint_states (required in each sample), estimate
    #: (from two lengths under the winch model), auto (the sample's if it has velocities, else estimated)
    velocity_source: str = NODES["joint_input"].default("velocity_source")
    #: (s, [0, 10]) nominal first-order actuator time constant t_a, s (0 = the controller file's)
    actuator_time_constant: float = NODES["joint_input"].default("actuator_time_constant")
    #: (s, [0, 10]) smallest true t_a, s (0 with time_constant_max 0 = exactly actuator_time_constant)
    time_constant_min: float = NODES["joint_input"].default("time_constant_min")
    #: (s, [0, 10]) largest true t_a, s
    time_constant_max: float = NODES["joint_input"].default("time_constant_max")
    #: (s, [0, 3600]) refuse a segment longer than this, s (samples lost: a command may have been applied in
    #: between, and the winch model holds one command per segment); the samples lost are counted (samples_lost);
    #: 0 = 1.5 x sample_period (give a large value, e.g. 3600, for no limit)
    max_segment_duration: float = NODES["joint_input"].default("max_segment_duration")
    #: (s, [0, 60]) expected period of the JointStates (the joint state broadcaster's, i.e. the controller
    #: manager's update period), s; 0 = the controller file's inner_period
    sample_period: float = NODES["joint_input"].default("sample_period")
    #: publish the measurement bounds; false = exact segments (the certificates are then about the converted
    #: floats only: simulations without encoders)
    bounds: bool = NODES["joint_input"].default("bounds")
    #: ([0, 1000]) start converting once this many certifiers said ready on 'ready' with a matched winch_state
    #: subscription (earlier samples are dropped, counted); 0 = at once
    wait_for_certifiers: int = NODES["joint_input"].default("wait_for_certifiers")
    #: (s, [0.0001, 1]) take the JointStates and commands every this many s (wall) and convert them in the order
    #: of their DDS reception times (whatever the executor's callback order)
    poll_period: float = NODES["joint_input"].default("poll_period")
    #: (s, [0.01, 60]) period of /diagnostics, s (wall)
    diagnostics_period: float = NODES["joint_input"].default("diagnostics_period")
    #: (s, [0, 3600], live) faults of one kind are logged at most once per this many s (wall; the first at once,
    #: then a count)
    log_period: float = NODES["joint_input"].default("log_period")


@dataclass(frozen=True)
class TrajectoryCheckerParams(NodeParams):
    """The trajectory_checker node's parameters (:data:`cdpr_monitor.settings.NODES`)."""

    SETTINGS: ClassVar[SettingGroup] = NODES["trajectory_checker"]

    #: case file (YAML); '' = params/paper_case.yaml
    case_file: str = NODES["trajectory_checker"].default("case_file")
    #: robot file replacing the case's ('' = the case's)
    robot_file: str = NODES["trajectory_checker"].default("robot_file")
    #: controller file replacing the case's ('' = the case's)
    controller_file: str = NODES["trajectory_checker"].default("controller_file")
    #: trajectory + initial state file replacing the case's ('' = the case's)
    trajectory_file: str = NODES["trajectory_checker"].default("trajectory_file")
    #: tracker settings file replacing the case's ('' = the case's)
    tracker_file: str = NODES["trajectory_checker"].default("tracker_file")
    #: name of the CheckTrajectory action (relative: in the node's namespace)
    action_name: str = NODES["trajectory_checker"].default("action_name")
    #: (s, [0.001, 3600]) plan time between two feedback messages, s
    feedback_period: float = NODES["trajectory_checker"].default("feedback_period")
    #: (s, [0.001, 1e+06]) refuse a plan longer than this, s (bounds the work of one goal)
    max_duration: float = NODES["trajectory_checker"].default("max_duration")
    #: (one of compiled, reference) certification backend: compiled (the numba kernel) or reference (numpy,
    #: 20-100x slower)
    backend: str = NODES["trajectory_checker"].default("backend")
    #: forecast every plan winch_sim accepts (planned_trajectory, plan_status) and publish it on forecast
    #: (cdpr_msgs/Forecast); needs winch_sim's case files
    forecast_plans: bool = NODES["trajectory_checker"].default("forecast_plans")
    #: forecast_plans: the plan joint name (winch_sim's plan_joint)
    plan_joint: str = NODES["trajectory_checker"].default("plan_joint")
    #: (m, [0, 100]) forecast_plans: distance between a plan's first pose and the certified pose at its start
    #: beyond which the forecast says the plan starts elsewhere, m
    plan_start_tolerance: float = NODES["trajectory_checker"].default("plan_start_tolerance")
    #: (rad, [0, 3.2]) forecast_plans: the same for the orientation (angle), rad
    plan_start_angle_tolerance: float = NODES["trajectory_checker"].default("plan_start_angle_tolerance")
    #: (s, [0, 1]) forecast_plans: the change enclosures of a plan forecast from a later start (a live state)
    #: are published widened by this on each side (outward rounded), so that each holds every certified live
    #: enclosure of the same change no wider than this, s; 0 = the tracker's bound for a change with no
    #: undecided stretch before it in its segment (tracker.change_width_bound: 1.31e-4 s with the default
    #: tracker file; docs/forecast.md)
    live_enclosure_width: float = NODES["trajectory_checker"].default("live_enclosure_width")
