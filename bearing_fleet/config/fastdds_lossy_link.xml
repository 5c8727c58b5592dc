<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile for rigs whose data crosses a lossy network link (docs/fleet.md, "QoS over
  real networks"). Use it in EVERY process of the graph, instead of the rig's default
  profile (bearing_bag/bearing_bag/fastdds_no_loss.xml, whose settings it keeps):
    export FASTRTPS_DEFAULT_PROFILES_FILE=<this file>

  Why: an accelerometer block is 31-41 kB. With the default UDP message size (64 kB) each
  block is one UDP datagram that IP splits into 21-28 Ethernet frames; losing any frame loses
  the datagram, so at 5 % frame loss 66-76 % of the blocks need a resend, and every
  incomplete datagram sits in the kernel's reassembly buffer (4 MB, 30 s by default) until
  that fills and drops everything. A UDP message no larger than the MTU makes Fast DDS
  fragment the sample itself (DATA_FRAG) and resend only the lost fragments.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>rig_shm</transport_id>
      <type>SHM</type>
      <segment_size>16777216</segment_size>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>rig_udp_mtu</transport_id>
      <type>UDPv4</type>
      <maxMessageSize>1400</maxMessageSize>
      <sendBufferSize>4194304</sendBufferSize>
      <receiveBufferSize>4194304</receiveBufferSize>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="rig_participant_lossy_link" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>rig_shm</transport_id>
        <transport_id>rig_udp_mtu</transport_id>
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
