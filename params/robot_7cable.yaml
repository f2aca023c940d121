# cogiro7: CoGiRo without its cable 2, a 7-cable robot for the scaling benchmarks (not a real robot
# configuration). Cables renumbered 1..7: cable i here is CoGiRo's cable 1, 3, 4, 5, 6, 7, 8.
# Why cable 2: without cable 8 (or 5, 6, 7) no 6 cables hold the platform with positive tensions
# at the circle's start (1, 0, 2); without cable 2 the paper's initial state fits (CoGiRo's
# 345678 is 234567 here) and 6-cable equilibria exist at the home pose (0, 0, 2) as well.
# Checked: Tracker.acquire at the home pose (lengths = inverse kinematics, cable 6 + 5 cm)
# certifies 123457 as the unique feasible configuration (test/test_benchmarks.py).
# CoGiRo is the 8-cable suspended CDPR of LIRMM and Tecnalia, the example robot of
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
  name: cogiro7                     # identifier (string)
  source: >-
    CASPR model library SCDM/spatial_manipulators/CoGiRo, following Gouttefarde et al.,
    "Geometry selection of a redundantly actuated cable-suspended parallel robot",
    IEEE Trans. on Robotics 31(2), 2015
  gravity: [0.0, 0.0, -9.81]        # gravity acceleration, m/s^2, world frame
  platform_mass: 91.058             # platform mass, kg
  centre_of_mass: [-0.034, -0.013, 0.264]  # centre of mass, m, platform frame
  reference_points: [1, 2, 3, 4]    # one-based cable numbers whose attachment points b_i
                                    # parametrise the pose (must be non-coplanar): here CoGiRo b_1, b_3, b_4, b_5
  tension_limits: [100.0, 5000.0]   # [min, max] cable tension, N (informative: the paper only uses tension > 0)
  home_position: [0.0, 0.0, 2.0]    # home position of the platform frame origin, m, world frame (orientation identity)
  cables:                           # cable i (one-based) is the i-th entry
    - exit_point: [-7.1775, -5.4361, 5.3911]     # cable 1 (CoGiRo 1): A_1, m, world frame
      attachment_point: [0.5032, -0.4928, 0.0000]  # cable 1: b_1, m, platform frame
    - exit_point: [-7.3911, 5.1940, 5.3976]      # cable 2 (CoGiRo 3): A_3, m, world frame
      attachment_point: [-0.5032, -0.2700, 0.0000] # cable 2: b_3, m, platform frame
    - exit_point: [-7.1026, 5.4753, 5.4094]      # cable 3 (CoGiRo 4): A_4, m, world frame
      attachment_point: [0.4960, 0.3561, 0.9996]   # cable 3: b_4, m, platform frame
    - exit_point: [7.2398, 5.3759, 5.4093]       # cable 4 (CoGiRo 5): A_5, m, world frame
      attachment_point: [-0.5032, 0.4928, 0.0000]  # cable 4: b_5, m, platform frame
    - exit_point: [7.5208, 5.0851, 5.4200]       # cable 5 (CoGiRo 6): A_6, m, world frame
      attachment_point: [0.4998, -0.3404, 0.9991]  # cable 5: b_6, m, platform frame
    - exit_point: [7.4461, -5.2539, 5.3874]      # cable 6 (CoGiRo 7): A_7, m, world frame
      attachment_point: [0.5021, 0.2750, -0.0007]  # cable 6: b_7, m, platform frame
    - exit_point: [7.1608, -5.5342, 5.3973]      # cable 7 (CoGiRo 8): A_8, m, world frame
      attachment_point: [-0.5045, -0.3463, 0.9976] # cable 7: b_8, m, platform frame
