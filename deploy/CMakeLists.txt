# Deployment files and their install rules, one install() component per Debian package
# (common/cmake/Packaging.cmake; `make package`): Fast DDS profiles, systemd units, the service
# user, the default environment and the shipped configs. Binaries are installed by
# dozer_add_executable(... COMPONENT mapping|control|tools).
#
# Installed layout (prefix /usr):
#   /usr/bin/dozer-*                               binaries
#   /etc/dozer/{mapping,control,sim,viz}.yaml      default configs (conffiles; DOZER_SYSCONFDIR)
#   /etc/dozer/machine/*.yaml                      machine descriptions the services read (conffiles)
#   /etc/default/dozer                             units' environment (profile, link addresses)
#   /usr/share/dozer/fastdds/{loopback,machine,machine-secure}.xml
#   /usr/sbin/dozer-security-setup                 DDS Security provisioning (docs/security.md)
#   /etc/dozer/security/                           its documents on a machine (empty as shipped;
#                                                  /etc/default/dozer: DOZER_SECURITY_DIR)
#   /usr/share/dozer/config/{machine,scenarios}/   simulator data (dozer-tools; the plant's machine)
#   /usr/share/dozer/can/dozer.dbc                 CAN database (reference for CAN tools)
#   /lib/systemd/system/*.service                  units
#   /usr/lib/sysusers.d/dozer.conf                 the `dozer` user
#   /usr/share/doc/dozer-common/{operations,security}.md
if(NOT DEFINED DOZER_SYSCONFDIR)
  set(DOZER_SYSCONFDIR "/etc/dozer" CACHE PATH "Installed system config directory of dozer")
endif()
set(DOZER_SYSTEMD_UNITDIR "/lib/systemd/system" CACHE PATH "systemd system unit directory")
set(cfg ${PROJECT_SOURCE_DIR}/config)

# dozer-common
install(FILES fastdds/loopback.xml fastdds/machine.xml fastdds/machine-secure.xml
        DESTINATION share/dozer/fastdds COMPONENT common)
# DDS Security: the provisioning script and the (empty) directory its documents go to; the
# package ships no key or certificate — each machine gets its own (docs/security.md).
install(PROGRAMS security/dozer-security-setup DESTINATION sbin COMPONENT common)
install(DIRECTORY DESTINATION ${DOZER_SYSCONFDIR}/security COMPONENT common)
install(FILES ${PROJECT_SOURCE_DIR}/docs/security.md DESTINATION share/doc/dozer-common COMPONENT common)
install(FILES systemd/dozer.sysusers DESTINATION lib/sysusers.d RENAME dozer.conf COMPONENT common)
install(FILES systemd/dozer.default DESTINATION /etc/default RENAME dozer COMPONENT common)
install(FILES ${cfg}/can/dozer.dbc DESTINATION share/dozer/can COMPONENT common)
install(FILES ${PROJECT_SOURCE_DIR}/docs/operations.md DESTINATION share/doc/dozer-common COMPONENT common)
# The machine description (config/machine/*.yaml), read by dozer-control and dozer-mapping through
# `machine: config/machine/<name>.yaml` (found as /etc/dozer/machine/<name>.yaml, dozer/service/paths.hpp).
install(DIRECTORY ${cfg}/machine DESTINATION ${DOZER_SYSCONFDIR} COMPONENT common FILES_MATCHING PATTERN "*.yaml")

# dozer-mapping
install(FILES systemd/dozer-mapping.service DESTINATION ${DOZER_SYSTEMD_UNITDIR} COMPONENT mapping)
install(FILES ${cfg}/mapping.yaml DESTINATION ${DOZER_SYSCONFDIR} COMPONENT mapping)

# dozer-control
install(FILES systemd/dozer-control.service systemd/dozer-can@.service
        DESTINATION ${DOZER_SYSTEMD_UNITDIR} COMPONENT control)
install(FILES ${cfg}/control.yaml DESTINATION ${DOZER_SYSCONFDIR} COMPONENT control)

# dozer-tools
install(FILES ${cfg}/sim.yaml ${cfg}/viz.yaml DESTINATION ${DOZER_SYSCONFDIR} COMPONENT tools)
install(FILES foxglove/dozer-layout.json DESTINATION share/dozer/foxglove COMPONENT tools)
install(DIRECTORY ${cfg}/scenarios ${cfg}/machine DESTINATION share/dozer/config COMPONENT tools
        FILES_MATCHING PATTERN "*.yaml")

# Package test: cpack into a temp dir, then dpkg-deb -c/-I/-x checks of contents, control
# fields, maintainer scripts and the paths the units reference. Needs the binaries built.
find_program(DOZER_DPKG_DEB dpkg-deb)
if(DOZER_DPKG_DEB)
  set(binaries "")
  foreach(exe dozer-mapping dozer-control dozer-spy dozer-sim dozer-report dozer-viz)
    if(TARGET ${exe})
      list(APPEND binaries ${exe})
    endif()
  endforeach()
  list(JOIN binaries "," binaries)
  add_test(NAME deploy_packages
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test/package_test.sh
                   ${PROJECT_BINARY_DIR} ${CMAKE_CPACK_COMMAND} ${binaries})
  set_tests_properties(deploy_packages PROPERTIES LABELS deploy TIMEOUT 120)
endif()
