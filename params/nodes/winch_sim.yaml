# ROS 2 parameters of winch_sim (use: --ros-args --params-file params/nodes/winch_sim.yaml).
# '' / 0 mean "take it from the case files" (params/paper_case.yaml and the files it names).
/**/winch_sim:                # winch_sim in any namespace
  ros__parameters:
    case_file: ""              # case file; "" = params/paper_case.yaml
    robot_file: ""             # replaces the case's robot file
    controller_file: ""        # replaces the case's controller file
    trajectory_file: ""        # replaces the case's trajectory + initial state file
    gain: 0.0                  # outer-loop gain K, 1/s (0 = controller file)
    actuator_time_constant: 0.0  # t_a, s (0 = controller file)
    inner_period: 0.0          # inner loop / segment period, s (0 = controller file)
    outer_period: 0.0          # outer loop period, s, integer multiple >= 2 of inner_period (0 = file)
    duration: 0.2              # simulated seconds to run (0 = the trajectory's duration)
    rate: 0.0                  # real-time factor; 0 = as fast as the certifier acknowledges
    publish_clock: true        # publish /clock with the segment start times
    joint_states_every: 10     # output winch_state: joint_states every n-th segment and with the last (10: 100 Hz)
    max_in_flight: 8           # segments published ahead of the last cable_state acknowledgement
    wait_for_certifiers: 1     # start once this many certifiers said ready (0 = do not wait)
    wait_for_recorder: true    # and a ready recorder (the bag holds the run from segment 0 in any start order)
    recorder_timeout: 0.0      # s wall: start without the recorder after this long, with a warning (0 = wait)
    wait_for_subscribers: 0    # and at least this many winch_state subscriptions
    start_delay: 0.5           # s wall to wait after that (discovery of the other topics)
    exit_when_done: true       # exit at the end of the run (false: stay up, stream publishers withdrawn)
    output: winch_state        # winch_state, or standard: joint_states (rad) + velocity_controller/commands (run joint_input)
    joints: []                 # output standard: joint names of cables 1..m; [] = winch_1..winch_m
    length_scale: [0.0625]     # output standard: m/rad (drum radius); one value or one per joint
    length_offset: [0.0]       # output standard: m, cable length at joint position 0
    counts_per_revolution: [1048576.0]  # output standard: encoder counts per revolution; 0 = not quantised
    trajectory_source: file    # file (the trajectory file's) or topic (plans on planned_trajectory; duration 0 = no set end)
    plan_joint: platform       # topic: the one joint name of a plan (MultiDOFJointTrajectory joint_names)
    plan_position_tolerance: 0.001   # topic: largest jump of the desired position at a plan's start, m
    plan_orientation_tolerance: 0.01  # topic: largest jump of the desired orientation at a plan's start, rad
