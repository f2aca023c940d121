# Scaling benchmark case (ring12, 12 cables, 12 cables) on the paper's circle; used by scripts/bench.sh.
# File paths are relative to the folder of this file.
case:
  name: bench_ring12                   # case identifier (string)
  robot: robot_12cable.yaml                        # robot file
  controller: controller.yaml      # controller file (the paper's gains)
  trajectory: case_ring12_trajectory.yaml  # trajectory and initial-state file
  tracker: tracker.yaml            # tracker settings file
