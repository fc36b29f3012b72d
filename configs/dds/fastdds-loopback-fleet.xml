<?xml version="1.0" encoding="UTF-8"?>
<!-- Fast DDS, loopback only, for one fleet of up to 160 processes on this machine. Its
     participants use the ports of domain id + 1 as well: leave that domain id unused, and stay
     at domain ids up to 231 (232's ports would pass 65535: Fast DDS exits). -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>parex_loopback_udp</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <!-- Announcements go to the ports of participant ids 0..159 of 127.0.0.1. -->
        <maxInitialPeersRange>160</maxInitialPeersRange>
        <!-- Bursts of bids overflowed the 208 KiB default receive buffer (see fastdds-loopback.xml). -->
        <receiveBufferSize>2097152</receiveBufferSize>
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
          <!-- Default 100: the 102nd process would listen nowhere (silently); 159 reaches the last id announced to. -->
          <mutation_tries>159</mutation_tries>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
