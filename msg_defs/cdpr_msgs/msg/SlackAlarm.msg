# Alarm raised by the monitor about slack cables, lost control or uncertain verdicts.

# Kind values
# A cable that should be taut is (certified) slack.
uint8 UNEXPECTED_SLACK=0
# Fewer than 6 cables are taut: the platform pose is no longer fully controlled.
uint8 CONTROL_LOST=1
# The certifier could not certify a verdict (status UNCERTAIN / FAILED).
uint8 VERDICT_UNCERTAIN=2
# Input data missing, late, out of order or invalid.
uint8 DATA_FAULT=3
# No quasi-static configuration continues the motion (ConfigurationChange QUASI_STATIC_END):
# the platform leaves the quasi-static regime (severity ERROR).
uint8 QUASI_STATIC_LOST=4

# Severity values (mirror diagnostic_msgs/DiagnosticStatus levels OK/WARN/ERROR)
uint8 INFO=0
uint8 WARN=1
uint8 ERROR=2

# stamp = t (simulated time); frame_id = "world".
std_msgs/Header header

# Time the alarm refers to (s, simulated time).
float64 t
# Cables concerned (1-based cable numbers, increasing); empty if not cable specific.
uint8[] cables
# One of the kind constants above.
uint8 kind
# One of the severity constants above.
uint8 severity
# Human-readable message.
string message
