# expect: controller | controller.gian | unknown key
controller:
  gian: 35.0
  actuator_time_constant: 0.005
  outer_period: 0.010
  inner_period: 0.001
