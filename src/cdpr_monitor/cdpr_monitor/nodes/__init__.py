"""ROS 2 nodes of cdpr_monitor: ``winch_sim``, ``certifier``, ``recorder`` and ``bringup``.

The ROS-free library (``cdpr_monitor.runner``, ``tracker``, ...) does the work; these modules
wire it to topics.  :mod:`.common` holds the message conversions and QoS profiles they share.
"""
