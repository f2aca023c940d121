# ROS 2 parameters of recorder (use: --ros-args --params-file params/nodes/recorder.yaml).
/**/recorder:                # recorder in any namespace
  ros__parameters:
    topics: [winch_state, joint_states, cable_state, configuration_change, slack_alarm,
             platform_pose, cable_markers, /diagnostics, /clock, velocity_controller/commands,
             withdrawal, planned_trajectory, plan_status, forecast]
    output: ""                 # bag folder; "" = bags/rosbag2_<date-time>
    compression: zstd          # zstd, lz4 or none (per chunk)
    chunk_size: 1048576        # bytes per chunk (uncompressed); kill -9 loses at most the open chunk
    flush_period: 1.0          # s: the open chunk is written at least this often (kill -9 loses at most this much)
    max_bag_size: 0            # bytes per .mcap file before a split (0 = never)
    max_bag_duration: 0.0      # s per .mcap file before a split (0 = never)
    poll_period: 0.01          # s: messages are taken in batches this often (0 = a callback per message)
    discovery_period: 0.5      # s: look-up period for configured topics of unknown type
