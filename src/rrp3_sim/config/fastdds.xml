<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS profile for rrp3 runs (the experiment runner and the tests set
  FASTRTPS_DEFAULT_PROFILES_FILE to this file unless it is already set).

  Two changes from Fast DDS's defaults.

  1. Participants announce themselves every 250 ms instead of every 3 s (the
  lease, 20 s, is unchanged). A node that starts after the others (the
  simulator 0.5 s after the recorder, a `ros2 topic echo` later on) is then
  matched with them within ~0.3 s instead of after up to one 3 s period:
  three nodes started 0.5-1.5 s apart were all matched 1.0-2.8 s after the
  last one was up with the default, 0.01-0.3 s with this.

  2. Reliable writers send a heartbeat every 50 ms instead of every 3 s. A
  subscriber that misses samples under load (the recorder on a busy 2-core machine) then gets them repaired within ~50 ms, and
  a node that waits for its subscribers' acknowledgements before it exits
  (end of a run, Ctrl-C) waits that long rather than up to one 3 s period.
  The QoS of every topic (reliability, history depth) still comes from the
  nodes' own QoS profiles.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="rrp3_default_participant" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseAnnouncement>
              <sec>0</sec>
              <nanosec>250000000</nanosec>
            </leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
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
