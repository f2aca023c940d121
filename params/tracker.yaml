# Settings of the certified configuration tracker (the paper's section II-F algorithm).
# Units: seconds, metres.
tracker:
  epsilon: 1.0e-9                 # smallest time step of the adaptive halving, s (> 0; write floats with a dot)
  max_subdivision_depth: 40       # maximal number of halvings of one time step (integer >= 1); with 1 ms segments epsilon binds first
  krawczyk_inflation: 2.0         # inflation factor applied around a point solution before the Krawczyk test (dimensionless, >= 1)
  successor_probe: 0.0            # t_alpha, offset after an event enclosure's upper bound where successor feasibility is tested, s (>= 0; 0 => at the upper bound)
  max_certifications: 1000        # work bound: certifications per segment, acquisition included (integer >= 1); when reached the rest of the segment is UNCERTAIN ("work bound reached"); ~50 us each => <= ~50 ms per segment; chosen from the measured distribution (scripts/work_distribution.py: max 992 in 125 000 segments)
  near_taut_tolerance: 1.0e-8     # delta of the NEAR_TAUT verdict, m (>= 0): a slack margin enclosed in [-delta, delta] is certified within delta of taut
  acquisition_limit: 2000         # most configurations certified by one re-acquisition (integer >= 1); beyond, only those of the cables nearest to taut
  acquisition_search: local       # Tracker.acquire: 'local' (from the pose guess; the uniqueness region is stated) or 'wide' (also from the guess rotated about the vertical: finds other branches, reports ambiguity)
  acquisition_yaw_step: 30.0      # angle between the start poses of the wide search, deg (0 < step <= 180)
  acquisition_reach: 0.05         # local search: a configuration certified feasible with its pose box farther than this from the pose guess (any coordinate of the 4 reference points), m (> 0), is another equilibrium branch: reported, not taken
  acquisition_backoff: 16         # most segments between two acquisition attempts while the track stays lost (integer >= 1; the wait doubles after each failed attempt, from 1; 1 = every segment)
  successor_reach: 0.01           # a successor candidate certified feasible counts only if its pose box lies within this distance of the pose at the change (any coordinate of the 4 reference points), m (> 0); one farther away (another equilibrium branch) is named in the change's reason, not counted
