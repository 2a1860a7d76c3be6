# dozer::time — header-only: the one "no sample yet" time stamp (kNever) and ages against it.
dozer_add_library(NAME time
  TESTS test/never_test.cpp)
