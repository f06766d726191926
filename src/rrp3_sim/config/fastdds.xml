<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS profile for rrp3 runs (the experiment runner and the tests set
  FASTRTPS_DEFAULT_PROFILES_FILE to this file unless it is already set).

  One change from Fast DDS's defaults: reliable writers send a heartbeat every
  50 ms instead of every 3 s. A subscriber that misses samples under load (the
  recorder on a busy 2-core machine) then gets them repaired within ~50 ms, and
  a node that waits for its subscribers' acknowledgements before it exits
  (end of a run, Ctrl-C) waits that long rather than up to one 3 s period.
  The QoS of every topic (reliability, history depth) still comes from the
  nodes' own QoS profiles.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <data_writer profile_name="rrp3_default_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>50000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
