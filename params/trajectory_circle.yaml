# The paper's test trajectory (section III): a horizontal circle centred at (0, 0, 2), radius 1 m,
# constant orientation, performed in 20 s, starting at (1, 0, 2).
# Units: metres, seconds, radians. World frame: z up (REP 103).
trajectory:
  kind: circle                    # trajectory kind: circle, waypoints, csv or caspr (docs/trajectories.md)
  centre: [0.0, 0.0, 2.0]         # circle centre (platform frame origin), m, world frame; circle lies in the plane z = centre z
  radius: 1.0                     # circle radius, m
  duration: 20.0                  # time to run the full circle once, s
  start_angle: 0.0                # angle at t = 0, rad, about world z from world x (0 => start at centre + (radius, 0, 0))
  orientation_rpy: [0.0, 0.0, 0.0]  # constant platform orientation, rad, roll-pitch-yaw about fixed world x, y, z
  timing: constant_speed          # time law along the circle (only 'constant_speed' is supported)

# State of the robot at t = 0.
initial_state:
  configuration: [3, 4, 5, 6, 7, 8]  # one-based numbers of the cables taut at t = 0 (the paper's CC 345678)
  extra_length:                   # one-based cable number -> length added to its inverse-kinematics length at t = 0, m
    1: 0.05                       # cable 1: 5 cm of slack
    2: 0.05                       # cable 2: 5 cm of slack
  actuator_velocity: 0.0          # actuator (cable length) velocities at t = 0, m/s: a scalar for all cables or one per cable
