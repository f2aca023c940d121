# Alarm raised by the monitor about slack cables, lost control, verdicts and the input stream.
# Published on slack_alarm: RELIABLE, KEEP_LAST(alarm_history = 1000), TRANSIENT_LOCAL (a
# subscriber asking for TRANSIENT_LOCAL also gets the alarms published before it matched, e.g.
# the first ones of a restarted certifier; docs/nodes.md, "Topics").

# Kind values (every case in which each one is sent)
# A cable left the taut set at a configuration change (one alarm per cable, cables = [that
# cable]; the change's ConfigurationChange.cables_slack): WARN, ERROR when fewer than 6 cables
# stay taut or no quasi-static configuration follows (QUASI_STATIC_END whose cause cable was
# taut). t_lower / t_upper = the change's event-time enclosure, certified = the change's
# certified (false: the change was found but not proven, e.g. an ambiguous successor).
uint8 CABLE_BECAME_SLACK=0
# Former name of CABLE_BECAME_SLACK (same value), kept for existing subscribers.
uint8 UNEXPECTED_SLACK=0
# Fewer than 6 cables are taut at the end of a segment whose predecessor had 6 or more, or none
# (a start or acquisition in fewer than 6): the pose is not fully controlled (ERROR; cables =
# the taut ones; t = the segment end).
uint8 CONTROL_LOST=1
# The status of the CableStates changed (raised on the change, not repeated per segment):
# to UNCERTAIN (WARN); to OVERCONSTRAINED, FAILED or UNFEASIBLE (ERROR; message "configuration
# lost" when the tracker has no configuration any more, e.g. after a data gap or simultaneous
# changes); INFO when the segments are FEASIBLE again after another status ("certified
# again") and INFO when they become NEAR_TAUT (at rest: pose and tensions certified, some slack
# cables within near_taut_tolerance of taut). Not sent for GAP (DATA_FAULT says why).
uint8 VERDICT_UNCERTAIN=2
# The input stream: a bad, implausible, discontinuous, missing, duplicated or reordered segment,
# segments dropped from a full queue, an internal error on a segment, more than one publisher on
# winch_state (ERROR); a publisher restart (sequence 0 again) or a stream that starts after
# segment 0 ("stream starts at segment k", WARN); no winch_state for stall_timeout (WARN) and
# its resumption (INFO).
uint8 DATA_FAULT=3
# No quasi-static configuration continues the motion (ConfigurationChange QUASI_STATIC_END):
# the platform leaves the quasi-static regime (ERROR; cables = the taut ones before; t_lower /
# t_upper and certified as for CABLE_BECAME_SLACK).
uint8 QUASI_STATIC_LOST=4
# A cable joined the taut set at a configuration change (INFO, one per cable of the change's
# ConfigurationChange.cables_taut; t_lower / t_upper and certified as for CABLE_BECAME_SLACK).
uint8 CABLE_BECAME_TAUT=5
# A forecast (cdpr_msgs/Forecast on `forecast`, computed by trajectory_checker when winch_sim
# accepts a plan) says that a cable will leave the taut set: one alarm per cable of each forecast
# change's cables_slack, published by the certifier when the forecast arrives, ahead of the
# change. WARN, ERROR when fewer than 6 cables stay taut or no quasi-static configuration
# follows; t_lower / t_upper = the forecast change's certified enclosure (s, simulated time),
# t = t_lower; certified = the forecast change's flag (false, or a forecast whose verdict is not
# CERTIFIED: the message says so); lead_time = t_lower minus the certifier's simulated time when
# it published. INFO (cables = those of the alarms withdrawn, lead_time 0): a forecast withdrawn
# (its plan replaced or superseded): its FORECAST alarms from the message's time on no longer
# hold; INFO (cables empty) when a plan could not be forecast (the message says why). Changes
# whose enclosure is wholly past when the forecast arrives get none (the live alarms have said
# it); one whose enclosure has begun is published with lead_time < 0. The forecast changes are
# on `forecast` only, never on configuration_change.
uint8 FORECAST=6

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

# Enclosure [t_lower, t_upper] (s, simulated time) of the time the alarm refers to: for
# CABLE_BECAME_SLACK, CABLE_BECAME_TAUT and QUASI_STATIC_LOST the event-time enclosure of the
# configuration change (t = t_lower), for FORECAST the forecast change's; for the other kinds
# t_lower = t_upper = t.
float64 t_lower
float64 t_upper
# CABLE_BECAME_SLACK, CABLE_BECAME_TAUT, QUASI_STATIC_LOST: the change's certified flag (the
# enclosure and the change of this cable are proven); FORECAST: the forecast change's; false for
# the other kinds.
bool certified
# FORECAST: t_lower minus the certifier's simulated time (the end of the last segment it
# processed; the forecast's plan start before any) when it published the alarm, s: how long
# before the forecast change's enclosure begins the warning was given (negative: late); 0 for
# the other kinds.
float64 lead_time
