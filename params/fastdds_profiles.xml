<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS default DataReader resource limits for the cdpr_monitor nodes.
  Fast DDS keeps at most 5000 samples per reader by default, whatever the ROS QoS depth (KEEP_ALL
  or KEEP_LAST(20000) alike: measured), and a RELIABLE writer with KEEP_LAST history then drops
  what a slow reader could not hold, silently. cdpr_monitor.nodes.common points
  FASTRTPS_DEFAULT_PROFILES_FILE here when neither it nor FASTDDS_DEFAULT_PROFILES_FILE is set.
  Only the resource limits are given: the ROS QoS of each subscription (history, depth,
  reliability, durability) still applies. Memory grows only with samples actually waiting.
-->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <data_reader profile_name="cdpr_monitor_default_reader" is_default_profile="true">
      <topic>
        <resourceLimitsQos>
          <max_samples>100000</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>100000</max_samples_per_instance>
          <allocated_samples>100</allocated_samples>
        </resourceLimitsQos>
      </topic>
    </data_reader>
  </profiles>
</dds>
