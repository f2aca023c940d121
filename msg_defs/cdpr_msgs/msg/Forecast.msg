# The forecast of a plan that winch_sim accepted (`plan_status` "accepted"), computed by
# trajectory_checker from the state at the plan's start before the plan runs
# (cdpr_monitor.forecast.check_trajectory), or the withdrawal of an earlier one.
# Published on `forecast`: RELIABLE, KEEP_LAST(forecast_history = 100), TRANSIENT_LOCAL (a late
# subscriber, e.g. a restarted certifier, gets the last forecasts and withdrawals, in order).
# Times are simulated time (s, winch_sim's /clock); cables are 1-based. docs/forecast.md,
# "In the live suite".

# Kind values
# The forecast of plan `plan`: changes, verdict.
uint8 FORECAST=0
# The forecast of plan `plan` is withdrawn from `withdrawn_from` on (s): a later plan replaces it
# there (or it was superseded before it started: withdrawn_from = its start); its changes with
# t_lower >= withdrawn_from no longer hold. Only the header, plan, plan_start, withdrawn_from and
# reason are set.
uint8 WITHDRAWN=1
# Plan `plan` could not be forecast (reason says why, e.g. no certified state heard at its
# start): nothing is forecast for it.
uint8 NOT_FORECAST=2

# stamp = plan_start (simulated time); frame_id = "world".
std_msgs/Header header
# One of the kind constants above.
uint8 kind
# winch_sim's number of the plan (the `plan` key of its plan_status reply: 1, 2, ...).
uint32 plan
# Simulated time of the plan's start and of its last pose (s).
float64 plan_start
float64 plan_end
# WITHDRAWN: the forecast changes from this time on are withdrawn (s); 0 for the other kinds.
float64 withdrawn_from
# What the forecast started from (e.g. "winch_sim's initial state (the case's trajectory start
# pose and initial_state)", or "the certified state at the end of segment 999").
string start
# Simulated time up to which the plan was forecast (s).
float64 checked_until
# The forecast's overall verdict: a CheckTrajectory.Result outcome value (CERTIFIED = 0,
# NOT_CERTIFIED = 1, QUASI_STATIC_END = 2, CANCELLED = 3) and its name; why not certified.
uint8 outcome
string outcome_name
string reason
# Configuration certified at the plan's start (empty: not certified there) and at its end.
string initial_configuration
string final_configuration
# Every forecast configuration change (certified enclosures in simulated time, widened by
# enclosure_widening below; cables_taut / cables_slack the cables that become taut / slack;
# certified false where not, with its reason).
# The same changes the certifier will publish on configuration_change as the plan runs, if the
# robot follows the model; published here only (not on configuration_change: they are forecasts,
# not live certificates).
cdpr_msgs/ConfigurationChange[] changes
# FORECAST of a plan that starts after the run's start (plan_start > 0): each change's enclosure
# is the forecast's certified one widened by this on each side, rounded outward (s;
# trajectory_checker's live_enclosure_width): it still holds the event time, and it holds every
# certified enclosure of the same change that the live certifier publishes on
# configuration_change no wider than this (the two share the event time: docs/forecast.md,
# "From a live state"). 0: not widened (a plan from the run's start: the forecast then computes
# what the certifier computes, the same enclosures).
float64 enclosure_widening
