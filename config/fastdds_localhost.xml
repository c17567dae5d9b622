<?xml version="1.0" encoding="UTF-8"?>
<!--
  salience_ros: Fast DDS profile that keeps all DDS traffic on this machine.

  Use with (salience_ros.dds.localhost_environment() sets all of these):
    RMW_IMPLEMENTATION=rmw_fastrtps_cpp
    FASTRTPS_DEFAULT_PROFILES_FILE=<absolute path to this file>
    ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT   (or unset; LOCALHOST would make
                                                    rmw override the transports below)
    ROS_DOMAIN_ID=<0..101>

  - No builtin transports: only the two transports declared here exist.
  - Shared memory with a 32 MiB segment, so a 640x480 rgb8 Image (~900 KiB) and a
    queue of them fit (the 512 KiB default segment overflows and drops frames).
  - UDPv4 bound to 127.0.0.1 only; discovery is unicast to 127.0.0.1 (no multicast,
    no other interface).
  - Participant announcements every 0.25 s; initial announcements every 0.05 s, so
    discovery completes well under 0.5 s.
  - Reliable writers send heartbeats every 0.1 s (default 3 s): fast acks/repairs.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>salience_shm</transport_id>
        <type>SHM</type>
        <!-- 32 MiB = 33554432 bytes -->
        <segment_size>33554432</segment_size>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>salience_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <!-- initial peers on 127.0.0.1 are probed for participant ids 0..15 -->
        <maxInitialPeersRange>16</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="salience_localhost" is_default_profile="true">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>salience_shm</transport_id>
          <transport_id>salience_udp_loopback</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
            <leaseDuration>
              <sec>5</sec>
              <nanosec>0</nanosec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>0</sec>
              <nanosec>250000000</nanosec>
            </leaseAnnouncement>
            <initialAnnouncements>
              <count>5</count>
              <period>
                <sec>0</sec>
                <nanosec>50000000</nanosec>
              </period>
            </initialAnnouncements>
          </discovery_config>
          <!-- unicast-only metatraffic on loopback: no default multicast locator -->
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
        <!-- no defaultUnicastLocatorList on purpose: user data keeps its default
             locators, i.e. shared memory plus UDP restricted to 127.0.0.1 -->
      </rtps>
    </participant>

    <!-- Reliable writers announce what they hold every 0.1 s (default 3 s), so
         acknowledgements (and wait_for_all_acked at the end of a replay) and
         repairs of lost samples come within ~0.1 s.  rmw_fastrtps applies the
         ROS QoS (history, depth, reliability, durability) on top of this. -->
    <data_writer profile_name="salience_default_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>100000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
