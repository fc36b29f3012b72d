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
      <!-- Was 20: 160 participants per domain on this host (Cyclone 0.10 hands out indices 0..159 and announces to the ports of 0..160 of 127.0.0.1, every 8 s), the same ports as Fast DDS's range of 160. -->
      <MaxAutoParticipantIndex>160</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
    <Internal>
      <!-- DDS-NOTES fix 5: send key hashes, so Fast DDS readers agree on instances. -->
      <GenerateKeyhash>true</GenerateKeyhash>
    </Internal>
  </Domain>
</CycloneDDS>
