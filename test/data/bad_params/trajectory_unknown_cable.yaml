# expect: trajectory | initial_state.configuration[5] | cable 9 does not exist
trajectory:
  kind: circle
  centre: [0.0, 0.0, 2.0]
  radius: 1.0
  duration: 20.0
initial_state:
  configuration: [3, 4, 5, 6, 7, 9]
