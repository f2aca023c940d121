# CASPR's own trajectory general_1 of its CoGiRo model (params/caspr/models/CoGiRo/CoGiRo_trajectories.xml):
# a quintic_spline_trajectory through 3 points in joint space q = x y z (m) + XYZ Euler angles (rad), 4 s,
# read by cdpr_monitor.caspr.load_caspr_trajectory (docs/caspr.md) through the trajectory kind 'caspr'
# (cdpr_monitor.trajectory).
# Units: metres, seconds, radians. World frame: z up (REP 103).
trajectory:
  kind: caspr                                        # CASPR trajectory XML
  file: caspr/models/CoGiRo/CoGiRo_trajectories.xml  # relative to this file's folder
  trajectory_id: general_1                         # the trajectory's id in that file

# Assumed: at rest at the trajectory's first pose, every cable at its inverse-kinematics length there.
# Then all 8 cables are at length and the configuration is that of the rest: 124568, which the
# tracker certifies NEAR_TAUT at t = 0 (cables 3 and 7 within 1e-8 m of taut, sign not decided);
# acquisition finds the same one when no configuration is declared (test/test_caspr_tracking.py).
initial_state:
  configuration: [1, 2, 4, 5, 6, 8]  # one-based numbers of the cables taut at t = 0
  actuator_velocity: 0.0             # m/s
