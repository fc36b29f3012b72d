<?xml version="1.0" encoding="UTF-8"?>
<!-- Fast DDS over UDPv4 only, on every interface (no shared memory): for the multi-host tests,
     where processes in different network namespaces must talk through their veth link. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>parex_udp</transport_id>
        <type>UDPv4</type>
        <!-- Bursts of bids overflowed the 208 KiB default receive buffer (see fastdds-loopback.xml). -->
        <receiveBufferSize>2097152</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="parex_udp_only" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>parex_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
