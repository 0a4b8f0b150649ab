<?xml version="1.0" encoding="UTF-8" ?>
<!--
  ev4wd, all services on one host, writes batched until Writer::flush() (see docs/dds.md): loopback only, no multicast, unicast discovery to 127.0.0.1.
  Use:  CYCLONEDDS_URI=file://$PWD/deploy/cyclonedds/single-host.xml ev4wd-plant ...
  Why each setting: docs/dds.md, "Deployment configuration".
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="127.0.0.1"/>
      </Interfaces>
      <!-- No multicast: discovery and data are unicast over loopback (nothing leaves the host). -->
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <!-- Without multicast each participant needs an index (port) that peers probe: 8 services plus tests,
           spy, launcher and tools need more than the default 9 (only 9 participants start otherwise). -->
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
    <Internal>
      <!-- Batch writes until Writer::flush(): a service publishes all outputs of a step, then flushes once. -->
      <WriteBatch>true</WriteBatch>
    </Internal>
  </Domain>
</CycloneDDS>
