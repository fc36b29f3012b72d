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
        <!-- 120 participants per domain on this host: announcements go to the ports of
             participant ids 0..119 of 127.0.0.1; more would reach domain id + 1 (see *-fleet.xml). -->
        <maxInitialPeersRange>120</maxInitialPeersRange>
        <!-- Bursts (twenty bids at once for each of twenty calls) overflowed the system's default
             208 KiB receive buffer: UDP drops, each repaired only at the next heartbeat. Linux caps
             it at net.core.rmem_max (README, "Running a fleet by hand"). The send buffer stays the
             system's: a 2 MiB one let a large request burst past its readers' buffers and be lost. -->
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
          <!-- Default 100: each process starts at port id 0 and steps to the next free pair, so the
               102nd would listen nowhere (silently); 119 reaches the last id announced to. -->
          <mutation_tries>119</mutation_tries>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
