// The fault matrix's record format: what record() writes parses back with the same fields.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "fault_report.hpp"
#include "json.hpp"

namespace dozer::faults {
namespace {

TEST(FaultReport, RecordWritesOneParsableFilePerCase) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("dozer_fault_report_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  ::setenv("DOZER_FAULT_REPORT_DIR", dir.c_str(), 1);
  FaultCase c;
  c.id = "test.quote\"d";
  c.group = "Test";
  c.fault = "a | b\nc";
  c.detected = true;
  c.t_detect_ms = 12.34;
  c.mode = "FAULT";
  record(c);
  ::unsetenv("DOZER_FAULT_REPORT_DIR");
  std::ifstream in(dir / "test.quote\"d.json");
  ASSERT_TRUE(in.good());
  std::stringstream s;
  s << in.rdbuf();
  std::string error;
  const auto v = itest::parse_json(s.str(), &error);
  ASSERT_TRUE(v.has_value()) << error << ": " << s.str();
  EXPECT_EQ(v->find("id")->string, "test.quote\"d");
  EXPECT_EQ(v->find("fault")->string, "a | b\\u000ac");  // \u escapes are kept literally by the reader
  EXPECT_TRUE(v->find("detected")->boolean);
  EXPECT_DOUBLE_EQ(v->find("t_detect_ms")->number, 12.3);
  EXPECT_EQ(v->find("t_neutral_ms")->kind, itest::JsonValue::Kind::kNull);
  EXPECT_FALSE(v->find("self_engaged")->boolean);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dozer::faults
