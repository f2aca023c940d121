# expect: trajectory | trajectory.radius | finite
trajectory:
  kind: circle
  centre: [0.0, 0.0, 2.0]
  radius: .nan
  duration: 20.0
initial_state:
  configuration: [3, 4, 5, 6, 7, 8]
