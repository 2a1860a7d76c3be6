<?xml version="1.0" encoding="UTF-8"?>
<!--
  Test-only QoS for tile_eviction_test: the map_tiles profiles of deploy/fastdds/loopback.xml
  (reliable, transient-local, keep last 1 per tile) with room for only 8 instances, so a test
  that publishes more distinct tiles than that over time fails unless evicted tiles leave the
  writer and the reader. Loaded after loopback.xml, which still provides the participant.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
    <profiles>
        <data_writer profile_name="map_tiles_small">
            <topic>
                <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
                <resourceLimitsQos>
                    <max_samples>8</max_samples>
                    <max_instances>8</max_instances>
                    <max_samples_per_instance>1</max_samples_per_instance>
                    <allocated_samples>8</allocated_samples>
                </resourceLimitsQos>
            </topic>
            <qos>
                <reliability><kind>RELIABLE</kind></reliability>
                <durability><kind>TRANSIENT_LOCAL</kind></durability>
                <publishMode><kind>ASYNCHRONOUS</kind></publishMode>
            </qos>
        </data_writer>
        <data_reader profile_name="map_tiles_small">
            <topic>
                <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
                <resourceLimitsQos>
                    <max_samples>8</max_samples>
                    <max_instances>8</max_instances>
                    <max_samples_per_instance>1</max_samples_per_instance>
                    <allocated_samples>8</allocated_samples>
                </resourceLimitsQos>
            </topic>
            <qos>
                <reliability><kind>RELIABLE</kind></reliability>
                <durability><kind>TRANSIENT_LOCAL</kind></durability>
            </qos>
        </data_reader>
    </profiles>
</dds>
