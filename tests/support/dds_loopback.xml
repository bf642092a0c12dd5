<?xml version="1.0" encoding="UTF-8"?>
<!-- Loopback-only Cyclone DDS 0.10 configuration for slamadapt's tests and benchmarks (DESIGN.md,
     "DDS"): interface lo only, no multicast, unicast discovery to 127.0.0.1 with automatic
     participant indices (raised maximum: several engineers' tests run at once, each process may
     hold a few participants), shared memory off (iceoryx breaks transient-local late joiners).
     Use with CYCLONEDDS_URI=file://$PWD/tests/support/dds_loopback.xml or DdsOptions::config_file.
     Same text as slamadapt::runtime::dds_loopback_config_xml(). -->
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
      <MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
    <SharedMemory>
      <Enable>false</Enable>
    </SharedMemory>
  </Domain>
</CycloneDDS>
