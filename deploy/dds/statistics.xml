<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS 2.9 statistics for a real-time host participant (the Debian build has
  FASTDDS_STATISTICS): exo_rt_host's shared-memory transport and discovery, plus the statistics
  DataWriters Fast DDS Monitor (and any DDS reader of the _fastdds_statistics_* topics) reads:
  latency writer->reader history, network latency, publication / subscription throughput,
  RTPS packets sent and lost, discovery events, physical data (host, user, process).

  Use from a service's YAML:
    dds: {profile_file: deploy/dds/statistics.xml, profile_name: exo_statistics}
  or, without touching the YAML, for the processes of one shell (Fast DDS reads both):
    export FASTDDS_STATISTICS="HISTORY_LATENCY_TOPIC;NETWORK_LATENCY_TOPIC;PUBLICATION_THROUGHPUT_TOPIC"

  Off by default: the statistics writers run in every participant and add work beside each
  sample sent; docs/monitoring.md says what they are and how to look at them. exo_monitor
  list shows them as topics _fastdds_statistics_* written by each service.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>exo_shm_statistics</transport_id>
        <type>SHM</type>
        <segment_size>2097152</segment_size>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="exo_statistics">
      <rtps>
        <userTransports>
          <transport_id>exo_shm_statistics</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>5</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
        <propertiesPolicy>
          <properties>
            <property>
              <name>fastdds.statistics</name>
              <value>HISTORY_LATENCY_TOPIC;NETWORK_LATENCY_TOPIC;PUBLICATION_THROUGHPUT_TOPIC;SUBSCRIPTION_THROUGHPUT_TOPIC;RTPS_SENT_TOPIC;RTPS_LOST_TOPIC;DISCOVERY_TOPIC;PHYSICAL_DATA_TOPIC</value>
            </property>
          </properties>
        </propertiesPolicy>
      </rtps>
    </participant>
  </profiles>
</dds>
