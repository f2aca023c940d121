# The paper's circle (paper_case.yaml) with the paper's 5 cm of slack on cables 1 and 2 held by the
# controller (controller_slack.yaml: slack_offsets) instead of given at t = 0 only
# (docs/slack_planning.md: 345678 then holds, certified, for 7.596 s instead of 0.093 s).
# File paths are relative to the folder of this file.
case:
  name: paper_cogiro_circle_slack      # case identifier (string)
  robot: cogiro.yaml                   # robot file
  controller: controller_slack.yaml    # controller file: cables 1 and 2 at IK + 5 cm
  trajectory: trajectory_circle.yaml   # trajectory and initial-state file (345678, 5 cm on cables 1 and 2 at t = 0)
  tracker: tracker.yaml                # tracker settings file
