"""Launch winch_sim, certifier and recorder, each in its own process (needs a full ROS 2 install
with launch_ros: ``ros2 launch cdpr_monitor cdpr_monitor.launch.py duration:=0.2 record:=true``).

Without ROS 2 launch (as in this repository's PyPI-based environment) use ``cdpr-run bringup``.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from launch import LaunchDescription


def generate_launch_description():
    share = get_package_share_directory('cdpr_monitor')
    params = os.path.join(share, 'params', 'nodes')
    duration = LaunchConfiguration('duration')
    rate = LaunchConfiguration('rate')
    case_file = LaunchConfiguration('case_file')
    return LaunchDescription([
        DeclareLaunchArgument('duration', default_value='0.2', description='simulated seconds'),
        DeclareLaunchArgument('rate', default_value='0.0',
                              description='real-time factor; 0 = as fast as the certifier keeps up'),
        DeclareLaunchArgument('case_file', default_value='', description="case file ('' = paper case)"),
        DeclareLaunchArgument('record', default_value='true', description='run the recorder'),
        DeclareLaunchArgument('bag', default_value='', description="bag folder ('' = bags/rosbag2_<date>)"),
        DeclareLaunchArgument('use_sim_time', default_value='false',
                              description='nodes follow /clock published by winch_sim'),
        Node(package='cdpr_monitor', executable='certifier', name='certifier', output='screen',
             parameters=[os.path.join(params, 'certifier.yaml'),
                         {'case_file': case_file, 'use_sim_time': LaunchConfiguration('use_sim_time')}]),
        Node(package='cdpr_monitor', executable='recorder', name='recorder', output='screen',
             condition=IfCondition(LaunchConfiguration('record')),
             parameters=[os.path.join(params, 'recorder.yaml'), {'output': LaunchConfiguration('bag')}]),
        Node(package='cdpr_monitor', executable='winch_sim', name='winch_sim', output='screen',
             parameters=[os.path.join(params, 'winch_sim.yaml'),
                         {'case_file': case_file, 'duration': duration, 'rate': rate}]),
    ])
