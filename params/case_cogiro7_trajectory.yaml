# Trajectory and initial state of the scaling benchmark case case_cogiro7.yaml (cogiro7: CoGiRo without its cable 2):
# the paper's circle (as params/trajectory_circle.yaml: centre (0, 0, 2), radius 1 m, 20 s, start (1, 0, 2)).
# Initial configuration 234567 = CoGiRo's 345678 (the paper's), cable 1 slack by 5 cm; certified FEASIBLE and unique by Tracker.acquire at t = 0.
# Units: metres, seconds, radians. World frame: z up (REP 103).
trajectory:
  kind: circle                    # trajectory kind: circle, waypoints, csv or caspr (docs/trajectories.md)
  centre: [0.0, 0.0, 2.0]         # circle centre (platform frame origin), m, world frame
  radius: 1.0                     # circle radius, m
  duration: 20.0                  # time to run the full circle once, s
  start_angle: 0.0                # angle at t = 0, rad (0 => start at centre + (radius, 0, 0))
  orientation_rpy: [0.0, 0.0, 0.0]  # constant platform orientation, rad, roll-pitch-yaw
  timing: constant_speed          # time law along the circle

# State of the robot at t = 0.
initial_state:
  configuration: [2, 3, 4, 5, 6, 7]  # one-based numbers of the cables taut at t = 0
  extra_length:                   # one-based cable number -> length added to its inverse-kinematics length, m
    1: 0.05                       # cable 1: 5 cm of slack (the paper's state without CoGiRo's cable 2)
  actuator_velocity: 0.0          # actuator velocities at t = 0, m/s
