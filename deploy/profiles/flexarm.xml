<?xml version="1.0" encoding="UTF-8" ?>
<!--
  QoS and transport profiles of flexarm-ilc (Fast DDS 2.9 XML schema).

  Loaded by every service through DdsOptions::profile_file (or FASTRTPS_DEFAULT_PROFILES_FILE).
  Code selects profiles by name only (services/dds/topics.hpp); change QoS here.

  Topic                    writer profile    reader profile(s)
  flexarm/sensor           loop_writer       loop_reader, recorder_reader
  flexarm/command          loop_writer       loop_reader, recorder_reader
  flexarm/arm_estimate     loop_writer       loop_reader, recorder_reader
  flexarm/ilc_input        trial_record_writer  trial_reader, recorder_trial_reader
  flexarm/plant_trial      trial_record_writer  trial_reader, recorder_trial_reader
  flexarm/estimate_trial   trial_record_writer  trial_reader, recorder_trial_reader
  flexarm/command_trial    trial_record_writer  recorder_trial_reader
  flexarm/trial_control    control_writer    control_reader, plant_control_reader (plant)
  flexarm/trial_state      control_writer    control_reader
  flexarm/status           status_writer     status_reader
  flexarm/plant_diagnostics control_writer   control_reader

  Matching rules that these pairs respect (a broken rule gives no match and no error):
  a RELIABLE reader needs a RELIABLE writer; a TRANSIENT_LOCAL reader needs a TRANSIENT_LOCAL
  writer. Every reader below asks for at most what its writers offer.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <!-- Shared memory between participants on one host. 4 MiB segments so that a whole
           trial-level sample (up to 4 x 65536 doubles, about 2 MiB) fits in flight.
           healthy_check_timeout_ms 5000 (default 1000): every process that writes to a port
           watches its listener and gives the port up for dead when a waiting listener shows no
           life between two checks; with the default a listener thread kept from running for
           0.7 to 2.3 s (a loaded machine: four rigs on two busy cores) lost its port, and the
           rebuilt one was seen to leave the recorder deaf for the rest of the run. 5000
           tolerates at least 3.3 s (test PubSub.AReaderProcessStoppedForThreeSeconds...). The
           price: a writer opening the port of an idle listener may wait up to 1.7 s once
           (5000 / 3) at discovery. -->
      <transport_descriptor>
        <transport_id>flexarm_shm</transport_id>
        <type>SHM</type>
        <segment_size>4194304</segment_size>
        <healthy_check_timeout_ms>5000</healthy_check_timeout_ms>
      </transport_descriptor>
      <!-- UDPv4 on every interface: services on several hosts. Receive buffer 4 MiB (the
           kernel caps it at net.core.rmem_max): the recorder's one socket takes the live
           samples of every rig, and with the default 208 KiB it overflowed whenever the
           recorder was kept from running for some 30 ms (12 rigs on two cores: 0.9 million
           datagrams dropped in one run of 40 s; none with 4 MiB, in 20 s). -->
      <transport_descriptor>
        <transport_id>flexarm_udp</transport_id>
        <type>UDPv4</type>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
      <!-- UDPv4 on 127.0.0.1 only. The whitelist alone is not enough (the default multicast
           discovery would still go out on every interface): the loopback participant profile
           also fixes its unicast locators and initial peer to 127.0.0.1. maxInitialPeersRange:
           the initial peer 127.0.0.1 is tried at the well-known ports of participant ids
           0 .. 31, so up to 32 participants on the host find each other (default 4). Receive
         buffer as above. -->
      <transport_descriptor>
        <transport_id>flexarm_udp_loopback</transport_id>
        <type>UDPv4</type>
        <receiveBufferSize>4194304</receiveBufferSize>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <maxInitialPeersRange>32</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>

    <!-- Deployment on one or more hosts: SHM between local participants, UDPv4 (default
         multicast discovery) between hosts. Lease 10 s: a crashed service is noticed within
         10 s (Fast DDS default: 20 s). Announcement every 250 ms (default 3 s): a participant
         that starts answers the first announcement of a new one at once, but in about one
         start in 30 the new one misses that answer (measured with the discovery log, all
         profiles of this file) and only learns of the older participant at its next periodic
         announcement; with 2 s, a recorder running since identification was unheard by
         the controller for a whole 1 s experiment. The same period in every simple-discovery
         profile below. -->
    <participant profile_name="flexarm_participant">
      <rtps>
        <name>flexarm</name>
        <builtin>
          <discovery_config>
            <leaseDuration>
              <sec>10</sec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>0</sec>
              <nanosec>250000000</nanosec>
            </leaseAnnouncement>
          </discovery_config>
        </builtin>
        <userTransports>
          <transport_id>flexarm_shm</transport_id>
          <transport_id>flexarm_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <!-- Tests and single-host runs: no packet to any address but 127.0.0.1, no multicast.
         Discovery: metatraffic unicast on 127.0.0.1 and initial peer 127.0.0.1 (giving a
         metatraffic unicast locator also drops the default multicast one, and the initial
         peer replaces the default multicast peer).
         User data: the default unicast locators are left to the transports on purpose. The
         loopback transport's whitelist makes its locator 127.0.0.1 only, and SHM adds its own
         locator, so user data between the host's participants goes through shared memory.
         Listing a UDPv4 127.0.0.1 locator here would remove the SHM locator (the XML has no
         SHM locator kind) and send every sample, fragmented, over UDP instead. -->
    <participant profile_name="flexarm_participant_loopback">
      <rtps>
        <name>flexarm_loopback</name>
        <builtin>
          <discovery_config>
            <leaseDuration>
              <sec>10</sec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>0</sec>
              <nanosec>250000000</nanosec>
            </leaseAnnouncement>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
        <userTransports>
          <transport_id>flexarm_shm</transport_id>
          <transport_id>flexarm_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <!-- As flexarm_participant_loopback, without shared memory: every message, discovery and
         user data, is a UDP datagram on 127.0.0.1, so a capture on `lo` sees the whole run
         (flexarm-run --capture, docs/capture.md). A participant with no shared-memory
         transport also creates its writers and readers with data-sharing off
         (services/dds/participant.hpp), so the loop samples, which data-sharing could carry,
         go over UDP too. About 8 µs more per sample at p50 than the shared-memory transport
         (docs/real-time.md, "What the choices cost"). -->
    <participant profile_name="flexarm_participant_udp_loopback">
      <rtps>
        <name>flexarm_udp_loopback</name>
        <builtin>
          <discovery_config>
            <leaseDuration>
              <sec>10</sec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>0</sec>
              <nanosec>250000000</nanosec>
            </leaseAnnouncement>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
        <userTransports>
          <transport_id>flexarm_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <!-- Several hosts, multicast discovery (the rig's PC, the learner's, a monitor's):
         SHM between the participants of one host, UDPv4 between hosts. Give each service
         FLEXARM_INTERFACE=<this host's address on the lab network> so that UDP stays on that
         interface (services/dds/participant.hpp); FLEXARM_DOMAIN (or the services' domain option) sets the domain.
         Fast DDS statistics are on (see README, "Monitoring"): the statistics DataWriters only
         send when a monitor subscribes. Every participant announces the host, user and process
         it runs in (the fastdds.physical_data properties, services/dds/participant.cpp). -->
    <participant profile_name="flexarm_multihost">
      <rtps>
        <name>flexarm_multihost</name>
        <builtin>
          <discovery_config>
            <leaseDuration>
              <sec>10</sec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>0</sec>
              <nanosec>250000000</nanosec>
            </leaseAnnouncement>
          </discovery_config>
        </builtin>
        <userTransports>
          <transport_id>flexarm_shm</transport_id>
          <transport_id>flexarm_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <propertiesPolicy>
          <properties>
            <property>
              <name>fastdds.statistics</name>
              <value>HISTORY_LATENCY_TOPIC;NETWORK_LATENCY_TOPIC;PUBLICATION_THROUGHPUT_TOPIC;SUBSCRIPTION_THROUGHPUT_TOPIC;RTPS_SENT_TOPIC;RTPS_LOST_TOPIC;RESENT_DATAS_TOPIC;HEARTBEAT_COUNT_TOPIC;ACKNACK_COUNT_TOPIC;NACKFRAG_COUNT_TOPIC;GAP_COUNT_TOPIC;DATA_COUNT_TOPIC;DISCOVERY_TOPIC;SAMPLE_DATAS_TOPIC;PHYSICAL_DATA_TOPIC</value>
            </property>
          </properties>
        </propertiesPolicy>
      </rtps>
    </participant>

    <!-- Discovery through a Fast DDS discovery server instead of multicast (networks without
         multicast, containers, many participants). The server is `fast-discovery-server -i 0`
         (GUID prefix 44.53.00.5f.45.50.52.4f.53.49.4d.41, deploy/profiles/discovery_server.xml);
         its address below is the default, replaced by FLEXARM_DISCOVERY_SERVER=host:port.
         Transports and statistics as flexarm_multihost. -->
    <participant profile_name="flexarm_discovery_client">
      <rtps>
        <name>flexarm_discovery_client</name>
        <builtin>
          <discovery_config>
            <discoveryProtocol>CLIENT</discoveryProtocol>
            <discoveryServersList>
              <RemoteServer prefix="44.53.00.5f.45.50.52.4f.53.49.4d.41">
                <metatrafficUnicastLocatorList>
                  <locator>
                    <udpv4>
                      <address>127.0.0.1</address>
                      <port>11811</port>
                    </udpv4>
                  </locator>
                </metatrafficUnicastLocatorList>
              </RemoteServer>
            </discoveryServersList>
            <clientAnnouncementPeriod>
              <sec>0</sec>
              <nanosec>250000000</nanosec>
            </clientAnnouncementPeriod>
            <leaseDuration>
              <sec>10</sec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>2</sec>
            </leaseAnnouncement>
          </discovery_config>
        </builtin>
        <userTransports>
          <transport_id>flexarm_shm</transport_id>
          <transport_id>flexarm_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <propertiesPolicy>
          <properties>
            <property>
              <name>fastdds.statistics</name>
              <value>HISTORY_LATENCY_TOPIC;NETWORK_LATENCY_TOPIC;PUBLICATION_THROUGHPUT_TOPIC;SUBSCRIPTION_THROUGHPUT_TOPIC;RTPS_SENT_TOPIC;RTPS_LOST_TOPIC;RESENT_DATAS_TOPIC;HEARTBEAT_COUNT_TOPIC;ACKNACK_COUNT_TOPIC;NACKFRAG_COUNT_TOPIC;GAP_COUNT_TOPIC;DATA_COUNT_TOPIC;DISCOVERY_TOPIC;SAMPLE_DATAS_TOPIC;PHYSICAL_DATA_TOPIC</value>
            </property>
          </properties>
        </propertiesPolicy>
      </rtps>
    </participant>

    <!-- Monitors (flexarm-monitor, Fast DDS Monitor) behind a discovery server: a SUPER_CLIENT
         is told about every participant and endpoint, not only those it matches. -->
    <participant profile_name="flexarm_discovery_super_client">
      <rtps>
        <name>flexarm_discovery_super_client</name>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SUPER_CLIENT</discoveryProtocol>
            <discoveryServersList>
              <RemoteServer prefix="44.53.00.5f.45.50.52.4f.53.49.4d.41">
                <metatrafficUnicastLocatorList>
                  <locator>
                    <udpv4>
                      <address>127.0.0.1</address>
                      <port>11811</port>
                    </udpv4>
                  </locator>
                </metatrafficUnicastLocatorList>
              </RemoteServer>
            </discoveryServersList>
            <clientAnnouncementPeriod>
              <sec>0</sec>
              <nanosec>250000000</nanosec>
            </clientAnnouncementPeriod>
          </discovery_config>
        </builtin>
        <userTransports>
          <transport_id>flexarm_shm</transport_id>
          <transport_id>flexarm_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <!-- Loop topics (sensor, command, arm_estimate), one sample per control period.
         The writer is RELIABLE with KEEP_LAST 256, VOLATILE, so that a reliable reader of
         another tool matches it too; this project's readers (loop_reader, recorder_reader) are
         all BEST_EFFORT: they never wait for a retransmission, and no writer repairs for them.
         A lost sample is replaced by the next period's, and the recorder's rows of a lost one
         are filled from the trial records. Heartbeat 50 ms, for a reliable reader.
         Keep last 256 also lets data-sharing (these types are plain and unkeyed) hold samples
         until a reader that fell behind has taken them. -->
    <data_writer profile_name="loop_writer">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>256</depth>
        </historyQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
        <publishMode>
          <kind>SYNCHRONOUS</kind>
        </publishMode>
      </qos>
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>50000000</nanosec>
        </heartbeatPeriod>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>

    <!-- Controller, estimator, monitors on loop topics. Matches loop_writer (same
         reliability and durability). Keep last 32: the listener takes every sample at once,
         the depth only covers a burst. Data-sharing off: samples come through the shared-memory
         transport, which at 1 kHz on this host missed the plant's apply point 3 to 5 times less
         often than data-sharing delivery, for the same median (README, "Real time"). -->
    <data_reader profile_name="loop_reader">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>32</depth>
        </historyQos>
      </topic>
      <qos>
        <reliability>
          <kind>BEST_EFFORT</kind>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
        <data_sharing>
          <kind>OFF</kind>
        </data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- Recorder on loop topics. BEST_EFFORT: nothing is lost on the way to the database all
         the same, because the trial records (PlantTrial, EstimateTrial, CommandTrial: reliable,
         transient-local) carry every sample of their attempt and fill the rows that did not
         arrive live (their stamp_ns is 0). RELIABLE made a recorder that fell behind draw
         repairs from every loop writer while it could not keep up: at 32 rigs its socket
         dropped 8 million datagrams, most of them repairs, and the run took 285 to 415 s
         instead of 97 s (docs/many-rigs.md). To keep up while the disk is busy it holds a deep
         history (keep last 4096, about 4 s at 1 kHz) and turns data-sharing off, so samples are
         copied into its own history instead of being read from the writer's 32-deep pool. -->
    <data_reader profile_name="recorder_reader">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>4096</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>4096</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>4096</max_samples_per_instance>
          <allocated_samples>256</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>BEST_EFFORT</kind>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
        <data_sharing>
          <kind>OFF</kind>
        </data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- Trial-level topics (ilc_input, plant_trial, estimate_trial): one sample per trial and
         plant, keyed by plant id. RELIABLE + TRANSIENT_LOCAL, keep last 1 per instance: a
         service that starts or restarts late still gets the last trial of every plant.
         Heartbeat 100 ms (default 3 s) so that a lost fragment is repaired within ~0.1 s.
         Memory: a sample may reach ~2 MiB (sequences bounded at 65536 doubles) and
         PREALLOCATED pools reserve the maximum size per allocated sample, so the pool starts
         with 2 samples and may grow to 64 (64 plants x 1: one learner serves up to 64 plants,
         a pool only grows as plants appear) instead of Fast DDS's default of
         100 preallocated samples (~200 MiB). ASYNCHRONOUS: write() returns at once instead of
         pushing ~35 fragments from the caller's thread. -->
    <data_writer profile_name="trial_writer">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>64</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>2</allocated_samples>
          <extra_samples>1</extra_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
        <publishMode>
          <kind>ASYNCHRONOUS</kind>
        </publishMode>
      </qos>
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>100000000</nanosec>
        </heartbeatPeriod>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>

    <!-- Learner, recorder, supervisor on trial-level topics. Matches trial_writer. Same
         memory bounds as the writer, for the same reason. -->
    <data_reader profile_name="trial_reader">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>64</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>2</allocated_samples>
          <extra_samples>1</extra_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- The trial records (ilc_input, plant_trial, estimate_trial, command_trial) with history: keep last 32 per plant,
         TRANSIENT_LOCAL, so that a recorder restarted after missing trials gets the records
         of up to the last 32 trials again and back-fills them (a reader with trial_reader
         still keeps only the newest). DYNAMIC_REUSABLE: a pooled sample is as large as the
         record it holds (N = 375: 12 kB), not the 2 MiB bound, so 32 of them cost 32 records
         (at N = 60 000, ~60 MiB in the plant). Otherwise as trial_writer. -->
    <data_writer profile_name="trial_record_writer">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>32</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>2048</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>32</max_samples_per_instance>
          <allocated_samples>2</allocated_samples>
          <extra_samples>1</extra_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
        <publishMode>
          <kind>ASYNCHRONOUS</kind>
        </publishMode>
      </qos>
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>100000000</nanosec>
        </heartbeatPeriod>
      </times>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_writer>

    <!-- The recorder on the trial records: keeps the history trial_record_writer offers. -->
    <data_reader profile_name="recorder_trial_reader">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>32</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>2048</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>32</max_samples_per_instance>
          <allocated_samples>2</allocated_samples>
          <extra_samples>1</extra_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
      </qos>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_reader>

    <!-- Experiment control (trial_control, trial_state, plant_diagnostics): small keyed
         messages that must all arrive in order. RELIABLE + TRANSIENT_LOCAL keep last 32 per
         plant: a late joiner sees the recent commands (start/stop/abort of the current trial),
         a burst such as STOP then RESET then START is not collapsed to its last command, and a
         reader that falls behind (a recorder busy with its disk, or starved for a second or
         two) still gets every command of the last 16 lockstep trials (RESET and START each)
         instead of a gap: a KEEP_LAST writer drops its oldest sample, acknowledged or not.
         32 is the depth of the trial record history too (trial_record_writer), so what a
         restarted recorder replays of the controls stays within what it can back-fill.
         Heartbeat 100 ms. Up to 64 plants (instances); Fast DDS's default resource limits
         hold only 10. -->
    <data_writer profile_name="control_writer">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>32</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>2048</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>32</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
      </qos>
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>100000000</nanosec>
        </heartbeatPeriod>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>

    <data_reader profile_name="control_reader">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>32</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>2048</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>32</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- The plant on trial_control: as control_reader but VOLATILE. A plant that restarts
         must not replay the supervisor's last RESET k / START k and run a trial on its own;
         it waits for the supervisor's next RESET (the supervisor sends RESET again every
         second until the plant is READY, which also covers a RESET sent before the plant's
         reader was matched). A VOLATILE reader matches a TRANSIENT_LOCAL writer. -->
    <data_reader profile_name="plant_control_reader">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>32</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>2048</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>32</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- Service health (status), keyed by role and plant id, about once a second. Only the
         newest status of each service matters: RELIABLE + TRANSIENT_LOCAL keep last 1, so a
         supervisor started late sees every service's current state at once. Heartbeat 500 ms:
         the next status follows within a second anyway. Up to 512 instances (64 plants x the
         roles; one learner publishes one status per plant it serves): Fast DDS's default
         resource limits hold only 10 instances and drop the samples of any further one. -->
    <data_writer profile_name="status_writer">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>512</max_samples>
          <max_instances>512</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
      </qos>
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>500000000</nanosec>
        </heartbeatPeriod>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>

    <data_reader profile_name="status_reader">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>512</max_samples>
          <max_instances>512</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
  </profiles>
</dds>
