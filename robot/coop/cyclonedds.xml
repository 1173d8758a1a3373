<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS configuration of `selfloc coop robot`: loopback only, no multicast, peers found by
     unicast on localhost, so the robots of one machine (and of CI) talk with no network. The domain id
     is chosen per run (the domain option of coop robot). Across machines, replace the interface and the peers. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="127.0.0.1"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>40</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="localhost"/>
      </Peers>
    </Discovery>
    <Tracing>
      <Verbosity>warning</Verbosity>
      <OutputFile>stderr</OutputFile>
    </Tracing>
  </Domain>
</CycloneDDS>
