<?xml version="1.0" encoding="UTF-8" ?>
<!--
  The Fast DDS discovery server of flexarm-ilc (Fast DDS 2.9 XML schema).

    fast-discovery-server -x flexarm_discovery_server@deploy/profiles/discovery_server.xml \
                          -l ADDRESS -p 11811

  The GUID prefix is the one `fast-discovery-server -i 0` takes, the prefix that the client
  profiles of deploy/profiles/flexarm.xml (flexarm_discovery_client,
  flexarm_discovery_super_client) expect; FLEXARM_DISCOVERY_SERVER=ADDRESS:11811 points them
  here. The listening address given below (any address, port 11811) is a default: the
  command-line options -l and -p replace it. A server only relays discovery; user data flows
  directly between the services. It serves clients of any domain id (tests/multihost runs its
  clients on domain 161).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <!-- Shared memory for the clients of its own host, UDPv4 for every other, with a 4 MiB
         receive buffer (the kernel caps it at net.core.rmem_max): at 32 rigs the discovery of
         every client reaches the server at once, and its default 208 KiB socket dropped some
         10 000 datagrams in a run, each one a retransmission and a second or more of
         discovery. -->
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>flexarm_discovery_shm</transport_id>
        <type>SHM</type>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>flexarm_discovery_udp</transport_id>
        <type>UDPv4</type>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="flexarm_discovery_server">
      <rtps>
        <name>flexarm_discovery_server</name>
        <userTransports>
          <transport_id>flexarm_discovery_shm</transport_id>
          <transport_id>flexarm_discovery_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <prefix>44.53.00.5f.45.50.52.4f.53.49.4d.41</prefix>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SERVER</discoveryProtocol>
            <leaseDuration>
              <sec>10</sec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>2</sec>
            </leaseAnnouncement>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>0.0.0.0</address>
                <port>11811</port>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
