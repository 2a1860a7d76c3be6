dozer_add_executable(NAME dozer-control SOURCES main.cpp DEPS dozer::service COMPONENT control)
