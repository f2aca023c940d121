"""The nodes' shared layer, re-exported from the modules it was split into (kept so that code
written against ``nodes.common`` still imports; new code imports the module it needs):

* :mod:`.topics`: topic names, QoS profiles, graph names;
* :mod:`.parameters`: declared parameters;
* :mod:`.runtime`: DDS profiles, executors, signals, ``run_main``, wall timers;
* :mod:`.ready`: the start handshake;
* :mod:`.cases`: the case a node runs with;
* :mod:`.messages`: messages of the library's results;
* :mod:`.cdr`: serialized messages written and read directly;
* :mod:`cdpr_monitor.pose_summary`: the mid pose and certified half-widths a CableState publishes.
"""

from __future__ import annotations

from ..pose_summary import BoxSummarizer as BoxSummarizer
from ..pose_summary import BoxSummary as BoxSummary
from ..pose_summary import MidPose as MidPose
from ..pose_summary import Rotation9 as Rotation9
from .cases import add_case_arguments_help as add_case_arguments_help
from .cases import load_case as load_case
from .cases import override_controller as override_controller
from .cdr import CableStateBuilder as CableStateBuilder
from .cdr import WinchCdr as WinchCdr
from .cdr import cable_state_msg as cable_state_msg
from .cdr import header_sequence as header_sequence
from .cdr import pose_stamped_cdr as pose_stamped_cdr
from .cdr import segment_from_cdr as segment_from_cdr
from .cdr import winch_state_from_cdr as winch_state_from_cdr
from .cdr import winch_state_last_segment as winch_state_last_segment
from .messages import change_msg as change_msg
from .messages import diagnostic_array as diagnostic_array
from .messages import gap_state_msg as gap_state_msg
from .messages import label as label
from .messages import one_based as one_based
from .messages import pose_msg as pose_msg
from .messages import seconds as seconds
from .messages import segment_from_msg as segment_from_msg
from .messages import stamp as stamp
from .messages import winch_state_msg as winch_state_msg
from .messages import withdrawal_msg as withdrawal_msg
from .parameters import ParameterError as ParameterError
from .parameters import ParameterTable as ParameterTable
from .parameters import case_file_parameters as case_file_parameters
from .parameters import coerce_parameter as coerce_parameter
from .parameters import declare_parameters as declare_parameters
from .parameters import parameter as parameter
from .parameters import parameter_table as parameter_table
from .parameters import reject_unknown_parameters as reject_unknown_parameters
from .ready import READY_PERIOD as READY_PERIOD
from .ready import ROLE_CERTIFIER as ROLE_CERTIFIER
from .ready import ROLE_JOINT_INPUT as ROLE_JOINT_INPUT
from .ready import ROLE_RECORDER as ROLE_RECORDER
from .ready import ReadyAnnouncer as ReadyAnnouncer
from .runtime import DDS_PROFILES_FILE as DDS_PROFILES_FILE
from .runtime import DEFAULT_EXECUTOR as DEFAULT_EXECUTOR
from .runtime import EXECUTORS as EXECUTORS
from .runtime import FLUSH_TIMEOUT as FLUSH_TIMEOUT
from .runtime import START_ERRORS as START_ERRORS
from .runtime import CpuLatencyRequest as CpuLatencyRequest
from .runtime import StopSignals as StopSignals
from .runtime import add_executor_argument as add_executor_argument
from .runtime import flush_publishers as flush_publishers
from .runtime import freeze_gc as freeze_gc
from .runtime import make_executor as make_executor
from .runtime import one_line as one_line
from .runtime import real_time_priority as real_time_priority
from .runtime import released_if_construction_fails as released_if_construction_fails
from .runtime import run_main as run_main
from .runtime import run_node as run_node
from .runtime import spin_until as spin_until
from .runtime import use_dds_profiles as use_dds_profiles
from .runtime import wall_timer as wall_timer
from .topics import FRAME as FRAME
from .topics import STREAM_DEPTH as STREAM_DEPTH
from .topics import SUITE_TOPICS as SUITE_TOPICS
from .topics import TOPIC_ALARM as TOPIC_ALARM
from .topics import TOPIC_CABLE_STATE as TOPIC_CABLE_STATE
from .topics import TOPIC_CHANGE as TOPIC_CHANGE
from .topics import TOPIC_CLOCK as TOPIC_CLOCK
from .topics import TOPIC_COMMANDS as TOPIC_COMMANDS
from .topics import TOPIC_DIAGNOSTICS as TOPIC_DIAGNOSTICS
from .topics import TOPIC_JOINT_STATES as TOPIC_JOINT_STATES
from .topics import TOPIC_MARKERS as TOPIC_MARKERS
from .topics import TOPIC_POSE as TOPIC_POSE
from .topics import TOPIC_READY as TOPIC_READY
from .topics import TOPIC_WINCH_STATE as TOPIC_WINCH_STATE
from .topics import TOPIC_WITHDRAWAL as TOPIC_WITHDRAWAL
from .topics import UNKNOWN_NODE_NAMES as UNKNOWN_NODE_NAMES
from .topics import endpoint_node_name as endpoint_node_name
from .topics import input_qos as input_qos
from .topics import latched_qos as latched_qos
from .topics import ready_qos as ready_qos
from .topics import stream_qos as stream_qos
