<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS on a LAN, unicast only (CYCLONEDDS_URI=file:///path/to/this). Edit per machine:
       - NetworkInterface: this machine's address on the fleet's network (192.168.1.10 here);
       - Peers: the other machines (192.168.1.20 and .21 here): the executor's host lists every
         robot, a robot lists the executor's host.
     Ports a domain id D uses (UDP): 7400 + 250 D + 10 + 2 i and 7400 + 250 D + 11 + 2 i for
     participant index i = 0 .. MaxAutoParticipantIndex of a machine. Domain 10: 9910 ... -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="192.168.1.10"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>50</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="192.168.1.20"/>
        <Peer address="192.168.1.21"/>
      </Peers>
    </Discovery>
    <Internal>
      <GenerateKeyhash>true</GenerateKeyhash>
    </Internal>
  </Domain>
</CycloneDDS>
