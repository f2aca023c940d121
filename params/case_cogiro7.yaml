# Scaling benchmark case (cogiro7: CoGiRo without its cable 2, 7 cables) on the paper's circle; used by scripts/bench.sh.
# File paths are relative to the folder of this file.
case:
  name: bench_cogiro7                   # case identifier (string)
  robot: robot_7cable.yaml                        # robot file
  controller: controller.yaml      # controller file (the paper's gains)
  trajectory: case_cogiro7_trajectory.yaml  # trajectory and initial-state file
  tracker: tracker.yaml            # tracker settings file
