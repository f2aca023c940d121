"""Launch winch_sim, certifier and recorder, each in its own process, in one namespace (needs a
full ROS 2 install with launch_ros):

    ros2 launch cdpr_monitor cdpr_monitor.launch.py duration:=0.2 record:=true
    ros2 launch cdpr_monitor cdpr_monitor.launch.py namespace:=robot2 publish_clock:=false
    ros2 launch cdpr_monitor cdpr_monitor.launch.py output:=standard

``output:=standard``: winch_sim publishes what a ros2_control robot does (joint_states in rad
with 20-bit encoder positions, velocity_controller/commands) and joint_input, launched too,
turns it into winch_state for the certifier (params/nodes/joint_input.yaml).

The processes may start in any order: winch_sim waits until ``wait_for_certifiers`` certifiers
(and the recorder when ``record`` is true) said ready on ``ready``.  The launch ends by itself
when the run is over: winch_sim marks its last segment (``last_segment``), exits once it is
acknowledged, and its exit shuts the launch down (SIGINT to the certifier and the recorder,
which closes a complete bag); ``keep_alive:=true`` keeps the certifier and the recorder up
after it (for a next run, e.g. by another controller).  Two robots side by side: one
launch per namespace, ``/clock`` published by only one of them (``publish_clock:=false`` in the
others).  Without ROS 2 launch (as in this repository's PyPI-based environment) use
``cdpr-run bringup`` or one ``cdpr-run <exe>`` per node.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch.actions import DeclareLaunchArgument, Shutdown
from launch.conditions import IfCondition, UnlessCondition
from launch.substitutions import EqualsSubstitution, LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

from launch import LaunchDescription

# name -> (default, description); each becomes a launch argument
ARGUMENTS = {
    'namespace': ('', "namespace of the three nodes and their relative topics ('' = none)"),
    'duration': ('0.2', 'simulated seconds (0 = the trajectory)'),
    'rate': ('0.0', 'real-time factor; 0 = flow control: as fast as the certifier acknowledges'),
    'max_in_flight': ('8', 'segments published ahead of the last acknowledged one; 0 = unlimited (rate > 0)'),
    'wait_for_certifiers': ('1', 'winch_sim starts once this many certifiers are ready; 0 = at once'),
    'start_delay': ('0.5', 'wall s winch_sim waits after that (discovery)'),
    'publish_clock': ('true', 'winch_sim publishes /clock (false in all namespaces but one)'),
    'case_file': ('', "case file ('' = the paper case)"),
    'initial_configuration': ('', "certifier: taut cables at segment 0 ('' = the case's, 'acquire')"),
    'record': ('true', 'run the recorder (winch_sim then also waits for it)'),
    'bag': ('', "bag folder ('' = bags/rosbag2_<date-time>)"),
    'use_sim_time': ('false', 'nodes follow /clock'),
    'output': ('winch_state', "winch_sim's output: winch_state, or standard (JointState + velocity commands, "
               'converted by a joint_input node launched with it)'),
    'keep_alive': ('false', 'keep the certifier and the recorder up when winch_sim has ended its run '
                   '(false: the launch ends with the run)'),
    'check_trajectories': ('true', 'run trajectory_checker (the CheckTrajectory action: plans forecast before '
                           'they run; with trajectory_source topic also the forecast of every plan winch_sim '
                           'accepts, on forecast, and the FORECAST alarms)'),
    'trajectory_source': ('file', "winch_sim's trajectory: file (the case's) or topic (plans on "
                          'planned_trajectory)'),
}


def generate_launch_description():
    """The launch description: winch_sim, certifier and recorder in the namespace argument."""
    share = get_package_share_directory('cdpr_monitor')
    params = os.path.join(share, 'params', 'nodes')
    arg = {name: LaunchConfiguration(name) for name in ARGUMENTS}
    # launch_ros reads a substituted parameter value as YAML ('' would be null, '345678' an
    # integer): the string parameters keep their text
    text = {name: ParameterValue(arg[name], value_type=str)
            for name in ('case_file', 'initial_configuration', 'bag', 'output', 'trajectory_source')}
    common = {'namespace': arg['namespace'], 'output': 'screen'}
    sim_time = {'use_sim_time': arg['use_sim_time']}
    return LaunchDescription([
        *(DeclareLaunchArgument(name, default_value=default, description=text)
          for name, (default, text) in ARGUMENTS.items()),
        Node(package='cdpr_monitor', executable='certifier', name='certifier', **common,
             parameters=[os.path.join(params, 'certifier.yaml'), sim_time,
                         {'case_file': text['case_file'],
                          'initial_configuration': text['initial_configuration']}]),
        Node(package='cdpr_monitor', executable='recorder', name='recorder', **common,
             condition=IfCondition(arg['record']),
             parameters=[os.path.join(params, 'recorder.yaml'), sim_time, {'output': text['bag']}]),
        Node(package='cdpr_monitor', executable='joint_input', name='joint_input', **common,
             condition=IfCondition(EqualsSubstitution(arg['output'], 'standard')),
             parameters=[os.path.join(params, 'joint_input.yaml'), sim_time, {'case_file': text['case_file']}]),
        Node(package='cdpr_monitor', executable='trajectory_checker', name='trajectory_checker', **common,
             condition=IfCondition(arg['check_trajectories']),
             parameters=[os.path.join(params, 'trajectory_checker.yaml'), sim_time,
                         {'case_file': text['case_file']}]),
        # winch_sim exits at the end of its run (exit_when_done, true in winch_sim.yaml): the launch then
        # shuts down, unless keep_alive
        Node(package='cdpr_monitor', executable='winch_sim', name='winch_sim', **common,
             on_exit=[Shutdown(reason='winch_sim ended its run', condition=UnlessCondition(arg['keep_alive']))],
             parameters=[os.path.join(params, 'winch_sim.yaml'), sim_time,
                         {'case_file': text['case_file'], 'duration': arg['duration'], 'rate': arg['rate'],
                          'max_in_flight': arg['max_in_flight'],
                          'wait_for_certifiers': arg['wait_for_certifiers'],
                          'wait_for_recorder': arg['record'], 'start_delay': arg['start_delay'],
                          'publish_clock': arg['publish_clock'], 'output': text['output'],
                          'trajectory_source': text['trajectory_source']}]),
    ])
