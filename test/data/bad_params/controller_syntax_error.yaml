# expect: controller | line 5 | YAML syntax error
controller:
  gain: 35.0
  actuator_time_constant: [0.005
  outer_period: 0.010
  inner_period: 0.001
