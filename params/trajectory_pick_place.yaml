# A pick-and-place motion of CoGiRo written as timed waypoints (docs/trajectories.md): from the
# paper's start (1, 0, 2) down to a pick point, a hold, a move with a change of orientation to a
# place point, a hold, and back through a waypoint crossed at speed.  Segments between two
# waypoints at rest are straight lines (waypoints.py: quintic rest-to-rest time law).
# Units: metres, seconds, radians. World frame: z up (REP 103).
trajectory:
  kind: waypoints
  derivatives: given              # derivatives not given are zero: every waypoint without a velocity is a stop
  waypoints:
    - t: 0.0                      # s from the start (the first waypoint is at 0)
      position: [1.0, 0.0, 2.0]   # m, world frame: the paper's start
      rpy: [0.0, 0.0, 0.0]        # rad, roll-pitch-yaw about fixed world x, y, z
    - t: 2.0                      # straight line down to the pick point
      position: [1.0, 0.0, 1.6]
    - hold: 0.3                   # s: the platform still at the previous waypoint (pick)
    - dt: 3.0                     # s after the previous entry: straight line, the orientation turning
      position: [-0.4, 0.7, 2.1]
      quaternion: [0.0, 0.0, 0.1494381, 0.9887711]  # [x, y, z, w]: 0.3 rad about world z
    - hold: 0.3                   # place
    - dt: 1.5                     # crossed at speed, not a stop
      position: [0.3, 0.4, 2.2]
      rpy: [0.03, -0.02, 0.15]
      velocity: [0.35, -0.2, -0.05]    # m/s, world frame
      angular_velocity: [0.0, 0.0, -0.1]  # rad/s, platform frame
    - dt: 1.5
      position: [1.0, 0.0, 2.0]   # back at the start
      rpy: [0.0, 0.0, 0.0]
    - hold: 0.2

# State of the robot at t = 0 (as the paper's case: CC 345678, 5 cm of slack on cables 1 and 2).
initial_state:
  configuration: [3, 4, 5, 6, 7, 8]  # one-based numbers of the cables taut at t = 0
  extra_length:                   # one-based cable number -> length added to its inverse-kinematics length at t = 0, m
    1: 0.05
    2: 0.05
  actuator_velocity: 0.0          # actuator velocities at t = 0, m/s
