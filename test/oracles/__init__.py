"""Independent reference solvers ("oracles") for the cdpr_monitor test suite.

These modules deliberately import NOTHING from ``cdpr_monitor``: they read the robot
straight from its YAML file, use their own winch formula and their own kinematics with a
different pose parametrisation (platform position ``p`` plus a rotation matrix ``R``
updated through rotation vectors) from the certifier's (world coordinates of B1..B4).

* :mod:`oracles.mp_reference` -- mpmath, 50 significant digits: configuration solves
  (6-cable geometry + statics, n<6-cable combined pose/tension system) and event times.
* :mod:`oracles.quasi_static` -- numpy/scipy floats: quasi-static pose by potential
  energy minimisation and brute-force enumeration of feasible 6-cable (and 5-cable)
  configurations.
"""
