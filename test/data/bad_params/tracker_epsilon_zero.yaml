# expect: tracker | tracker.epsilon | positive
tracker:
  epsilon: 0.0
