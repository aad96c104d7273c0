<?xml version="1.0" encoding="UTF-8"?>
<!-- Fast DDS profile for a graph across hosts (scripts/hosts.sh, docs/two_machines.md):
     UDPv4 as the only transport (no shared memory), socket buffers of 4 MiB (capped by the
     kernel at net.core.rmem_max and wmem_max). -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>absmc_udpv4</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="absmc_udpv4_only" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>absmc_udpv4</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <sendSocketBufferSize>4194304</sendSocketBufferSize>
        <listenSocketBufferSize>4194304</listenSocketBufferSize>
      </rtps>
    </participant>
  </profiles>
</dds>
