# ring12: a 12-cable suspended CDPR designed for this project (not a real robot), for scaling
# benchmarks (12 cables => many candidate cable configurations).
# Exit points: four groups of three on a circle of radius 6 m at height 6 m, groups centred at
# azimuths 0, 90, 180, 270 deg (at -10, 0, +10 deg). Attachment points: 12 distinct points on a
# circle of radius 0.6 m of the platform; the middle cable of each group attaches at z = 0.8 m,
# the outer two at z = 0, rotated by +110, 180, -110 deg from their exit point's azimuth.
# Sanity check (scipy linprog, identity orientation): the wrench matrix has rank 6 and tensions
# of at least ~190 N (at most 5000 N) balance gravity at the home pose; also at (1,0,2), (0,-1,3).
# Units: metres, kilograms, seconds, newtons. World frame: z up (REP 103).
robot:
  name: ring12                      # identifier (string)
  source: cdpr_monitor project design (12-cable suspended ring frame, not a real robot)  # citation string
  gravity: [0.0, 0.0, -9.81]        # gravity acceleration, m/s^2, world frame
  platform_mass: 120.0              # platform mass, kg
  centre_of_mass: [0.0, 0.0, 0.3]   # centre of mass, m, platform frame
  reference_points: [1, 2, 3, 4]    # one-based cable numbers whose attachment points parametrise the pose (non-coplanar)
  tension_limits: [10.0, 5000.0]    # [min, max] cable tension, N (informative)
  home_position: [0.0, 0.0, 2.0]    # home position of the platform frame origin, m, world frame (orientation identity)
  cables:                           # cable i (one-based) is the i-th entry
    - exit_point: [5.9088, -1.0419, 6.0]     # cable 1: exit point, m, world frame
      attachment_point: [-0.1042, 0.5909, 0.0] # cable 1: attachment point, m, platform frame
    - exit_point: [6.0, 0.0, 6.0]            # cable 2: exit point, m, world frame
      attachment_point: [-0.6, 0.0, 0.8]       # cable 2: attachment point, m, platform frame
    - exit_point: [5.9088, 1.0419, 6.0]      # cable 3: exit point, m, world frame
      attachment_point: [-0.1042, -0.5909, 0.0] # cable 3: attachment point, m, platform frame
    - exit_point: [1.0419, 5.9088, 6.0]      # cable 4: exit point, m, world frame
      attachment_point: [-0.5909, -0.1042, 0.0] # cable 4: attachment point, m, platform frame
    - exit_point: [0.0, 6.0, 6.0]            # cable 5: exit point, m, world frame
      attachment_point: [0.0, -0.6, 0.8]       # cable 5: attachment point, m, platform frame
    - exit_point: [-1.0419, 5.9088, 6.0]     # cable 6: exit point, m, world frame
      attachment_point: [0.5909, -0.1042, 0.0] # cable 6: attachment point, m, platform frame
    - exit_point: [-5.9088, 1.0419, 6.0]     # cable 7: exit point, m, world frame
      attachment_point: [0.1042, -0.5909, 0.0] # cable 7: attachment point, m, platform frame
    - exit_point: [-6.0, 0.0, 6.0]           # cable 8: exit point, m, world frame
      attachment_point: [0.6, 0.0, 0.8]        # cable 8: attachment point, m, platform frame
    - exit_point: [-5.9088, -1.0419, 6.0]    # cable 9: exit point, m, world frame
      attachment_point: [0.1042, 0.5909, 0.0]  # cable 9: attachment point, m, platform frame
    - exit_point: [-1.0419, -5.9088, 6.0]    # cable 10: exit point, m, world frame
      attachment_point: [0.5909, 0.1042, 0.0]  # cable 10: attachment point, m, platform frame
    - exit_point: [0.0, -6.0, 6.0]           # cable 11: exit point, m, world frame
      attachment_point: [0.0, 0.6, 0.8]        # cable 11: attachment point, m, platform frame
    - exit_point: [1.0419, -5.9088, 6.0]     # cable 12: exit point, m, world frame
      attachment_point: [-0.5909, 0.1042, 0.0] # cable 12: attachment point, m, platform frame
