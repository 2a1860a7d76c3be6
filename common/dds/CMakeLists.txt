dozer_add_library(NAME dds
  SOURCES src/profile.cpp src/participant.cpp src/endpoint.cpp src/wait_loop.cpp src/signals.cpp
  DEPS dozer::idl fastrtps Threads::Threads
  TESTS test/dds_test.cpp test/malformed_sample_test.cpp)
