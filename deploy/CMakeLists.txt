# Deployment files: systemd units, Fast DDS profiles and default config, installed by packages.
install(FILES fastdds/loopback.xml fastdds/machine.xml DESTINATION share/dozer/fastdds COMPONENT common)
