# A change of the taut-cable configuration, with a certified enclosure of its time.
# Published on configuration_change: RELIABLE, KEEP_LAST(change_history = 100), TRANSIENT_LOCAL
# (a late subscriber needs durability transient_local and a depth >= the changes it wants).
# Every cable that changed state is in cables_taut / cables_slack; cause and cable name the
# event that triggered the change (one cable), not all its consequences.

# Cause values (the triggering event)
# The slack margin of slack cable `cable` reached zero: it became taut. The successor may leave
# another cable slack at the same time (345678 -> 235678: cable 2 became taut, cable 4 became
# slack; cables_taut = [2], cables_slack = [4]).
uint8 CABLE_BECAME_TAUT=0
# The tension of taut cable `cable` reached zero: it became slack (cables_slack = [cable]).
uint8 TENSION_REACHED_ZERO=1
# Several cables changed within the event bracket (simultaneous changes, cable = 0, the reason
# names them); configuration_after is empty and the change is not certified.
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
# The cable of the triggering event (1-based; the cause says what happened to it), 0 if unknown.
uint8 cable
# True if the event time enclosure and the change are certified, including the successor
# configuration_after: the only candidate certified feasible just after the change, every other
# candidate certified unfeasible (otherwise reason says "successor ambiguous" and names them).
bool certified
# Human-readable explanation (why not certified, or details of the event).
string reason

# Cables that became taut at this change (1-based, increasing): taut_after minus taut_before.
# Cables that became slack (1-based, increasing): taut_before minus taut_after. When
# configuration_after is empty (QUASI_STATIC_END, a successor not established) only the cause's
# cable is known: in cables_slack if it was taut, in cables_taut if it was slack. Both empty for
# REACQUIRED (nothing known before) and UNKNOWN (simultaneous changes).
uint8[] cables_taut
uint8[] cables_slack
