# NIST RoboCrane (6 cables, planar platform, pairwise shared attachment points) on a circle.
# File paths are relative to the folder of this file.
case:
  name: robocrane_circle            # case identifier (string)
  robot: robot_robocrane.yaml       # robot file
  controller: controller.yaml       # controller file (the paper's gains)
  trajectory: case_robocrane_trajectory.yaml  # trajectory and initial-state file
  tracker: tracker.yaml             # tracker settings file
