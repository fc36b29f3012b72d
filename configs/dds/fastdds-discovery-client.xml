<?xml version="1.0" encoding="UTF-8"?>
<!-- Fast DDS through a discovery server, no multicast: every participant announces itself to
     the server only. Start the server with
         fastdds discovery -i 0 -l 127.0.0.1 -p 11811
     (fastdds-tools); on a real network edit the address below (the server's host) and start
     the server with -l 0.0.0.0. The prefix is the one `fastdds discovery -i 0` takes.
     Data still flows directly between participants, over UDP unicast. -->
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
    <participant profile_name="parex_discovery_client" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>parex_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>CLIENT</discoveryProtocol>
            <discoveryServersList>
              <RemoteServer prefix="44.53.00.5f.45.50.52.4f.53.49.4d.41">
                <metatrafficUnicastLocatorList>
                  <locator>
                    <udpv4>
                      <address>127.0.0.1</address>
                      <port>11811</port>
                    </udpv4>
                  </locator>
                </metatrafficUnicastLocatorList>
              </RemoteServer>
            </discoveryServersList>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>0.0.0.0</address>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
