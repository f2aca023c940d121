"""Helpers shared by the test files (imported as ``helpers.<module>``; test/conftest.py puts
test/ on the path): ``waiting`` (conditions, not times), ``soundness`` (the 50-digit oracle
loop), ``sweep_reference``, ``bags``, and, for the ROS half only, ``ros`` (in-process suites,
listeners) and ``procs`` (node processes). The ROS-free modules import neither rclpy nor the
messages."""
