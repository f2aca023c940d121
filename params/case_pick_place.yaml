# CoGiRo on the pick-and-place waypoints of trajectory_pick_place.yaml (docs/trajectories.md).
# File paths are relative to the folder of this file.
case:
  name: cogiro_pick_place              # case identifier (string)
  robot: cogiro.yaml                   # robot file
  controller: controller.yaml          # controller file (the paper's gains)
  trajectory: trajectory_pick_place.yaml  # trajectory and initial-state file
  tracker: tracker.yaml                # tracker settings file
