# Debian packages of dozer, built by CPack (`make package`, docs/operations.md):
#   dozer-common   Fast DDS profiles, the `dozer` system user (sysusers.d), /etc/default/dozer,
#                  /etc/dozer/machine/*.yaml (the machine description both services read),
#                  the CAN database and docs/operations.md (architecture all)
#   dozer-mapping  dozer-mapping, /etc/dozer/mapping.yaml, dozer-mapping.service
#   dozer-control  dozer-control, /etc/dozer/control.yaml, dozer-control.service, dozer-can@.service
#   dozer-tools    dozer-spy, dozer-sim, dozer-report and any other executable of COMPONENT tools, sim.yaml,
#                  the scenarios and machine parameters
# One package per install() component (deploy/CMakeLists.txt, dozer_add_executable COMPONENT).
# Prefix /usr; /etc/dozer (DOZER_SYSCONFDIR), /etc/default and /lib/systemd/system are absolute
# install destinations, which the DEB generator stages under its own DESTDIR.
include_guard(GLOBAL)

set(CPACK_GENERATOR "DEB")
set(CPACK_PACKAGE_NAME "dozer")
set(CPACK_PACKAGE_VENDOR "dozer")
set(CPACK_PACKAGE_CONTACT "dozer developers <dozer@localhost>")
set(CPACK_PACKAGE_VERSION "${PROJECT_VERSION}")
# Empty: each package's first description line is its own synopsis (CPackDeb would otherwise
# put the project description above every package's text).
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "")
set(CPACK_PACKAGING_INSTALL_PREFIX "/usr")
set(CPACK_STRIP_FILES ON)

set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_GROUPING IGNORE)
set(CPACK_COMPONENTS_ALL common mapping control tools)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # <name>_<version>-<release>_<arch>.deb
set(CPACK_DEBIAN_PACKAGE_RELEASE 1)
set(CPACK_DEBIAN_PACKAGE_SECTION "misc")
set(CPACK_DEBIAN_PACKAGE_PRIORITY "optional")
# Runtime library dependencies from the binaries (dpkg-shlibdeps, in dpkg-dev).
find_program(DOZER_DPKG_SHLIBDEPS dpkg-shlibdeps)
if(DOZER_DPKG_SHLIBDEPS)
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
else()
  message(STATUS "dpkg-shlibdeps not found (package dpkg-dev): Debian packages get no library dependencies")
endif()
# Maintainer scripts installed with mode 0755, control files 0644.
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)

set(dozer_deb_version "${PROJECT_VERSION}-${CPACK_DEBIAN_PACKAGE_RELEASE}")
set(dozer_debian_dir "${PROJECT_SOURCE_DIR}/deploy/debian")
set(dozer_debian_gen "${PROJECT_BINARY_DIR}/deploy/debian")

# conffiles: every file a package installs under /etc, so dpkg keeps the operator's edits.
function(dozer_deb_conffiles component)
  file(MAKE_DIRECTORY "${dozer_debian_gen}/${component}")
  list(JOIN ARGN "\n" lines)
  file(WRITE "${dozer_debian_gen}/${component}/conffiles" "${lines}\n")
endfunction()

# Maintainer scripts of a service package from deploy/debian/service/*.in (@DOZER_UNITS@).
function(dozer_deb_service_scripts component)
  list(JOIN ARGN " " DOZER_UNITS)
  foreach(script postinst prerm postrm)
    configure_file("${dozer_debian_dir}/service/${script}.in"
                   "${dozer_debian_gen}/${component}/${script}" @ONLY)
  endforeach()
endfunction()

# dozer-common
set(CPACK_DEBIAN_COMMON_PACKAGE_NAME "dozer-common")
set(CPACK_DEBIAN_COMMON_PACKAGE_ARCHITECTURE "all")
set(CPACK_DEBIAN_COMMON_PACKAGE_DEPENDS "passwd")
set(CPACK_DEBIAN_COMMON_PACKAGE_RECOMMENDS "systemd, chrony | linuxptp, iproute2, openssl")
set(CPACK_COMPONENT_COMMON_DESCRIPTION
    "dozer automatic blade control: shared files\nFast DDS profiles (loopback, two-computer, two-computer with DDS Security and its\nprovisioning script dozer-security-setup), the dozer system user,\n/etc/default/dozer, the machine descriptions in /etc/dozer/machine and the operations guide.")
# The machine descriptions both services read (`machine:` in control.yaml and mapping.yaml).
file(GLOB dozer_machine_files RELATIVE "${PROJECT_SOURCE_DIR}/config/machine" "${PROJECT_SOURCE_DIR}/config/machine/*.yaml")
list(TRANSFORM dozer_machine_files PREPEND "${DOZER_SYSCONFDIR}/machine/")
dozer_deb_conffiles(common "/etc/default/dozer" ${dozer_machine_files})
set(CPACK_DEBIAN_COMMON_PACKAGE_CONTROL_EXTRA
    "${dozer_debian_dir}/common/postinst;${dozer_debian_gen}/common/conffiles")

# dozer-mapping
set(CPACK_DEBIAN_MAPPING_PACKAGE_NAME "dozer-mapping")
set(CPACK_DEBIAN_MAPPING_PACKAGE_DEPENDS "dozer-common (= ${dozer_deb_version})")
set(CPACK_COMPONENT_MAPPING_DESCRIPTION
    "dozer terrain mapping service (perception computer)\nLidar point clouds to a Bayesian elevation map and the nominal blade path,\npublished over Fast DDS; systemd unit dozer-mapping.service.")
dozer_deb_conffiles(mapping "${DOZER_SYSCONFDIR}/mapping.yaml")
dozer_deb_service_scripts(mapping dozer-mapping.service)
set(CPACK_DEBIAN_MAPPING_PACKAGE_CONTROL_EXTRA
    "${dozer_debian_gen}/mapping/postinst;${dozer_debian_gen}/mapping/prerm;${dozer_debian_gen}/mapping/postrm;${dozer_debian_gen}/mapping/conffiles")

# dozer-control
set(CPACK_DEBIAN_CONTROL_PACKAGE_NAME "dozer-control")
set(CPACK_DEBIAN_CONTROL_PACKAGE_DEPENDS "dozer-common (= ${dozer_deb_version})")
set(CPACK_COMPONENT_CONTROL_DESCRIPTION
    "dozer blade control service (real-time box)\nEKF localisation, adaptive load filter, blade controller and CAN valve\noutput in a 5 ms SCHED_FIFO loop; systemd units dozer-control.service and\ndozer-can@.service.")
dozer_deb_conffiles(control "${DOZER_SYSCONFDIR}/control.yaml")
dozer_deb_service_scripts(control dozer-control.service)
set(CPACK_DEBIAN_CONTROL_PACKAGE_CONTROL_EXTRA
    "${dozer_debian_gen}/control/postinst;${dozer_debian_gen}/control/prerm;${dozer_debian_gen}/control/postrm;${dozer_debian_gen}/control/conffiles")

# dozer-tools
set(CPACK_DEBIAN_TOOLS_PACKAGE_NAME "dozer-tools")
set(CPACK_DEBIAN_TOOLS_PACKAGE_DEPENDS "dozer-common (= ${dozer_deb_version})")
set(CPACK_DEBIAN_TOOLS_PACKAGE_RECOMMENDS "gnuplot-nox")  # dozer-report draws with gnuplot
set(CPACK_COMPONENT_TOOLS_DESCRIPTION
    "dozer tools: DDS spy, simulator and run report\ndozer-spy (list, echo, rate of the DDS topics), dozer-sim (the simulated\ndozer speaking the same CAN, NMEA and DDS protocols) with its scenarios,\nand dozer-report (summary and figures of a recorded run).")
dozer_deb_conffiles(tools "${DOZER_SYSCONFDIR}/sim.yaml")
set(CPACK_DEBIAN_TOOLS_PACKAGE_CONTROL_EXTRA "${dozer_debian_gen}/tools/conffiles")

include(CPack)
