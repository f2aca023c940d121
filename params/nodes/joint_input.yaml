# ROS 2 parameters of joint_input (use: --ros-args --params-file params/nodes/joint_input.yaml).
# It turns a ros2_control robot's joint_states and its velocity controller's commands into the
# bounded winch_state segments the certifier checks. These values match winch_sim's
# "output: standard" defaults; on a real robot give your joints, drum radii, offsets, encoder
# counts and error bounds (docs/nodes.md, "joint_input"), and remap the command topic:
#   --ros-args --params-file params/nodes/joint_input.yaml -r velocity_controller/commands:=/winch_controller/commands
/**/joint_input:              # joint_input in any namespace
  ros__parameters:
    case_file: ""              # case file; "" = params/paper_case.yaml (number of cables, t_a)
    robot_file: ""             # replaces the case's robot file
    controller_file: ""        # replaces the case's controller file
    joints: []                 # JointState names of cables 1..m; [] = winch_1..winch_m
    command_joints: []         # the velocity controller's joints in its commands' order; [] = joints
    length_scale: [0.0625]     # m/rad: cable length per joint angle (drum radius); one value or one per joint
    length_offset: [0.0]       # m: cable length at joint position 0; one value or one per joint
    counts_per_revolution: [1048576.0]  # encoder counts per revolution (20 bit); 0 = not quantised
    calibration_error: [0.0]   # m: bound on the length error beyond one encoder count
    velocity_error: [0.0]      # m/s: bound on the JointState velocity's error
    velocity_source: auto      # joint_states | estimate | auto (the sample's, else estimated)
    actuator_time_constant: 0.0  # t_a, s (0 = the controller file's)
    time_constant_min: 0.0     # true t_a in [min, max], s; both 0 = exactly t_a
    time_constant_max: 0.0
    max_segment_duration: 0.0  # s: refuse longer segments (samples lost); 0 = 1.5 x sample_period
    sample_period: 0.0         # s: expected JointState period; 0 = the controller file's inner_period
    bounds: true               # false = exact segments (no error bounds: simulations without encoders)
    wait_for_certifiers: 1     # start converting once this many certifiers are ready (0 = at once)
    poll_period: 0.001         # s wall: JointStates and commands taken and converted in reception order this often
    diagnostics_period: 1.0    # s wall
    log_period: 5.0            # s wall: a fault kind is logged at most this often (then with a count)
