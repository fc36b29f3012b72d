<?xml version="1.0" encoding="UTF-8"?>
<!-- Fast DDS on a LAN, unicast only. Edit two things per machine:
       - interfaceWhiteList: this machine's address on the fleet's network (192.168.1.10 here);
       - initialPeersList: the other machines' addresses (192.168.1.20 and .21 here; one
         locator each; the executor's host lists every robot, a robot lists the executor's host).
     Ports a domain id D uses (open them in a firewall, UDP): discovery 7400 + 250 D + 10 + 2 i
     and data 7400 + 250 D + 11 + 2 i for participant i = 0, 1, 2, ... of a machine; with
     multicast, also 7400 + 250 D and 7401 + 250 D. Domain 10: 9910, 9911, 9912, 9913, ... -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>parex_lan_udp</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>192.168.1.10</address>
        </interfaceWhiteList>
        <maxInitialPeersRange>20</maxInitialPeersRange>
        <!-- Bursts of bids overflowed the 208 KiB default receive buffer (see fastdds-loopback.xml). -->
        <receiveBufferSize>2097152</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="parex_lan" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>parex_lan_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <initialPeersList>
            <locator><udpv4><address>192.168.1.20</address></udpv4></locator>
            <locator><udpv4><address>192.168.1.21</address></udpv4></locator>
          </initialPeersList>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>192.168.1.10</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
        </builtin>
        <defaultUnicastLocatorList>
          <locator><udpv4><address>192.168.1.10</address></udpv4></locator>
        </defaultUnicastLocatorList>
      </rtps>
    </participant>
  </profiles>
</dds>
