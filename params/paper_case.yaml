# The paper's test case (section III): CoGiRo on the 1 m circle starting in CC 345678.
# File paths are relative to the folder of this file.
case:
  name: paper_cogiro_circle            # case identifier (string)
  robot: cogiro.yaml                   # robot file
  controller: controller.yaml          # controller file
  trajectory: trajectory_circle.yaml   # trajectory and initial-state file
  tracker: tracker.yaml                # tracker settings file
