<?xml version="1.0" encoding="UTF-8"?>
<!--
  dozer two-computer profile with DDS Security (docs/security.md): deploy/fastdds/machine.xml plus
  the Fast DDS 2.9 built-in plugins on the participant — authentication DDS:Auth:PKI-DH, access
  control DDS:Access:Permissions (signed governance and per-identity permissions), cryptography
  DDS:Crypto:AES-GCM-GMAC. Everything else (transport, discovery, per-topic QoS) is machine.xml's,
  byte for byte (tests/security/profile_check.sh checks it).
  Parameters, expanded by dozer's profile loader from the environment before parsing (an unset
  one is an error naming it):
    DOZER_LOCAL_ADDRESS      this computer's address on the link (the only interface used)
    DOZER_PEER_ADDRESS       the other computer's address on the link
    DOZER_SECURITY_DIR       the documents' directory, as deploy/security/dozer-security-setup
                             writes it, an absolute path (/etc/dozer/security on a machine)
    DOZER_SECURITY_IDENTITY  whose certificate, key and permissions this process uses: a
                             directory of DOZER_SECURITY_DIR (dozer-mapping, dozer-control, ...)
  The systemd units set them in /etc/default/dozer.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
    <profiles>
        <transport_descriptors>
            <transport_descriptor>
                <transport_id>dozer_udp_link</transport_id>
                <type>UDPv4</type>
                <interfaceWhiteList>
                    <address>${DOZER_LOCAL_ADDRESS}</address>
                    <address>127.0.0.1</address>
                </interfaceWhiteList>
                <maxMessageSize>65500</maxMessageSize>
                <maxInitialPeersRange>16</maxInitialPeersRange>
                <sendBufferSize>4194304</sendBufferSize>
                <receiveBufferSize>4194304</receiveBufferSize>
            </transport_descriptor>
        </transport_descriptors>

        <participant profile_name="dozer_participant" is_default_profile="true">
            <domainId>42</domainId>
            <rtps>
                <useBuiltinTransports>false</useBuiltinTransports>
                <userTransports>
                    <transport_id>dozer_udp_link</transport_id>
                </userTransports>
                <defaultUnicastLocatorList>
                    <locator><udpv4><address>${DOZER_LOCAL_ADDRESS}</address></udpv4></locator>
                </defaultUnicastLocatorList>
                <builtin>
                    <discovery_config>
                        <leaseDuration><sec>3</sec><nanosec>0</nanosec></leaseDuration>
                        <leaseAnnouncement><sec>1</sec><nanosec>0</nanosec></leaseAnnouncement>
                        <initialAnnouncements><count>5</count><period><sec>0</sec><nanosec>100000000</nanosec></period></initialAnnouncements>
                    </discovery_config>
                    <metatrafficUnicastLocatorList>
                        <locator><udpv4><address>${DOZER_LOCAL_ADDRESS}</address></udpv4></locator>
                    </metatrafficUnicastLocatorList>
                    <initialPeersList>
                        <locator><udpv4><address>${DOZER_PEER_ADDRESS}</address></udpv4></locator>
                        <locator><udpv4><address>${DOZER_LOCAL_ADDRESS}</address></udpv4></locator>
                    </initialPeersList>
                </builtin>
                <propertiesPolicy>
                    <properties>
                        <!-- Authentication: the identity CA signed every participant's certificate. -->
                        <property><name>dds.sec.auth.plugin</name><value>builtin.PKI-DH</value></property>
                        <property><name>dds.sec.auth.builtin.PKI-DH.identity_ca</name><value>file://${DOZER_SECURITY_DIR}/ca/identity_ca.pem</value></property>
                        <property><name>dds.sec.auth.builtin.PKI-DH.identity_certificate</name><value>file://${DOZER_SECURITY_DIR}/${DOZER_SECURITY_IDENTITY}/cert.pem</value></property>
                        <!-- Revoked identities (revoked by dozer-security-setup), read when the participant starts. -->
                        <property><name>dds.sec.auth.builtin.PKI-DH.identity_crl</name><value>file://${DOZER_SECURITY_DIR}/ca/identity_crl.pem</value></property>
                        <property><name>dds.sec.auth.builtin.PKI-DH.private_key</name><value>file://${DOZER_SECURITY_DIR}/${DOZER_SECURITY_IDENTITY}/key.pem</value></property>
                        <!-- Access control: governance and permissions signed by the permissions CA. -->
                        <property><name>dds.sec.access.plugin</name><value>builtin.Access-Permissions</value></property>
                        <property><name>dds.sec.access.builtin.Access-Permissions.permissions_ca</name><value>file://${DOZER_SECURITY_DIR}/ca/permissions_ca.pem</value></property>
                        <property><name>dds.sec.access.builtin.Access-Permissions.governance</name><value>file://${DOZER_SECURITY_DIR}/governance.p7s</value></property>
                        <property><name>dds.sec.access.builtin.Access-Permissions.permissions</name><value>file://${DOZER_SECURITY_DIR}/${DOZER_SECURITY_IDENTITY}/permissions.p7s</value></property>
                        <!-- Cryptography: AES-GCM (encrypt + authenticate) / GMAC as governance says. -->
                        <property><name>dds.sec.crypto.plugin</name><value>builtin.AES-GCM-GMAC</value></property>
                    </properties>
                </propertiesPolicy>
            </rtps>
        </participant>

        <!-- ===== Per-topic QoS (DESIGN §5). Writers and readers are created from these by name. ===== -->
        <!-- rt/dozer/lidar/points: best effort, volatile, depth 5 (matches ROS 2 sensor-data drivers) -->
        <data_writer profile_name="lidar_points">
            <topic><historyQos><kind>KEEP_LAST</kind><depth>5</depth></historyQos></topic>
            <qos>
                <reliability><kind>BEST_EFFORT</kind></reliability>
                <durability><kind>VOLATILE</kind></durability>
                <publishMode><kind>ASYNCHRONOUS</kind></publishMode>
            </qos>
        </data_writer>
        <data_reader profile_name="lidar_points">
            <topic><historyQos><kind>KEEP_LAST</kind><depth>5</depth></historyQos></topic>
            <qos>
                <reliability><kind>BEST_EFFORT</kind></reliability>
                <durability><kind>VOLATILE</kind></durability>
            </qos>
        </data_reader>
        <!-- rt/dozer/state/vehicle: best effort, depth 50 -->
        <data_writer profile_name="vehicle_state">
            <topic><historyQos><kind>KEEP_LAST</kind><depth>50</depth></historyQos></topic>
            <qos><reliability><kind>BEST_EFFORT</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
        </data_writer>
        <data_reader profile_name="vehicle_state">
            <topic><historyQos><kind>KEEP_LAST</kind><depth>50</depth></historyQos></topic>
            <qos><reliability><kind>BEST_EFFORT</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
        </data_reader>
        <!-- rt/dozer/map/tiles: reliable, transient-local, keep last 1 per key (tile ix, iy) -->
        <data_writer profile_name="map_tiles">
            <topic>
                <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
                <resourceLimitsQos>
                    <max_samples>16384</max_samples>
                    <max_instances>16384</max_instances>
                    <max_samples_per_instance>1</max_samples_per_instance>
                    <allocated_samples>64</allocated_samples>
                </resourceLimitsQos>
            </topic>
            <qos>
                <reliability><kind>RELIABLE</kind></reliability>
                <durability><kind>TRANSIENT_LOCAL</kind></durability>
                <publishMode><kind>ASYNCHRONOUS</kind></publishMode>
            </qos>
        </data_writer>
        <data_reader profile_name="map_tiles">
            <topic>
                <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
                <resourceLimitsQos>
                    <max_samples>16384</max_samples>
                    <max_instances>16384</max_instances>
                    <max_samples_per_instance>1</max_samples_per_instance>
                    <allocated_samples>64</allocated_samples>
                </resourceLimitsQos>
            </topic>
            <qos>
                <reliability><kind>RELIABLE</kind></reliability>
                <durability><kind>TRANSIENT_LOCAL</kind></durability>
            </qos>
        </data_reader>
        <!-- rt/dozer/reference/nominal_path: reliable, transient-local, depth 1, deadline 1.5 s;
             heartbeats every 0.05 s (default 3 s): the path is also control's obstacle signal
             (blind after modes.obstacle_max_blind, 5 s), so a path whose packets were lost is
             repaired before it is stale: a 1 Hz path has about 0.44 s between its send and
             max_age_path (1.5 s). At 30 % loss each repair round (heartbeat, ACKNACK, data)
             succeeds 34 % of the time: 0.1 s left the feedforward off 0-11 % of a lossy
             window, 0.05 s 0 % (docs/reliability.md) -->
        <data_writer profile_name="nominal_path">
            <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
            <qos>
                <reliability><kind>RELIABLE</kind></reliability>
                <durability><kind>TRANSIENT_LOCAL</kind></durability>
                <deadline><period><sec>1</sec><nanosec>500000000</nanosec></period></deadline>
            </qos>
            <times><heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod></times>
        </data_writer>
        <data_reader profile_name="nominal_path">
            <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
            <qos>
                <reliability><kind>RELIABLE</kind></reliability>
                <durability><kind>TRANSIENT_LOCAL</kind></durability>
                <deadline><period><sec>1</sec><nanosec>500000000</nanosec></period></deadline>
            </qos>
        </data_reader>
        <!-- rt/dozer/design/surface: reliable, transient-local, depth 1; up to 1.2 MB a sample
             (32768 vertices, 65536 faces): fragmented, so asynchronous (docs/design.md) -->
        <data_writer profile_name="design_surface">
            <topic>
                <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
                <resourceLimitsQos>
                    <max_samples>2</max_samples>
                    <max_instances>1</max_instances>
                    <max_samples_per_instance>2</max_samples_per_instance>
                    <allocated_samples>1</allocated_samples>
                </resourceLimitsQos>
            </topic>
            <qos>
                <reliability><kind>RELIABLE</kind></reliability>
                <durability><kind>TRANSIENT_LOCAL</kind></durability>
                <publishMode><kind>ASYNCHRONOUS</kind></publishMode>
            </qos>
        </data_writer>
        <data_reader profile_name="design_surface">
            <topic>
                <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
                <resourceLimitsQos>
                    <max_samples>2</max_samples>
                    <max_instances>1</max_instances>
                    <max_samples_per_instance>2</max_samples_per_instance>
                    <allocated_samples>1</allocated_samples>
                </resourceLimitsQos>
            </topic>
            <qos>
                <reliability><kind>RELIABLE</kind></reliability>
                <durability><kind>TRANSIENT_LOCAL</kind></durability>
            </qos>
        </data_reader>
        <!-- rt/dozer/control/status: best effort -->
        <data_writer profile_name="control_status">
            <topic><historyQos><kind>KEEP_LAST</kind><depth>10</depth></historyQos></topic>
            <qos><reliability><kind>BEST_EFFORT</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
        </data_writer>
        <data_reader profile_name="control_status">
            <topic><historyQos><kind>KEEP_LAST</kind><depth>100</depth></historyQos></topic>
            <qos><reliability><kind>BEST_EFFORT</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
        </data_reader>
        <!-- rt/dozer/operator/command: reliable, transient-local; heartbeats every 0.5 s (default 3 s),
             so a command whose packets were lost (a socket buffer full of lidar frames) is repaired
             within half a second -->
        <data_writer profile_name="operator_command">
            <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
            <qos><reliability><kind>RELIABLE</kind></reliability><durability><kind>TRANSIENT_LOCAL</kind></durability></qos>
            <times><heartbeatPeriod><sec>0</sec><nanosec>500000000</nanosec></heartbeatPeriod></times>
        </data_writer>
        <data_reader profile_name="operator_command">
            <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
            <qos><reliability><kind>RELIABLE</kind></reliability><durability><kind>TRANSIENT_LOCAL</kind></durability></qos>
        </data_reader>
        <!-- rt/dozer/health: best effort; liveliness lease 1 s, MANUAL_BY_TOPIC: each service asserts
             it every 0.25 s (and with every sample). AUTOMATIC would be per participant in the DDS
             spec, but Fast DDS 2.9.1 lets a reader's own AUTOMATIC writers keep remote ones alive
             (fixed upstream after 2.9), so a killed peer would only be noticed at the 3 s
             participant lease. -->
        <data_writer profile_name="health">
            <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
            <qos>
                <reliability><kind>BEST_EFFORT</kind></reliability>
                <durability><kind>VOLATILE</kind></durability>
                <liveliness>
                    <kind>MANUAL_BY_TOPIC</kind>
                    <lease_duration><sec>1</sec><nanosec>0</nanosec></lease_duration>
                </liveliness>
            </qos>
        </data_writer>
        <data_reader profile_name="health">
            <topic><historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos></topic>
            <qos>
                <reliability><kind>BEST_EFFORT</kind></reliability>
                <durability><kind>VOLATILE</kind></durability>
                <liveliness>
                    <kind>MANUAL_BY_TOPIC</kind>
                    <lease_duration><sec>1</sec><nanosec>0</nanosec></lease_duration>
                </liveliness>
            </qos>
        </data_reader>
        <!-- dozer-viz's standard types for viewers (rt/tf, rt/diagnostics, rt/dozer/viz/*):
             reliable keep-last 1, volatile (a late viewer gets the next sample, within 1 s). -->
        <data_writer profile_name="viz">
            <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
            <qos><reliability><kind>RELIABLE</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
        </data_writer>
        <data_reader profile_name="viz">
            <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
            <qos><reliability><kind>RELIABLE</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
        </data_reader>
        <!-- Tools (dozer-spy): a reader that matches every writer above. Instances as many as a
             map_tiles writer has (the default max_instances is 10: a reliable reader that refuses
             an instance never acknowledges it, and delivers nothing after it; docs/spy.md). -->
        <data_reader profile_name="spy">
            <topic>
                <historyQos><kind>KEEP_LAST</kind><depth>100</depth></historyQos>
                <resourceLimitsQos>
                    <max_samples>1638400</max_samples>
                    <max_instances>16384</max_instances>
                    <max_samples_per_instance>100</max_samples_per_instance>
                    <allocated_samples>64</allocated_samples>
                </resourceLimitsQos>
            </topic>
            <qos><reliability><kind>BEST_EFFORT</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
        </data_reader>
    </profiles>
</dds>
