# Withdrawal of verdicts and configuration changes the certifier already published: the segment
# that followed them does not continue their data (its start is not the previous segment's model
# end to within what rounding and the measurement bounds explain), so one of the two segments is
# wrong and the verdict given on the earlier one no longer stands (docs/nodes.md, "Stream rules").
# A subscriber treats the withdrawn CableStates as not certified (as if their status were GAP) and
# the withdrawn ConfigurationChanges as never certified. Published once, RELIABLE +
# TRANSIENT_LOCAL (late subscribers get the last change_history withdrawals).

# stamp = t_start (simulated time); frame_id = "world".
std_msgs/Header header

# Sequence numbers of the withdrawn CableStates (their verdicts, pose boxes, tension and margin
# bounds and statuses no longer hold), increasing.
uint64[] sequences
# Time range covered by the withdrawn CableStates (s, simulated time).
float64 t_start
float64 t_end
# Status the withdrawn CableStates had (CableState status constants, one per sequence).
uint8[] statuses
# The configuration changes published with those CableStates, as they were published, withdrawn
# with them (their `certified` flags no longer hold; empty if none).
ConfigurationChange[] changes
# Sequence number of the segment that revealed the inconsistency (it got status GAP itself).
uint64 revealed_by
# Human-readable reason: the continuity fault (cable, values, difference, allowance).
string reason
