# A change of the taut-cable configuration, with a certified enclosure of its time.

# Cause values
# A slack cable became taut (its slack margin reached zero).
uint8 CABLE_BECAME_TAUT=0
# The tension of a taut cable reached zero (it becomes slack).
uint8 TENSION_REACHED_ZERO=1
# Cause not determined.
uint8 UNKNOWN=2
# A tension reached zero (or a cable became taut) and every candidate successor is certified
# unfeasible near the pose (e.g. the set without that cable has that cable's margin negative):
# no quasi-static configuration continues the motion, the platform must jump; certified like
# the other causes (t_lower / t_upper enclose the change), configuration_after is empty.
uint8 QUASI_STATIC_END=3
# The certifier had no configuration (start, lost track, data gap) and certified one at
# t_lower = t_upper; configuration_before is empty; certified is true iff every candidate was
# tried and every other one certified unfeasible (reason says otherwise).
uint8 REACQUIRED=4

# stamp = t_lower (simulated time); frame_id = "world".
std_msgs/Header header

# Certified enclosure [t_lower, t_upper] of the event time (s, simulated time).
float64 t_lower
float64 t_upper

# Configuration labels before / after the change (taut cable numbers concatenated, e.g. "345678").
string configuration_before
string configuration_after
# Taut cables before / after the change (1-based cable numbers, increasing).
uint8[] taut_before
uint8[] taut_after

# One of the cause constants above.
uint8 cause
# The cable that changed state (1-based), 0 if unknown.
uint8 cable
# True if the event time enclosure and the change are certified, including the successor
# configuration_after: the only candidate certified feasible just after the change, every other
# candidate certified unfeasible (otherwise reason says "successor ambiguous" and names them).
bool certified
# Human-readable explanation (why not certified, or details of the event).
string reason
