# The paper's circle (section III) with a higher controller gain: 5-cable configurations (II-E) appear.
# File paths are relative to the folder of this file.
case:
  name: paper_circle_high_gain       # case identifier (string)
  robot: cogiro.yaml                   # robot file
  controller: controller_high_gain.yaml  # controller file (gain 60 1/s)
  trajectory: trajectory_circle.yaml   # trajectory and initial-state file
  tracker: tracker.yaml                # tracker settings file
