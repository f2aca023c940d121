# ROS 2 parameters of certifier (use: --ros-args --params-file params/nodes/certifier.yaml).
/**/certifier:                # certifier in any namespace
  ros__parameters:
    case_file: ""              # case file; "" = params/paper_case.yaml (robot, tracker, initial state)
    robot_file: ""             # replaces the case's robot file
    trajectory_file: ""        # replaces the case's trajectory + initial state file
    tracker_file: ""           # replaces the case's tracker settings
    initial_configuration: ""  # "" = the case's; "345678"; or "acquire" (certify it at segment 0)
    time_tolerance: 0.0        # s: mismatch allowed between a segment start and the previous end beyond rounding (0: exact)
    diagnostics_period: 1.0    # s wall
    lag_warning: 1.0           # s wall: diagnostics WARN above this lag behind the winch
    markers_every: 20          # publish cable_markers every n-th segment (20: 50 Hz at 1 kHz; 1 = every one)
    pose_every: 10             # publish platform_pose every n-th certified segment (10: 100 Hz at 1 kHz)
    length_tolerance: 0.0      # m: the same for the start lengths against the previous segment's model end, beyond rounding and the bounds
    velocity_tolerance: 0.0    # m/s: the same for the actuator velocities
    stall_timeout: 2.0         # wall s without winch_state before the stall alarm (0 = never)
    max_queue: 300000          # WinchStates waiting for the worker at most; beyond: dropped and reported
    thread_priority: 10        # SCHED_FIFO priority of the worker thread (0 = normal scheduler; needs an rtprio limit)
    cpu_dma_latency: -1        # us: PM QoS request held while active (0 = idle CPUs poll; needs root); -1 = leave the machine
    change_history: 100        # configuration changes kept for late subscribers
    max_gap_states: 100        # at most this many GAP CableStates per gap
    alarm_history: 1000        # slack alarms kept for subscribers that match later (TRANSIENT_LOCAL depth)
    start_hold: 5.0            # wall s: first publication held until the graph's subscriptions are matched (0 = no hold)
    autostart: true            # configure and activate at start (a lifecycle node); false = wait for a lifecycle manager
