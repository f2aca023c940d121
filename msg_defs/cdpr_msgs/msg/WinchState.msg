# State of the winches (cable lengths and actuator velocities) at the start of one
# control segment, plus the velocity command held over that segment.
#
# Actuator model, per cable i, over the segment time s in [0, segment_duration]
# (s = 0 at segment_start), with first-order actuator time constant t_a:
#   V(s)   = Vc + (V0 - Vc) * exp(-s / t_a)
#   rho(s) = rho0 + V0 * s + (Vc - V0) * (s - t_a * (1 - exp(-s / t_a)))
# where rho0 = length[i], V0 = actuator_velocity[i], Vc = commanded_velocity[i].
# (Both follow from dV/ds = (Vc - V) / t_a, V(0) = V0, rho(0) = rho0, d rho/ds = V.)
# All arrays have one entry per cable, in cable order (cable 1 first).

# stamp = segment start time (simulated time, equal to segment_start); frame_id = "world".
std_msgs/Header header

# Sequence number of this segment (unitless, increases by 1 per segment, starts at 0).
uint64 sequence

# Segment start time (s, simulated time; equals header.stamp as float seconds).
float64 segment_start
# Segment duration (s); the model above holds for s in [0, segment_duration].
float64 segment_duration
# Actuator time constant t_a (s) of the first-order velocity response.
float64 actuator_time_constant

# Cable lengths rho_i at segment start (m; length between the winch exit point A_i,
# fixed in the world frame, and the platform attachment point B_i).
float64[] length
# Actuator velocities V0_i = d rho_i / dt at segment start (m/s; positive = paying out).
float64[] actuator_velocity
# Commanded velocities Vc_i (m/s; positive = paying out), constant over the segment.
float64[] commanded_velocity

# Index of the outer (slower) control loop tick this segment belongs to (unitless).
uint32 outer_tick
# True if the outer control loop updated the command at the start of this segment.
bool outer_update

# Measurement bounds: what a real robot's encoders, velocity estimators and drive data sheets
# allow (all zero = the exact model above, as a simulation gives). The true start length of
# cable i lies in length[i] +- length_error[i] (m), its true start velocity in
# actuator_velocity[i] +- velocity_error[i] (m/s), and the true time constant t_a in
# [actuator_time_constant_min, actuator_time_constant_max] (s); commanded_velocity stays exact
# (the controller's own output). Every verdict and event enclosure computed from this segment
# then holds for every length history consistent with these bounds.
# Empty (= 0 for every cable) or one entry per cable, each finite and >= 0.
float64[] length_error
float64[] velocity_error
# Both 0 = t_a is exactly actuator_time_constant; otherwise
# 0 < actuator_time_constant_min <= actuator_time_constant <= actuator_time_constant_max.
float64 actuator_time_constant_min
float64 actuator_time_constant_max

# End of the run: true on the last segment of a run (the publisher sends no segment after it
# until a new run starts again at sequence 0). The certifier then reports "run complete" (no
# stall alarm for the silence that follows) and takes the next sequence 0 as a new run, not as a
# restart. A stream that stops without it is a stall. False on every other segment.
bool last_segment
