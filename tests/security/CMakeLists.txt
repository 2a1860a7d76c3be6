# Issue 13 items 1–2 (ctest label `security`): DDS Security on the two-computer link
# (deploy/fastdds/machine-secure.xml, documents from deploy/security/dozer-security-setup, made at
# test time in a temporary directory), attacked from the other side of a veth pair. Needs root,
# iproute2 and openssl (the harness of tests/integration). docs/security.md.

# A second program on the link that forges commands, tiles and paths, or listens for them.
add_executable(security_probe security_probe.cpp)
target_link_libraries(security_probe PRIVATE dozer::dds dozer::idl)
set_target_properties(security_probe PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
dozer_warnings(security_probe)

add_library(dozer_security_test_env STATIC security_env.cpp)
target_include_directories(dozer_security_test_env PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                           ${PROJECT_SOURCE_DIR}/tests/integration)
target_compile_definitions(dozer_security_test_env PRIVATE DOZER_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           DOZER_BINARY_DIR="${PROJECT_BINARY_DIR}")
target_link_libraries(dozer_security_test_env PUBLIC dozer_itest_harness)
dozer_warnings(dozer_security_test_env)

# machine-secure.xml is machine.xml plus the security properties, nothing else (no drift).
add_test(NAME security_profile_check
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/profile_check.sh ${PROJECT_SOURCE_DIR}/deploy/fastdds)
set_tests_properties(security_profile_check PROPERTIES LABELS security TIMEOUT 30)
# The provisioning script: documents verify against their CAs, a second run changes nothing.
add_test(NAME security_setup_script
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/setup_script_test.sh ${PROJECT_SOURCE_DIR}/deploy/security/dozer-security-setup)
set_tests_properties(security_setup_script PROPERTIES LABELS security TIMEOUT 60)

if(TARGET dozer-control AND TARGET dozer-spy)
  # Attackers against dozer-control, secure and unsecured link (≈ 25 s each).
  dozer_add_test(NAME security_attack_test
    SOURCES attack_test.cpp
    DEPS dozer_security_test_env
    LABELS security
    TIMEOUT 120)
  add_dependencies(security_attack_test security_probe dozer-control dozer-spy)
endif()
if(TARGET dozer-sim AND TARGET dozer-control AND TARGET dozer-mapping AND TARGET dozer-spy)
  # The real-time closed loop twice (unsecured, secure) on a 15 m pass (≈ 100 s; a second pair
  # when the first disagrees, ≈ 200 s): RUN_SERIAL, as the distributed acceptance test, so the
  # CPU figures are not another test's.
  dozer_add_test(NAME security_closed_loop_test
    SOURCES closed_loop_test.cpp
    DEPS dozer::closedloop dozer_security_test_env
    LABELS security
    TIMEOUT 420
    RUN_SERIAL)
  add_dependencies(security_closed_loop_test dozer-mapping dozer-control dozer-sim dozer-spy)
endif()
