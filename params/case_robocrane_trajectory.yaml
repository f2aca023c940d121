# Trajectory and initial state of case_robocrane.yaml: a horizontal circle of radius 0.5 m
# around the RoboCrane's home pose (0, 0, 1.5), constant identity orientation, in 10 s.
# Units: metres, seconds, radians. World frame: z up (REP 103).
trajectory:
  kind: circle                    # trajectory kind: circle, waypoints, csv or caspr (docs/trajectories.md)
  centre: [0.0, 0.0, 1.5]         # circle centre (platform frame origin), m, world frame
  radius: 0.5                     # circle radius, m
  duration: 10.0                  # time to run the full circle once, s
  start_angle: 0.0                # angle at t = 0, rad (0 => start at centre + (radius, 0, 0))
  orientation_rpy: [0.0, 0.0, 0.0]  # constant platform orientation, rad, roll-pitch-yaw
  timing: constant_speed          # time law along the circle

# State of the robot at t = 0.
initial_state:
  configuration: [1, 2, 3, 4, 5, 6]  # one-based numbers of the cables taut at t = 0
  extra_length: {}                # no slack cable: all 6 cables at their inverse-kinematics lengths
  actuator_velocity: 0.0          # actuator velocities at t = 0, m/s
