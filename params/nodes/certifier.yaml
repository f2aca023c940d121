# ROS 2 parameters of certifier (use: --ros-args --params-file params/nodes/certifier.yaml).
/**/certifier:                # certifier in any namespace
  ros__parameters:
    case_file: ""              # case file; "" = params/paper_case.yaml (robot, tracker, initial state)
    robot_file: ""             # replaces the case's robot file
    trajectory_file: ""        # replaces the case's trajectory + initial state file
    tracker_file: ""           # replaces the case's tracker settings
    initial_configuration: ""  # "" = the case's; "345678"; or "acquire" (certify it at segment 0)
    time_tolerance: 1.0e-9     # s: allowed mismatch between a segment start and the previous end
    diagnostics_period: 1.0    # s wall
    lag_warning: 1.0           # s wall: diagnostics WARN above this lag behind the winch
    markers_every: 20          # publish cable_markers every n-th segment (20: 50 Hz at 1 kHz; 1 = every one)
    pose_every: 1              # publish platform_pose every n-th certified segment
    poll_period: 0.002         # s: the worker takes waiting WinchStates in batches this often (0 = a callback each)
    change_history: 100        # configuration changes kept for late subscribers
    max_gap_states: 100        # at most this many GAP CableStates per gap
