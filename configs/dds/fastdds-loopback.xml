<?xml version="1.0" encoding="UTF-8"?>
<!-- Fast DDS, loopback only: UDPv4 on 127.0.0.1, no shared memory, unicast discovery. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>parex_loopback_udp</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <!-- Was 20: discovery announcements go to the ports of participant ids 0..159 of 127.0.0.1 (160 participants, as Cyclone's MaxAutoParticipantIndex 159). -->
        <maxInitialPeersRange>160</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="parex_loopback" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>parex_loopback_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </initialPeersList>
          <!-- Was the default 100: every process starts at port id 0 and steps to the next free port pair, so more than 101 processes need more tries; 159 reaches port id 159, the last one announced to. -->
          <mutation_tries>159</mutation_tries>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
