# expect: tracker | tracker.epsilon | write floats with a dot
tracker:
  epsilon: 1e-10
