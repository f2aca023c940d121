# ROS 2 parameters of trajectory_checker (use: --ros-args --params-file params/nodes/trajectory_checker.yaml).
# It serves the CheckTrajectory action: a plan forecast before it runs (docs/forecast.md).
/**/trajectory_checker:        # trajectory_checker in any namespace
  ros__parameters:
    case_file: ""              # case file; "" = params/paper_case.yaml (robot, controller, tracker)
    robot_file: ""             # replaces the case's robot file
    controller_file: ""        # replaces the case's controller file
    tracker_file: ""           # replaces the case's tracker settings file
    action_name: check_trajectory  # the action's name (relative: in the node's namespace)
    feedback_period: 0.1       # s of plan time between two feedback messages
    max_duration: 3600.0       # s: a longer plan is refused
    backend: compiled          # compiled | reference
