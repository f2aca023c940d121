# Two-loop cable-length controller of the paper (section II-A): the outer loop computes, every
# outer_period, the desired actuator velocities Vc = K (rho_c - rho_m) (rho_c: inverse-kinematics
# lengths of the desired pose at the next outer sampling time); the inner loop applies them every
# inner_period to first-order actuators V = Vc + (V0 - Vc) exp(-t / t_a).
# The paper does not give these gains; the values below are the calibration point of
# docs/data/cogiro.md (they put the first configuration change near the paper's 0.0936 s).
# Units: seconds.
controller:
  gain: 35.0                      # K, proportional gain of the outer loop, 1/s
  actuator_time_constant: 0.005   # t_a, first-order actuator time constant, s
  outer_period: 0.010             # dt_h, outer (top-level) loop sampling period, s; integer multiple of inner_period
  inner_period: 0.001             # dt_i, inner loop sampling period, s; < outer_period
