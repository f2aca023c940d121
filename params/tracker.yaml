# Settings of the certified configuration tracker (the paper's section II-F algorithm).
# Units: seconds.
tracker:
  epsilon: 1.0e-9                 # smallest time step of the adaptive halving, s (> 0; write floats with a dot)
  max_subdivision_depth: 40       # maximal number of halvings of a time step (integer >= 1)
  krawczyk_inflation: 2.0         # inflation factor applied around a point solution before the Krawczyk test (dimensionless, >= 1)
  batch_segments: 1               # number of time segments processed per batch (integer >= 1)
  successor_probe: 0.0            # t_alpha, offset after an event enclosure's upper bound where successor feasibility is tested, s (>= 0; 0 => at the upper bound)
  acquisition_limit: 2000         # most configurations certified by one re-acquisition (integer >= 1); beyond, only those of the cables nearest to taut
