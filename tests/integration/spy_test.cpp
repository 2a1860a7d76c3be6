// dozer-spy against the running services: it lists both participants and the Health topic,
// and echoes Health samples as JSON lines (decoded from the writers' type information).
#include <gtest/gtest.h>

#include <iostream>
#include <regex>
#include <thread>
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

TEST_F(Spy, MetricsServesBothServicesHealthInPrometheusText) {
  Process spy("spy", {binary("dozer-spy"), "metrics", "--listen", "127.0.0.1:9464", "--duration", "20"},
              in_namespace(ns_));
  ASSERT_TRUE(spy.wait_for_line(std::regex("http://127.0.0.1:9464/metrics"), milliseconds(5000)))
      << spy.text();
  // Scraped from inside the namespace, as a Prometheus on the same computer would; Health is
  // 2 Hz, so within 3 s both services are in the table.
  std::this_thread::sleep_for(milliseconds(3000));
  Process scrape("scrape",
                 {"python3", "-c",
                  "import urllib.request, sys; r = urllib.request.urlopen('http://127.0.0.1:9464/metrics', timeout=5); "
                  "sys.stdout.write(r.headers['Content-Type'] + '\\n' + r.read().decode())"},
                 in_namespace(ns_));
  const auto st = scrape.wait_exit(milliseconds(10000));
  ASSERT_TRUE(st.has_value());
  EXPECT_TRUE(st->exited && st->exit_code == 0) << st->describe() << scrape.text();
  scrape.wait_drained(milliseconds(1000));
  const std::string out = scrape.text(Stream::kStdout);
  EXPECT_NE(out.find("text/plain; version=0.0.4"), std::string::npos) << out;
  for (const char* service : {"dozer-mapping", "dozer-control"}) {
    EXPECT_TRUE(std::regex_search(out, std::regex(std::string("dozer_up\\{service=\"") + service + "\",host=\"[^\"]*\"\\} 1")))
        << service << "\n" << out;
  }
  // A counter only dozer-control has, and one every service shell has.
  EXPECT_TRUE(std::regex_search(out, std::regex("dozer_cycles_total\\{service=\"dozer-control\",[^}]*\\} [0-9]+")))
      << out;
  EXPECT_NE(out.find("# TYPE dozer_cycles_total counter"), std::string::npos) << out;
  spy.stop();
}

}  // namespace
}  // namespace dozer::itest
