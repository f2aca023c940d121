# Test data: params/cogiro.yaml with four VIRTUAL reference points (none is an attachment point),
# so that every affine row l_k is a genuine interval enclosure (test_kinematics, test_geometry).
# CoGiRo: the 8-cable suspended CDPR of LIRMM and Tecnalia, the example robot of
# J.-P. Merlet, "Checking the cable configuration of cable-driven parallel robots on a trajectory" (section III).
#
# Source of the numbers (the paper does not list its geometry): the CoGiRo model of the
# CASPR model library (CASPR: Cable-robot Analysis and Simulation Platform for Research,
# model SCDM/spatial_manipulators/CoGiRo), which follows M. Gouttefarde et al.,
# "Geometry selection of a redundantly actuated cable-suspended parallel robot",
# IEEE Transactions on Robotics 31(2), 2015.
#
# Units: metres, kilograms, seconds, newtons. World frame: z up (REP 103).
# Platform points are given in the platform frame; the platform pose is the pose of that frame.
robot:
  name: cogiro                      # identifier (string)
  source: >-
    CASPR model library SCDM/spatial_manipulators/CoGiRo, following Gouttefarde et al.,
    "Geometry selection of a redundantly actuated cable-suspended parallel robot",
    IEEE Trans. on Robotics 31(2), 2015
  gravity: [0.0, 0.0, -9.81]        # gravity acceleration, m/s^2, world frame
  platform_mass: 91.058             # platform mass, kg
  centre_of_mass: [-0.034, -0.013, 0.264]  # centre of mass, m, platform frame
  reference_points:                 # four virtual points (m, platform frame), a tetrahedron around the platform
    - [0.3, 0.3, 0.1]
    - [-0.3, 0.3, 0.8]
    - [0.3, -0.3, 0.8]
    - [-0.25, -0.3, 0.1]
  tension_limits: [100.0, 5000.0]   # [min, max] cable tension, N (informative: the paper only uses tension > 0)
  home_position: [0.0, 0.0, 2.0]    # home position of the platform frame origin, m, world frame (orientation identity)
  cables:                           # cable i (one-based) is the i-th entry
    - exit_point: [-7.1775, -5.4361, 5.3911]     # cable 1: exit point A_1, m, world frame
      attachment_point: [0.5032, -0.4928, 0.0000]  # cable 1: attachment point b_1, m, platform frame
    - exit_point: [-7.4594, -5.1504, 5.3999]     # cable 2: A_2, m, world frame
      attachment_point: [-0.5097, 0.3508, 0.9976]  # cable 2: b_2, m, platform frame
    - exit_point: [-7.3911, 5.1940, 5.3976]      # cable 3: A_3, m, world frame
      attachment_point: [-0.5032, -0.2700, 0.0000] # cable 3: b_3, m, platform frame
    - exit_point: [-7.1026, 5.4753, 5.4094]      # cable 4: A_4, m, world frame
      attachment_point: [0.4960, 0.3561, 0.9996]   # cable 4: b_4, m, platform frame
    - exit_point: [7.2398, 5.3759, 5.4093]       # cable 5: A_5, m, world frame
      attachment_point: [-0.5032, 0.4928, 0.0000]  # cable 5: b_5, m, platform frame
    - exit_point: [7.5208, 5.0851, 5.4200]       # cable 6: A_6, m, world frame
      attachment_point: [0.4998, -0.3404, 0.9991]  # cable 6: b_6, m, platform frame
    - exit_point: [7.4461, -5.2539, 5.3874]      # cable 7: A_7, m, world frame
      attachment_point: [0.5021, 0.2750, -0.0007]  # cable 7: b_7, m, platform frame
    - exit_point: [7.1608, -5.5342, 5.3973]      # cable 8: A_8, m, world frame
      attachment_point: [-0.5045, -0.3463, 0.9976] # cable 8: b_8, m, platform frame
