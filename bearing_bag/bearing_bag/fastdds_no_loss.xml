<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile for the rig (docs/bags.md, "No message loss").
  Use it in EVERY process of the rig (publishers matter most):
    export FASTRTPS_DEFAULT_PROFILES_FILE=<this file>

  Why: Fast DDS 2.14 (Jazzy) gives each participant a 512 KiB shared-memory segment for
  what it sends. A node that publishes a 0.5-2 MB spectrum and its sibling spectra in one
  burst runs out of segment space; the send of the later samples fails silently and
  reliable delivery repairs them only on the writer's next periodic heartbeat (3 s by
  default), or never if the publisher exits first. A 16 MiB segment holds such a burst;
  a 100 ms heartbeat bounds the repair of anything else that is dropped on the way.
  The segment is a sparse file in /dev/shm: only the pages used take memory.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>rig_shm</transport_id>
      <type>SHM</type>
      <segment_size>16777216</segment_size>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>rig_udp</transport_id>
      <type>UDPv4</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="rig_participant" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>rig_shm</transport_id>
        <transport_id>rig_udp</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
  <data_writer profile_name="rig_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
