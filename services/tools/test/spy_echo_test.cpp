// End to end: spy_test_publisher (a separate process) publishes every dozer type and, unlike
// dozer's own writers (docs/interop.md), announces type information — as a foreign Fast DDS
// writer may. The spy library discovers it, fetches the TypeObjects over TypeLookup and decodes
// each topic field by field: a type a writer announces wins over the spy's compiled-in copy
// (Session::resolve), so this still exercises the TypeLookup path although dozer's types are now
// compiled into the spy too. Also the dozer-spy CLI's exit codes.
#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include "dozer/dds/test_support.hpp"
#include "dozer/spy/commands.hpp"
#include "dozer/spy/session.hpp"
#include "samples.hpp"

extern char** environ;

namespace dozer::spy {
namespace {

using ::testing::HasSubstr;

// A child process started from argv; killed (SIGTERM, then SIGKILL) and reaped by PID on scope exit.
class Child {
 public:
  explicit Child(std::vector<std::string> args) {
    int fds[2];
    if (pipe(fds) != 0) return;
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
    posix_spawn_file_actions_addclose(&actions, fds[0]);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
    close(fds[1]);
    out_ = fds[0];
  }
  ~Child() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      for (int i = 0; i < 50 && waitpid(pid_, nullptr, WNOHANG) == 0; ++i) usleep(100000);
      if (waitpid(pid_, nullptr, WNOHANG) == 0) {
        kill(pid_, SIGKILL);
        waitpid(pid_, nullptr, 0);
      }
    }
    if (out_ >= 0) close(out_);
  }
  // Reads stdout until a line equal to `line` (true) or EOF / timeout (false).
  bool wait_for_line(const std::string& line, int timeout_ms) {
    std::string buffer;
    pollfd p{out_, POLLIN, 0};
    while (poll(&p, 1, timeout_ms) > 0) {
      char c;
      if (read(out_, &c, 1) != 1) return false;
      if (c == '\n') {
        if (buffer == line) return true;
        buffer.clear();
      } else {
        buffer += c;
      }
    }
    return false;
  }
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  int out_ = -1;
};

// Runs a command line, returns (exit code, stdout).
std::pair<int, std::string> run(const std::string& command) {
  std::string out;
  FILE* f = popen((command + " 2>/dev/null").c_str(), "r");
  if (f == nullptr) return {-1, {}};
  char buf[4096];
  while (std::size_t n = fread(buf, 1, sizeof buf, f)) out.append(buf, n);
  const int status = pclose(f);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

class SpyEcho : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // A domain this process holds alone: ctest runs each of these tests as its own process, each
    // with its own publisher, and on one shared domain the rate test counted two 10 Hz writers.
    publisher_ = new Child({SPY_TEST_PUBLISHER, "120", std::to_string(dozer::dds::testing::test_domain())});
    ASSERT_GT(publisher_->pid(), 0);
    ASSERT_TRUE(publisher_->wait_for_line("ready", 20000));
    SessionOptions options;
    options.domain = dozer::dds::testing::test_domain();
    session_ = new Session(options);
  }
  static void TearDownTestSuite() {
    delete session_;
    delete publisher_;
  }

  // The `data` object of the first sample echoed on `topic`.
  static std::string echo_data(const std::string& topic) {
    EchoOptions options;
    options.count = 1;
    options.timeout = std::chrono::seconds(15);
    std::ostringstream out;
    std::ostringstream err;
    EXPECT_EQ(run_echo(*session_, topic, options, out, err), 0) << err.str();
    const std::string line = out.str();
    EXPECT_THAT(line, HasSubstr("{\"_topic\":\"" + topic + "\",\"_type\":\""));
    EXPECT_THAT(line, HasSubstr("\"_stamp_ns\":"));
    const auto at = line.find(",\"data\":");
    if (at == std::string::npos || line.size() < at + 10) return line;
    return line.substr(at + 8, line.size() - at - 8 - 2);  // drop the closing "}\n"
  }

  static Child* publisher_;
  static Session* session_;
};

Child* SpyEcho::publisher_ = nullptr;
Session* SpyEcho::session_ = nullptr;

TEST_F(SpyEcho, Health) { EXPECT_EQ(echo_data("rt/dozer/health"), test::kJson_health); }
TEST_F(SpyEcho, VehicleState) {
  EXPECT_EQ(echo_data("rt/dozer/state/vehicle"), test::kJson_vehicle_state);
}
TEST_F(SpyEcho, MapTile) { EXPECT_EQ(echo_data("rt/dozer/map/tiles"), test::kJson_map_tile); }
TEST_F(SpyEcho, NominalPath) {
  EXPECT_EQ(echo_data("rt/dozer/reference/nominal_path"), test::kJson_nominal_path);
}
TEST_F(SpyEcho, ControlStatus) {
  EXPECT_EQ(echo_data("rt/dozer/control/status"), test::kJson_control_status);
}
TEST_F(SpyEcho, OperatorCommand) {
  EXPECT_EQ(echo_data("rt/dozer/operator/command"), test::kJson_operator_command);
}
TEST_F(SpyEcho, PointCloud2) {
  EXPECT_EQ(echo_data("rt/dozer/lidar/points"), test::kJson_point_cloud);
}

TEST_F(SpyEcho, ListShowsThePublisherAndItsTopicsWithRosTypeNames) {
  std::ostringstream out;
  EXPECT_EQ(run_list(*session_, std::chrono::milliseconds(500), false, out), 0);
  const std::string text = out.str();
  EXPECT_THAT(text, HasSubstr("spy-test-publisher"));
  EXPECT_THAT(text, HasSubstr("pid " + std::to_string(publisher_->pid())));
  EXPECT_THAT(text, HasSubstr("dozer_msgs::msg::dds_::Health_"));
  EXPECT_THAT(text, HasSubstr("sensor_msgs::msg::dds_::PointCloud2_"));
  EXPECT_THAT(text, HasSubstr("type announced"));
}

TEST_F(SpyEcho, RateOfThe10HzPublisher) {
  std::ostringstream out;
  std::ostringstream err;
  EXPECT_EQ(run_rate(*session_, {"rt/dozer/health"}, std::chrono::seconds(2), out, err), 0);
  // "rt/dozer/health   <rate> Hz  <n> samples": 10 Hz publisher, best-effort loopback.
  std::istringstream line(out.str());
  std::string topic;
  double hz = 0;
  line >> topic >> hz;
  EXPECT_EQ(topic, "rt/dozer/health");
  EXPECT_GT(hz, 5.0);
  EXPECT_LT(hz, 15.0);
}

TEST_F(SpyEcho, CliEchoTwoHealthSamples) {
  const auto [code, out] = run(std::string(DOZER_SPY_EXE) + " --domain " +
                               std::to_string(dozer::dds::testing::test_domain()) +
                               " echo rt/dozer/health --count 2");
  EXPECT_EQ(code, 0);
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 2);
  EXPECT_THAT(out, HasSubstr("\"service\":\"dozer-control\""));
}

// Regression (echo of rt/dozer/map/tiles stalled after ~10 samples): a spy started after the
// writer has changed its tiles many times keeps receiving them. The publisher is a separate
// process (Fast DDS sends no key hash with samples between processes unless the reader asks for
// inline QoS; in one process the instance would come along) on a domain of its own.
TEST(SpyEchoKeyed, LateEchoOfMapTilesKeepsReceivingChangedTilesAtThePublishRate) {
  const int domain = dozer::dds::testing::test_domain();
  Child publisher({SPY_TEST_PUBLISHER, "60", std::to_string(domain), "tiles"});
  ASSERT_GT(publisher.pid(), 0);
  ASSERT_TRUE(publisher.wait_for_line("ready", 20000));
  std::this_thread::sleep_for(std::chrono::seconds(1));  // ≈ 40 changed tiles before the spy joins
  SessionOptions session_options;
  session_options.domain = domain;
  session_options.name = "spy-keyed-test";
  Session session(session_options);
  EchoOptions options;
  constexpr int kHistory = 16;  // the writer's 16 tiles, transient-local
  constexpr int kLive = 200;    // 5 s of changed tiles at 40 tiles/s
  options.count = kHistory + kLive;
  options.timeout = std::chrono::seconds(20);
  options.json.max_inline_bytes = 16;
  std::ostringstream out;
  std::ostringstream err;
  EXPECT_EQ(run_echo(session, "rt/dozer/map/tiles", options, out, err), 0) << err.str();

  const std::regex fields("\"_stamp_ns\":([0-9]+).*\"tile_ix\":(-?[0-9]+),\"tile_iy\":(-?[0-9]+).*"
                          "\"revision\":([0-9]+)");
  std::vector<double> stamps;  // [s]
  std::map<std::pair<int, int>, uint64_t> revision;
  std::istringstream lines(out.str());
  for (std::string line; std::getline(lines, line);) {
    std::smatch m;
    ASSERT_TRUE(std::regex_search(line, m, fields)) << line;
    stamps.push_back(std::stod(m[1].str()) * 1e-9);
    const std::pair<int, int> key{std::stoi(m[2].str()), std::stoi(m[3].str())};
    const uint64_t rev = std::stoull(m[4].str());
    auto it = revision.find(key);
    if (it != revision.end()) {
      EXPECT_GT(rev, it->second) << "tile " << key.first << "," << key.second << " went back";
    }
    revision[key] = rev;
  }
  ASSERT_EQ(stamps.size(), static_cast<std::size_t>(kHistory + kLive));
  EXPECT_EQ(revision.size(), static_cast<std::size_t>(kHistory)) << "every tile, each its own instance";
  // The live part spans the publisher's 50 batches, 100 ms apart (more if revisions were
  // replaced before delivery, keep last 1 per tile): at least 4.5 s of live tiles.
  const auto live = std::minmax_element(stamps.begin() + kHistory, stamps.end());
  EXPECT_GE(*live.second - *live.first, 4.5);

  // The instances are the writer's tiles (its key hash), not one per distinct payload.
  auto reader = session.subscribe("rt/dozer/map/tiles", "dozer_msgs::msg::dds_::MapTile_", true);
  std::vector<RawSample> samples;
  for (int i = 0; i < 20 && samples.size() < 3u * kHistory; ++i) {
    reader->take(samples, std::chrono::milliseconds(100));
  }
  std::set<std::string> instances;
  for (const auto& sample : samples) instances.insert(sample.instance);
  ASSERT_GE(samples.size(), 2u * kHistory);
  EXPECT_EQ(instances.size(), static_cast<std::size_t>(kHistory)) << samples.size() << " samples";
}

TEST(SpyCli, ExitCodes) {
  EXPECT_EQ(run(std::string(DOZER_SPY_EXE) + " --help").first, 0);
  EXPECT_EQ(run(std::string(DOZER_SPY_EXE) + " --version").first, 0);
  EXPECT_EQ(run(std::string(DOZER_SPY_EXE) + " frobnicate").first, 2);
  EXPECT_EQ(run(std::string(DOZER_SPY_EXE) + " --profile nope list --wait 0").first, 2);
  EXPECT_EQ(run(std::string(DOZER_SPY_EXE) + " --profile-file /no/such.xml list --wait 0").first, 2);
  EXPECT_EQ(run(std::string(DOZER_SPY_EXE) + " echo rt/nobody --count 1 --timeout 1").first, 1);
}

}  // namespace
}  // namespace dozer::spy
