# expect: controller | controller.outer_period | not an integer multiple
controller:
  gain: 35.0
  actuator_time_constant: 0.005
  outer_period: 0.0105
  inner_period: 0.001
