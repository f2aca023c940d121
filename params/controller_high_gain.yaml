# Two-loop cable-length controller of the paper (section II-A): the outer loop computes, every
# outer_period, the desired actuator velocities Vc = K (rho_c - rho_m) (rho_c: inverse-kinematics
# lengths of the desired pose at the next outer sampling time); the inner loop applies them every
# inner_period to first-order actuators V = Vc + (V0 - Vc) exp(-t / t_a).
# The controller of controller.yaml (the calibration point of docs/data/cogiro.md) with
# the gain raised from 35 to 60 1/s: on the paper's circle the platform then enters 5-cable
# configurations (II-E) 8 times in 20 s, a few microseconds each (case_paper_high_gain.yaml).
# Units: seconds.
controller:
  gain: 60.0                      # K, 1/s: higher than the calibration point (35): 5-cable stretches appear on the circle
  actuator_time_constant: 0.005   # t_a, first-order actuator time constant, s
  outer_period: 0.010             # dt_h, outer (top-level) loop sampling period, s; integer multiple of inner_period
  inner_period: 0.001             # dt_i, inner loop sampling period, s; < outer_period
