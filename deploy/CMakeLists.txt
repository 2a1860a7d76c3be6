# Deployment files: Fast DDS profiles, systemd units, service user, defaults and configs.
install(FILES fastdds/loopback.xml fastdds/machine.xml DESTINATION share/dozer/fastdds COMPONENT common)
install(FILES systemd/dozer-mapping.service DESTINATION lib/systemd/system COMPONENT mapping)
install(FILES systemd/dozer-control.service DESTINATION lib/systemd/system COMPONENT control)
install(FILES systemd/dozer.sysusers DESTINATION lib/sysusers.d RENAME dozer.conf COMPONENT common)
install(FILES systemd/dozer.default DESTINATION share/dozer/default RENAME dozer COMPONENT common)
install(FILES ${PROJECT_SOURCE_DIR}/config/mapping.yaml DESTINATION share/dozer/config COMPONENT mapping)
install(FILES ${PROJECT_SOURCE_DIR}/config/control.yaml DESTINATION share/dozer/config COMPONENT control)
