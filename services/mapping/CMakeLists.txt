dozer_add_executable(NAME dozer-mapping SOURCES main.cpp DEPS dozer::service COMPONENT mapping)
