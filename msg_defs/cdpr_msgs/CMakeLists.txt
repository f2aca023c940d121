cmake_minimum_required(VERSION 3.16)
project(cdpr_msgs NONE)

# Only the C and C++ compilers of the typesupport libraries are needed.
enable_language(C CXX)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(trajectory_msgs REQUIRED)
find_package(action_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(unique_identifier_msgs REQUIRED)

# Workaround (ROS 2 Jazzy PyPI wheels): the imported *__rosidl_generator_py targets
# of the message packages we depend on name the include directory of the wheel build
# machine (/opt/python/cp311-cp311/include/python3.11), which does not exist here, and
# CMake fails at generate time. Clear it; the Python include dirs come from
# find_package(Python3) in rosidl_generator_py anyway.
foreach(_dep std_msgs geometry_msgs builtin_interfaces trajectory_msgs action_msgs unique_identifier_msgs service_msgs)
  if(TARGET ${_dep}::${_dep}__rosidl_generator_py)
    set_target_properties(${_dep}::${_dep}__rosidl_generator_py
      PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "")
  endif()
endforeach()

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/WinchState.msg"
  "msg/CableState.msg"
  "msg/ConfigurationChange.msg"
  "msg/SlackAlarm.msg"
  "msg/Withdrawal.msg"
  "msg/ShortStretch.msg"
  "msg/Forecast.msg"
  "action/CheckTrajectory.action"
  DEPENDENCIES std_msgs geometry_msgs trajectory_msgs builtin_interfaces action_msgs unique_identifier_msgs
)

# Environment hook: when the ROS 2 Jazzy runtime comes from a Python virtual environment
# (scripts/setup.sh passes -DCDPR_VENV_PREFIX=<repo>/.venv), `source install/setup.bash`
# alone puts that venv's bin/ first on PATH (its python has rclpy) and its prefix on
# AMENT_PREFIX_PATH (rmw implementation, message packages).
if(CDPR_VENV_PREFIX)
  file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/env_hook/cdpr_venv.dsv"
    "prepend-non-duplicate;AMENT_PREFIX_PATH;${CDPR_VENV_PREFIX}\n"
    "prepend-non-duplicate;PATH;${CDPR_VENV_PREFIX}/bin\n")
  file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/env_hook/cdpr_venv.sh"
    "ament_prepend_unique_value AMENT_PREFIX_PATH \"${CDPR_VENV_PREFIX}\"\n"
    "ament_prepend_unique_value PATH \"${CDPR_VENV_PREFIX}/bin\"\n")
  ament_environment_hooks(
    "${CMAKE_CURRENT_BINARY_DIR}/env_hook/cdpr_venv.dsv"
    "${CMAKE_CURRENT_BINARY_DIR}/env_hook/cdpr_venv.sh")
endif()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
