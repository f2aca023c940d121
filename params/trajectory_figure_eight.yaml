# CoGiRo on a figure of eight given as a CSV table of timed poses (trajectory_figure_eight.csv,
# 161 rows at 20 Hz, columns t,x,y,z,qx,qy,qz,qw; docs/trajectories.md).  The velocities and
# accelerations the table does not give are estimated from its rows (derivatives: estimated).
# Units: metres, seconds, radians. World frame: z up (REP 103).
trajectory:
  kind: csv
  file: trajectory_figure_eight.csv  # relative to this file's folder
  derivatives: estimated          # the default of csv: missing derivatives from the neighbouring rows

# State of the robot at t = 0 (as the paper's case: CC 345678, 5 cm of slack on cables 1 and 2).
initial_state:
  configuration: [3, 4, 5, 6, 7, 8]  # one-based numbers of the cables taut at t = 0
  extra_length:                   # one-based cable number -> length added to its inverse-kinematics length at t = 0, m
    1: 0.05
    2: 0.05
  actuator_velocity: 0.0          # actuator velocities at t = 0, m/s
