# expect: trajectory | initial_state.extra_length.12 | cable 12 does not exist
trajectory:
  kind: circle
  centre: [0.0, 0.0, 2.0]
  radius: 1.0
  duration: 20.0
initial_state:
  configuration: [3, 4, 5, 6, 7, 8]
  extra_length: {1: 0.05, 12: 0.05}
