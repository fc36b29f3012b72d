<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS, loopback only: no traffic leaves this machine (tests and the demo). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <!-- 119 participants per domain on this host; it announces to indices 0..119. More would reach the ports of domain
           id + 1, and adjacent domains would discover each other: see cyclonedds-loopback-fleet.xml. -->
      <MaxAutoParticipantIndex>119</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
    <Internal>
      <!-- docs/dds.md, interoperability 5: send key hashes, so Fast DDS readers agree on instances. -->
      <GenerateKeyhash>true</GenerateKeyhash>
    </Internal>
  </Domain>
</CycloneDDS>
