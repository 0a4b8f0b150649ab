<?xml version="1.0" encoding="UTF-8" ?>
<!--
  ev4wd, services spread over several hosts (e.g. a vehicle compute unit plus one board per inverter pair).
  Unicast discovery to a fixed peer list: no dependence on multicast on the vehicle network.

  Placeholders (Cyclone expands environment variables in its configuration):
    EV4WD_DDS_IFACE   network interface (name, e.g. eth0, or address) that carries DDS      default: eth0
    EV4WD_DDS_PEER_1..EV4WD_DDS_PEER_4   address (IP or host name) of every host running ev4wd services,
                      this host included; an unset peer defaults to 127.0.0.1 (harmless). Add Peer lines
                      for more hosts.
  Use:  EV4WD_DDS_IFACE=eth0 EV4WD_DDS_PEER_1=10.0.0.11 EV4WD_DDS_PEER_2=10.0.0.12 \
        CYCLONEDDS_URI=file:///opt/ev4wd/deploy/cyclonedds/multi-host.xml ev4wd-wheel --wheel fl
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="${EV4WD_DDS_IFACE:-eth0}"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="${EV4WD_DDS_PEER_1:-127.0.0.1}"/>
        <Peer address="${EV4WD_DDS_PEER_2:-127.0.0.1}"/>
        <Peer address="${EV4WD_DDS_PEER_3:-127.0.0.1}"/>
        <Peer address="${EV4WD_DDS_PEER_4:-127.0.0.1}"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
