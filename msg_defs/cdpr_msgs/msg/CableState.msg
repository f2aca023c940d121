# Certified verdict on which cables are taut over one time interval [t_start, t_end]
# covered by the WinchState with the same sequence number.

# Status values
# All cables' states certified: the listed cables are taut with positive tension,
# the others slack, and the pose box is certified.
uint8 FEASIBLE=0
# The verdict could not be certified (enclosures too wide); fields are best effort.
uint8 UNCERTAIN=1
# More cables are taut than the static model can resolve (tensions not unique).
uint8 OVERCONSTRAINED=2
# The certifier failed (numerical failure, time-out, internal error); see reason.
uint8 FAILED=3
# Certified that no taut-cable configuration is consistent with the data.
uint8 UNFEASIBLE=4
# No verdict because input data were missing or bad (dropped / out-of-order segments).
uint8 GAP=5
# Platform at rest (or a cable about to become taut or slack): the pose box of the listed
# configuration is certified (its pose is unique in the box for every time of the interval),
# its tensions are certified positive, and every slack cable is either certified slack
# (margin > 0) or listed in near_taut_cables: its margin rho_i - |A_i B_i| at that pose has
# an undecided sign and is certified >= -near_taut_tolerance (m), within the slack-margin
# bounds (inside [-near_taut_tolerance, near_taut_tolerance] on each certified step). A negative
# margin would mean that cable is taut too (stretched by at most the tolerance at this pose):
# the configuration is certified only up to that cable. Not certified FEASIBLE time: a later
# configuration change is certified only if its bracket covers the near-taut stretch.
uint8 NEAR_TAUT=6

# stamp = t_start (simulated time); frame_id = "world".
std_msgs/Header header

# Sequence number of the WinchState this verdict certifies (unitless).
uint64 sequence
# Start of the certified time interval (s, simulated time).
float64 t_start
# End of the certified time interval (s, simulated time).
float64 t_end
# Time interval (s, simulated time) on which pose, position_half_width,
# attachment_box_half_width, the tension and the slack-margin bounds hold: the whole
# [t_start, t_end] unless the configuration changed inside the segment, then the
# certified part after the last change (from the upper end of its event bracket).
# Rounded inward (each end at most one ulp inside the exact time). Both 0 when the
# message carries no certified bounds.
float64 bounds_t_start
float64 bounds_t_end

# One of the status constants above.
uint8 status
# Human-readable explanation of the status (empty if FEASIBLE).
string reason

# Taut cables, 1-based cable numbers in increasing order.
uint8[] taut_cables
# Label of the configuration: the taut cable numbers concatenated, e.g. "345678".
string configuration

# Mid pose of the certified box (world frame): position of the platform frame origin (m)
# and orientation of the platform frame in the world frame (unit quaternion).
geometry_msgs/Pose pose
# Half-widths of the certified box of the platform frame origin position (m, world frame axes).
geometry_msgs/Vector3 position_half_width
# Half-widths of the certified box of the 12 unknowns, the world coordinates of the
# attachment points B1..B4 (m, world frame), ordered B1x, B1y, B1z, B2x, ..., B4z.
float64[12] attachment_box_half_width

# Lower / upper bounds of the cable tensions (N), one entry per cable in cable order;
# 0 for slack cables.
float64[] tension_lower
float64[] tension_upper
# Lower / upper bounds of the slack margin rho_i - |A_i B_i| (m), one entry per cable
# in cable order (about 0 for taut cables, > 0 for slack ones).
float64[] slack_margin_lower
float64[] slack_margin_upper

# Number of time sub-intervals of [t_start, t_end] the certifier used (unitless).
uint32 subdivisions

# Cables within near_taut_tolerance of taut (status NEAR_TAUT only; 1-based, increasing).
uint8[] near_taut_cables
# The tolerance of NEAR_TAUT (m; the tracker's near_taut_tolerance), 0 for other statuses.
float64 near_taut_tolerance
