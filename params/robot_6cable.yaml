# hex6: a symmetric 6-cable suspended CDPR designed for this project (not a real robot).
# Exit points: three pairs on a circle of radius 5 m at height 5 m, pairs centred at
# azimuths 0, 120, 240 deg (+-15 deg). Attachment points: on a circle of radius 0.5 m of the
# platform, odd cables at z = 0 and even cables at z = 0.8 m, each rotated by +-100 deg from its
# exit point's azimuth (crossed cables, for rotational stiffness).
# Sanity check (numpy, at the home pose, identity orientation): the 6x6 wrench matrix is well
# conditioned (cond ~ 2.8) and the unique tensions balancing gravity are all positive
# (about 224, 210, 224, 210, 224, 210 N); also positive at (1,0,2), (0,1,2), (-1,0,2.5).
# Units: metres, kilograms, seconds, newtons. World frame: z up (REP 103).
robot:
  name: hex6                        # identifier (string)
  source: cdpr_monitor project design (symmetric 6-cable suspended frame, not a real robot)  # citation string
  gravity: [0.0, 0.0, -9.81]        # gravity acceleration, m/s^2, world frame
  platform_mass: 60.0               # platform mass, kg
  centre_of_mass: [0.0, 0.0, 0.3]   # centre of mass, m, platform frame
  reference_points: [1, 2, 3, 4]    # one-based cable numbers whose attachment points parametrise the pose (non-coplanar)
  tension_limits: [10.0, 3000.0]    # [min, max] cable tension, N (informative)
  home_position: [0.0, 0.0, 2.0]    # home position of the platform frame origin, m, world frame (orientation identity)
  cables:                           # cable i (one-based) is the i-th entry
    - exit_point: [4.8296, -1.2941, 5.0]     # cable 1: exit point, m, world frame
      attachment_point: [0.0436, 0.4981, 0.0]  # cable 1: attachment point, m, platform frame
    - exit_point: [4.8296, 1.2941, 5.0]      # cable 2: exit point, m, world frame
      attachment_point: [0.0436, -0.4981, 0.8] # cable 2: attachment point, m, platform frame
    - exit_point: [-1.2941, 4.8296, 5.0]     # cable 3: exit point, m, world frame
      attachment_point: [-0.4532, -0.2113, 0.0] # cable 3: attachment point, m, platform frame
    - exit_point: [-3.5355, 3.5355, 5.0]     # cable 4: exit point, m, world frame
      attachment_point: [0.4096, 0.2868, 0.8]  # cable 4: attachment point, m, platform frame
    - exit_point: [-3.5355, -3.5355, 5.0]    # cable 5: exit point, m, world frame
      attachment_point: [0.4096, -0.2868, 0.0] # cable 5: attachment point, m, platform frame
    - exit_point: [-1.2941, -4.8296, 5.0]    # cable 6: exit point, m, world frame
      attachment_point: [-0.4532, 0.2113, 0.8] # cable 6: attachment point, m, platform frame
