# Scaling benchmark case (CoGiRo, 8 cables): the paper's case (params/paper_case.yaml) under the
# benchmark name; initial configuration 345678 (cables 1 and 2 slack by 5 cm), which
# Tracker.acquire at t = 0 certifies as the unique feasible one. Used by scripts/bench.sh.
# File paths are relative to the folder of this file.
case:
  name: bench_cogiro                   # case identifier (string)
  robot: cogiro.yaml                   # robot file
  controller: controller.yaml          # controller file
  trajectory: trajectory_circle.yaml   # trajectory and initial-state file (the paper's)
  tracker: tracker.yaml                # tracker settings file
