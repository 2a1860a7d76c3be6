// dozer-spy against the running services: it lists both participants and the Health topic,
// and echoes Health samples as JSON lines (decoded from the writers' type information).
#include <gtest/gtest.h>

#include <iostream>
#include <set>

#include "dozer_itest.hpp"
#include "json.hpp"

namespace dozer::itest {
namespace {

using std::chrono::milliseconds;

class Spy : public testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(mapping_.wait_for_line(peer_seen(kControl.name), milliseconds(3000)));
    ASSERT_TRUE(control_.wait_for_line(peer_seen(kMapping.name), milliseconds(3000)));
  }
  NetNamespace ns_{"spy"};
  Process mapping_{"mapping", service_command(kMapping), in_namespace(ns_)};
  Process control_{"control", service_command(kControl), in_namespace(ns_)};
};

TEST_F(Spy, ListShowsBothServicesAndTheHealthTopic) {
  Process spy("spy", {binary("dozer-spy"), "list", "--wait", "2"}, in_namespace(ns_));
  const auto st = spy.wait_exit(milliseconds(10000));
  ASSERT_TRUE(st.has_value()) << "dozer-spy list --wait 2 did not end within 10 s";
  EXPECT_TRUE(st->exited && st->exit_code == 0) << st->describe();
  spy.wait_drained(milliseconds(1000));
  const std::string out = spy.text(Stream::kStdout);
  EXPECT_NE(out.find("dozer-mapping"), std::string::npos) << out;
  EXPECT_NE(out.find("dozer-control"), std::string::npos) << out;
  EXPECT_NE(out.find("rt/dozer/health"), std::string::npos) << out;
  EXPECT_NE(out.find("dozer_msgs::msg::dds_::Health_"), std::string::npos) << out;
}

TEST_F(Spy, EchoPrintsHealthOfBothServicesAsJsonLines) {
  // 2 Hz from each service: 8 samples take about 2 s.
  Process spy("spy", {binary("dozer-spy"), "echo", "rt/dozer/health", "--count", "8", "--timeout", "6"},
              in_namespace(ns_));
  const auto st = spy.wait_exit(milliseconds(12000));
  ASSERT_TRUE(st.has_value()) << "dozer-spy echo did not end within 12 s";
  EXPECT_TRUE(st->exited && st->exit_code == 0) << st->describe();
  spy.wait_drained(milliseconds(1000));

  std::set<std::string> services;
  int samples = 0;
  for (const auto& line : spy.lines()) {
    if (line.stream != Stream::kStdout || line.text.empty()) {
      continue;
    }
    std::string error;
    const auto v = parse_json(line.text, &error);
    ASSERT_TRUE(v.has_value()) << "not JSON (" << error << "): " << line.text;
    // A line is a sample; its top-level "service" is the writer's name (peers[] nest theirs).
    const JsonValue* sample = v->find("data") != nullptr ? v->find("data") : &*v;
    const JsonValue* service = sample->find("service");
    ASSERT_NE(service, nullptr) << "no top-level service field: " << line.text;
    ASSERT_EQ(service->kind, JsonValue::Kind::kString) << line.text;
    services.insert(service->string);
    ++samples;
    const JsonValue* pid = sample->find("pid");
    ASSERT_NE(pid, nullptr) << line.text;
    EXPECT_GT(pid->number, 0.0) << line.text;
  }
  EXPECT_EQ(samples, 8);
  EXPECT_EQ(services, (std::set<std::string>{"dozer-control", "dozer-mapping"}));
}

}  // namespace
}  // namespace dozer::itest
