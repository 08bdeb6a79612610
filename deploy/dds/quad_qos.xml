<?xml version="1.0" encoding="UTF-8" ?>
<!--
  QoS of the quadrotor SDRE system (Fast DDS 2.9 XML profiles). Every service loads this file
  (or the one named by the profiles flag or QUAD_DDS_PROFILES) and creates its entities from the profiles
  named below; nothing QoS-related is hard-coded except the DEADLINE period, which the services
  derive from the configured loop rate (LoopTiming in common/config/system.proto) and set on top
  of the state_* and control_* profiles.

  Topics (types in idl/):
    quad/vehicle_state     plant -> controller, monitor      state_writer / state_reader
    quad/control_command   controller -> plant, monitor      control_writer / control_reader
    quad/swap_request      quadctl -> controller             swap_writer / swap_reader
    quad/controller_status controller -> monitor, quadctl    status_writer / status_reader
    quad/plant_report      plant -> monitor                  report_writer / report_reader
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <!-- One transport, UDPv4, within a host (loopback) and between hosts: Fast DDS's builtin
         pair (shared memory + UDPv4) sends each sample through both to a reader on the same
         host, and shared memory alone cannot reach another host (see docs/architecture.md,
         Transports; measured in docs/benchmarks.md, Design measurements). To try shared memory
         on one host, make the descriptor below type SHM. For a network without multicast, add
         initial peers or a discovery server. -->
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>udp</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="quad_participant" is_default_profile="true">
      <rtps>
        <userTransports><transport_id>udp</transport_id></userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <name>quad_sdre</name>
        <!-- At most 128 participants known at once, this one included: a participant announced
             beyond that is not discovered (a Fast DDS warning, at its warning verbosity). Each
             known one costs memory and, with DDS-Security, a handshake; an announcement can ask
             for any lease, so without a bound a flood of announcements that never leave grows
             every service without end. Raise it for a larger domain (docs/security.md). -->
        <allocation>
          <total_participants>
            <maximum>128</maximum>
          </total_participants>
        </allocation>
        <builtin>
          <discovery_config>
            <!-- Short-lived participants (quadctl) must be discovered at once: announce more
                 often at start-up than the default 5 x 100 ms, and re-announce every second
                 (default 3 s) so that one lost announcement costs at most 1 s. A participant
                 that stops announcing is dropped after 5 s (default 20 s), which also ends a
                 killed controller's matches quickly. -->
            <initialAnnouncements>
              <count>10</count>
              <period><sec>0</sec><nanosec>50000000</nanosec></period>
            </initialAnnouncements>
            <leaseDuration><sec>5</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- 1 kHz loop topics: the newest sample is the only one worth having; a lost sample is
         counted by the receiver (sequence gap), never retransmitted late. Data sharing is off:
         it cost latency and CPU (docs/benchmarks.md, Design measurements). The DEADLINE is set
         in code from loop.deadline_periods, on the writers and on the monitor's readers only
         (common/config/system.proto, LoopTiming; docs/architecture.md, Deadlines). -->
    <data_writer profile_name="state_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="state_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <data_sharing><kind>OFF</kind></data_sharing>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_reader>

    <!-- Exactly one controller in command of a vehicle: EXCLUSIVE ownership on the control
         topic (every reader must be EXCLUSIVE too, or it does not match). Each controller's
         writer offers its controller.ownership_strength (set in code, with its instance name
         in USER_DATA); the plant's reader requests the loop DEADLINE (set in code), and a
         writer that misses it loses the vehicle to the strongest other live writer, so a hot
         standby takes over a dead primary within loop.deadline_periods. Equal strengths: the
         lower writer GUID wins (Fast DDS 2.9). docs/architecture.md, Exclusive ownership. -->
    <data_writer profile_name="control_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <ownership><kind>EXCLUSIVE</kind></ownership>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="control_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <ownership><kind>EXCLUSIVE</kind></ownership>
        <data_sharing><kind>OFF</kind></data_sharing>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_reader>

    <!-- Swap requests must arrive, and none may be dropped: KEEP_ALL within bounded resource
         limits (32 requests per vehicle, 8 vehicles; Fast DDS wants max_samples >= their
         product), so a reader that holds 32 requests of a vehicle it has not taken yet accepts
         no more and does not acknowledge them; the reliable writer then holds its
         requests (write() blocks up to max_blocking_time, 100 ms, then fails with a timeout the
         requester sees) instead of the reader losing them. The controller counts what DDS
         still reports lost or rejected (sample_lost / sample_rejected) and logs it. A request
         sent before the controller existed is stale and must not be applied later (volatile).
         docs/architecture.md, Hot swap. -->
    <data_writer profile_name="swap_writer">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>256</max_samples>
          <max_instances>8</max_instances>
          <max_samples_per_instance>32</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>0</sec><nanosec>100000000</nanosec></max_blocking_time>
        </reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <!-- A request the full reader refused is sent again after the reader's answer to the next
           heartbeat: 20 ms instead of Fast DDS's 3 s, so a queue that drains is refilled at
           once. -->
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>20000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
    <data_reader profile_name="swap_reader">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>256</max_samples>
          <max_instances>8</max_instances>
          <max_samples_per_instance>32</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>

    <!-- The current controller status, also for monitors and quadctl started late. -->
    <data_writer profile_name="status_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="status_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>

    <!-- Batched loop-latency samples: every batch matters for the statistics. -->
    <data_writer profile_name="report_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>ASYNCHRONOUS</kind></publishMode>
      </qos>
    </data_writer>
    <data_reader profile_name="report_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>
  </profiles>
</dds>
