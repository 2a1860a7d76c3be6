# Each subfolder with a CMakeLists.txt is added in name order, integration first: its harness
# (dozer_itest_harness) serves faults and the other suites.
dozer_add_subdirectories(FIRST integration)
