# Test trajectory (test/test_geometry.py): a horizontal circle of radius 1.75 m around the
# RoboCrane's home pose (0, 0, 1.5), constant identity orientation, in 10 s. Beyond about 1.5 m
# from the centre some tensions of the 6-cable configuration are negative: at the start
# (1.75, 0, 1.5) the declared 123456 does not hold (cable 1's tension -0.92 N): the tracker
# refuses it and acquires 23456 at t = 0, then the platform hangs on 5 and 4 cables (23456,
# 3456, 13456 in the first 1.2 s, every change certified).
# Units: metres, seconds, radians. World frame: z up (REP 103).
trajectory:
  kind: circle                    # trajectory kind (only 'circle' is supported)
  centre: [0.0, 0.0, 1.5]         # circle centre (platform frame origin), m, world frame
  radius: 1.75                    # circle radius, m
  duration: 10.0                  # time to run the full circle once, s
  start_angle: 0.0                # angle at t = 0, rad (0 => start at centre + (radius, 0, 0))
  orientation_rpy: [0.0, 0.0, 0.0]  # constant platform orientation, rad, roll-pitch-yaw
  timing: constant_speed          # time law along the circle

# State of the robot at t = 0.
initial_state:
  configuration: [1, 2, 3, 4, 5, 6]  # one-based numbers of the cables taut at t = 0
  extra_length: {}                # no slack cable: all 6 cables at their inverse-kinematics lengths
  actuator_velocity: 0.0          # actuator velocities at t = 0, m/s
