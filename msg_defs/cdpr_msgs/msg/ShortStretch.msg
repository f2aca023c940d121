# A stretch of a checked plan (CheckTrajectory result) in a configuration of fewer than 6 taut
# cables: it starts at a time in [start_lower, start_upper] and ends in [end_lower, end_upper]
# (s, plan time: the enclosures of the changes that bound it, the plan's end when it lasts to
# there).

# Label of the configuration (taut cable numbers concatenated, e.g. "34678").
string configuration
# Taut cables (1-based, increasing).
uint8[] taut_cables
float64 start_lower
float64 start_upper
float64 end_lower
float64 end_upper
# True if both bounding changes are certified and every segment in between is certified;
# otherwise the stretch is what the tracker followed, not a proof.
bool certified
