# Scaling benchmark case (hex6, 6 cables, 6 cables) on the paper's circle; used by scripts/bench.sh.
# File paths are relative to the folder of this file.
case:
  name: bench_hex6                   # case identifier (string)
  robot: robot_6cable.yaml                        # robot file
  controller: controller.yaml      # controller file (the paper's gains)
  trajectory: case_hex6_trajectory.yaml  # trajectory and initial-state file
  tracker: tracker.yaml            # tracker settings file
