<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>cdpr_monitor</name>
  <version>0.1.0</version>
  <description>Certifies which cables of a cable-driven parallel robot are taut: ROS 2 nodes (winch simulator, certifier, recorder, bringup) and a ROS-free Python library with a command-line interface.</description>
  <maintainer email="cdpr-monitor@example.com">cdpr_monitor maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>cdpr_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <!-- launch/cdpr_monitor.launch.py (ros2 launch) -->
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <!-- the ROS-free library (cdpr_monitor.*): numerics, bags, figures. rosdep keys; on the
       PyPI-only setup of scripts/setup.sh they come from requirements/base.in -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numba-pip</exec_depend>
  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-mcap-ros2-support-pip</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <test_depend>python3-mpmath</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
