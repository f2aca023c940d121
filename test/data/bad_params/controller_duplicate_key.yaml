# expect: controller | line 4 | duplicate key
controller:
  gain: 35.0
  gain: 70.0
  actuator_time_constant: 0.005
  outer_period: 0.010
  inner_period: 0.001
