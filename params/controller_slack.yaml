# Two-loop cable-length controller of the paper (section II-A), as in controller.yaml, with imposed
# slack (the paper's open question, docs/slack_planning.md): cables 1 and 2 are commanded at their
# inverse-kinematics length plus 5 cm in every outer-loop update, not only given 5 cm at t = 0.
# Units: seconds, metres.
controller:
  gain: 35.0                      # K, proportional gain of the outer loop, 1/s
  actuator_time_constant: 0.005   # t_a, first-order actuator time constant, s
  outer_period: 0.010             # dt_h, outer (top-level) loop sampling period, s; integer multiple of inner_period
  inner_period: 0.001             # dt_i, inner loop sampling period, s; < outer_period
  slack_offsets:                  # optional: one-based cable number -> offset added to its inverse-kinematics length, m (>= 0)
    1: 0.05                       # cable 1: commanded 5 cm slack all along
    2: 0.05                       # cable 2: commanded 5 cm slack all along
