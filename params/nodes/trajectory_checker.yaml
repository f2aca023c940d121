# ROS 2 parameters of trajectory_checker (use: --ros-args --params-file params/nodes/trajectory_checker.yaml).
# It serves the CheckTrajectory action: a plan forecast before it runs (docs/forecast.md).
/**/trajectory_checker:        # trajectory_checker in any namespace
  ros__parameters:
    case_file: ""              # case file; "" = params/paper_case.yaml (robot, controller, tracker)
    robot_file: ""             # replaces the case's robot file
    controller_file: ""        # replaces the case's controller file
    trajectory_file: ""        # replaces the case's trajectory + initial state file (forecast_plans: winch_sim's start)
    tracker_file: ""           # replaces the case's tracker settings file
    action_name: check_trajectory  # the action's name (relative: in the node's namespace)
    feedback_period: 0.1       # s of plan time between two feedback messages
    max_duration: 3600.0       # s: a longer plan is refused
    backend: compiled          # compiled | reference
    forecast_plans: true       # forecast every plan winch_sim accepts, published on forecast (cdpr_msgs/Forecast)
    plan_joint: platform       # the plan joint name (winch_sim's plan_joint)
    plan_start_tolerance: 0.01 # m: a plan's first pose farther from the certified pose at its start is said so
    plan_start_angle_tolerance: 0.01  # rad: the same for the orientation
    live_enclosure_width: 0.0  # s: later-start forecasts widened by this each way; 0 = tracker.change_width_bound
