# Test case (test/test_geometry.py): the RoboCrane on a 1.75 m circle (trajectory_wide.yaml):
# configuration changes between cables that share attachment and exit points.
case:
  name: robocrane_wide_circle
  robot: ../../../params/robot_robocrane.yaml
  controller: ../../../params/controller.yaml
  trajectory: trajectory_wide.yaml
  tracker: ../../../params/tracker.yaml
