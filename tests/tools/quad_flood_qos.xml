<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Profiles of quad_flood (deploy/bench_churn.sh FLOOD_RATE): the participant of
  deploy/dds/quad_qos.xml (same transport, same discovery timing) that listens for discovery on
  a unicast locator only, not on the domain's multicast group. It still announces itself to
  the group (its initial peer: Fast DDS takes the listening locators for the initial peers when
  none are given), so every participant of the domain discovers it and answers at its unicast
  locator; the flood's own participants never discover one another. Without this a foreign-CA
  flood of 25 participants/s authenticates each new participant with every live one of the same
  process: that work took 184 % of this 2-core machine, which a flooder on another host would not
  put on the victim's CPU. (FILTER_SAME_PROCESS does not help: DDS-Security derives a
  participant's GUID prefix from its certificate, so no two secure participants look like one
  process.)
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>udp</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="quad_participant" is_default_profile="true">
      <rtps>
        <userTransports><transport_id>udp</transport_id></userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <name>quad_flood</name>
        <builtin>
          <discovery_config>
            <initialAnnouncements>
              <count>10</count>
              <period><sec>0</sec><nanosec>50000000</nanosec></period>
            </initialAnnouncements>
            <leaseDuration><sec>5</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
          <initialPeersList>
            <locator><udpv4><address>239.255.0.1</address></udpv4></locator>
          </initialPeersList>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
