# CASPR's own trajectory traj_y_up_slow of its IPAnema_2 model (params/caspr/models/IPAnema_2/IPAnema_2_trajectories.xml):
# a quintic_spline_trajectory from (0, 0.5, 2) to (0, 2, 2) m in 5 s, orientation identity, read by
# cdpr_monitor.caspr.load_caspr_trajectory (docs/caspr.md) through the trajectory kind 'caspr'
# (cdpr_monitor.trajectory).
# Units: metres, seconds, radians. World frame: z up (REP 103).
trajectory:
  kind: caspr                                              # CASPR trajectory XML
  file: caspr/models/IPAnema_2/IPAnema_2_trajectories.xml  # relative to this file's folder
  trajectory_id: traj_y_up_slow                          # the trajectory's id in that file

# Assumed: at rest at the trajectory's first pose, every cable at its inverse-kinematics length there:
# the rest configuration 123568, certified NEAR_TAUT at t = 0 (cables 4 and 7 within 1e-8 m of taut;
# 123456 is near-taut there too: the rest is ambiguous, see docs/caspr.md).
initial_state:
  configuration: [1, 2, 3, 5, 6, 8]  # one-based numbers of the cables taut at t = 0
  actuator_velocity: 0.0             # m/s
