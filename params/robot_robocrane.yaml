# NIST RoboCrane: a 6-cable suspended CDPR of octahedral layout (an inverted Stewart platform):
# three winch exit points at the corners of a triangle, each paying out two cables, and a
# planar triangular platform whose three corners each take two cables.
#
# Source of the numbers: the NIST_RoboCrane model of the CASPR model library (CASPR: Cable-robot
# Analysis and Simulation Platform for Research, model
# SCDM/spatial_manipulators/NIST_ROBOCRANE, files NIST_RoboCrane_cables.xml and
# NIST_RoboCrane_bodies.xml: exit and attachment points, mass 1 kg, centre of mass at the
# platform origin, initial pose (0, 0, 1.5) with identity orientation), which cites
# J. S. Albus, R. V. Bostelman and N. Dagalakis, "The NIST RoboCrane", Journal of Robotic
# Systems 10(5), 1993, pp. 709-724. The CASPR mass (1 kg) is that model's placeholder, kept.
#
# The platform is planar (all attachment points at z = 0) and its cables share attachment
# points pairwise (cables 1+3, 2+5, 4+6; the exit points are shared too: 1+2, 3+4, 5+6), so no
# four attachment points are non-coplanar: reference_points is omitted and the pose is
# parametrised by cables 1, 2, 4 and a virtual point on the platform's normal (the automatic
# choice, see docs/algorithm.md "Reference points").
#
# Units: metres, kilograms, seconds, newtons. World frame: z up (REP 103).
robot:
  name: nist_robocrane              # identifier (string)
  source: >-
    CASPR model library SCDM/spatial_manipulators/NIST_ROBOCRANE (NIST_RoboCrane_cables.xml,
    NIST_RoboCrane_bodies.xml), after Albus, Bostelman and Dagalakis, "The NIST RoboCrane",
    J. Robotic Systems 10(5), 1993
  gravity: [0.0, 0.0, -9.81]        # gravity acceleration, m/s^2, world frame
  platform_mass: 1.0                # platform mass, kg (the CASPR model's value)
  centre_of_mass: [0.0, 0.0, 0.0]   # centre of mass, m, platform frame
  tension_limits: [0.0, 5000.0]     # [min, max] cable tension, N (informative; CASPR force_max 1000-5000 N)
  home_position: [0.0, 0.0, 1.5]    # home position of the platform frame origin, m, world frame (orientation identity)
  cables:                           # cable i (one-based) is the i-th entry
    - exit_point: [-3.0, -1.7321, 3.0]     # cable 1: exit point, m, world frame
      attachment_point: [0.0, -0.8660, 0.0]  # cable 1: attachment point, m, platform frame
    - exit_point: [-3.0, -1.7321, 3.0]     # cable 2
      attachment_point: [-0.75, 0.4330, 0.0]
    - exit_point: [3.0, -1.7321, 3.0]      # cable 3
      attachment_point: [0.0, -0.8660, 0.0]
    - exit_point: [3.0, -1.7321, 3.0]      # cable 4
      attachment_point: [0.75, 0.4330, 0.0]
    - exit_point: [0.0, 3.4642, 3.0]       # cable 5
      attachment_point: [-0.75, 0.4330, 0.0]
    - exit_point: [0.0, 3.4642, 3.0]       # cable 6
      attachment_point: [0.75, 0.4330, 0.0]
