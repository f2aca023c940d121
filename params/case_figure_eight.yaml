# CoGiRo on the CSV figure of eight of trajectory_figure_eight.yaml (docs/trajectories.md).
# File paths are relative to the folder of this file.
case:
  name: cogiro_figure_eight            # case identifier (string)
  robot: cogiro.yaml                   # robot file
  controller: controller.yaml          # controller file (the paper's gains)
  trajectory: trajectory_figure_eight.yaml  # trajectory and initial-state file
  tracker: tracker.yaml                # tracker settings file
