<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS restricted to the loopback interface: lsred and its
     subscribers on one machine (tests, a bench set-up, `lsre monitor` next to
     lsred). Loopback has no multicast, so discovery is unicast to 127.0.0.1
     over the participant-index port range. Use it with
       CYCLONEDDS_URI=file:///etc/lsre/cyclonedds.xml
     or [dds] cyclonedds_config in lsred.toml. On the vehicle, name the
     vehicle network's interface instead. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>
      <Peers>
        <Peer Address="127.0.0.1"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
