<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS, loopback only, for one fleet of up to 160 processes on this machine. Its
     participants use the ports of domain id + 1 as well: leave that domain id unused (the
     default loopback profile, 120 participants, keeps adjacent domains apart). -->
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
      <!-- Cyclone 0.10 hands out indices 0..159 and announces to the ports of 0..160 of 127.0.0.1. -->
      <MaxAutoParticipantIndex>160</MaxAutoParticipantIndex>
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
