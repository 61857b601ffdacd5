<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS for startrackd on the ship's network: /etc/startrack/cyclonedds.xml
     (the unit sets CYCLONEDDS_URI=file:///etc/startrack/cyclonedds.xml).
     EDIT BEFORE USE: the interface name, and the peers when the network has no multicast.
     Tests and demos never use this file: they use config/cyclonedds-loopback.xml.
     Reference: https://cyclonedds.io/docs (configuration). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <!-- The interface of the navigation network (ip -br link); one interface only, so
           nothing leaks onto other networks. -->
      <Interfaces><NetworkInterface name="eth0"/></Interfaces>
      <!-- Multicast discovery and data where the network allows it. Set to false and list
           the peers below on a network without multicast. -->
      <AllowMulticast>spdp</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>
      <!-- Unicast discovery peers (the consumers' hosts), e.g.
      <Peers><Peer address="192.168.10.20"/></Peers>
      -->
    </Discovery>
    <Tracing>
      <!-- Cyclone's own log, off by default; e.g. <Verbosity>config</Verbosity> and
           <OutputFile>/var/lib/startrack/cyclonedds.log</OutputFile> to debug discovery. -->
      <Verbosity>warning</Verbosity>
      <OutputFile>stderr</OutputFile>
    </Tracing>
  </Domain>
</CycloneDDS>
