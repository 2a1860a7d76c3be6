// dozer-sim as a real-time process (issue 3, items 4): in a private network namespace it runs
// `flat` for 6 s while sim_probe stands where dozer-control stands. Every stream arrives at its
// rate (±15 % over ≥ 3 s), decodes with common/can and common/nmea, valve commands are taken
// (the truth log's spool moves) and a corrupt one is rejected and counted. The open-loop mode
// writes the ground-truth folder.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "dozer_itest.hpp"
#include "json.hpp"

namespace dozer::itest {
namespace {

namespace fs = std::filesystem;
using std::chrono::milliseconds;

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("dozer_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// truth.csv as rows of numbers; `header` receives the column names.
std::vector<std::vector<double>> read_csv(const fs::path& p, std::vector<std::string>* header) {
  std::ifstream in(p);
  std::vector<std::vector<double>> rows;
  std::string line;
  if (std::getline(in, line) && header != nullptr) {
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) header->push_back(c);
  }
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) row.push_back(std::stod(c));
    rows.push_back(std::move(row));
  }
  return rows;
}

std::size_t column(const std::vector<std::string>& header, const std::string& name) {
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (header[i] == name) return i;
  }
  ADD_FAILURE() << "no column " << name;
  return 0;
}

double number(const JsonValue& v, std::string_view key) {
  const JsonValue* x = v.find(key);
  EXPECT_NE(x, nullptr) << key;
  return x == nullptr ? -1.0 : x->number;
}

std::vector<std::string> sim_command(std::vector<std::string> extra) {
  std::vector<std::string> argv{binary("dozer-sim"), "--config", source_path("config/sim.yaml")};
  argv.insert(argv.end(), extra.begin(), extra.end());
  return argv;
}

TEST(DozerSim, StreamsArriveAtTheirRatesDecodeAndValveCommandsAreTakenOrRejected) {
  NetNamespace ns("sim");
  const fs::path run = fresh_dir("sim_streams");
  Process probe("sim_probe", {SIM_PROBE}, in_namespace(ns));
  ASSERT_TRUE(probe.wait_for_line(std::regex("probe ready"), milliseconds(10000)));
  Process sim("dozer-sim",
              sim_command({"--scenario", source_path("config/scenarios/flat.yaml"), "--duration", "6",
                           "--out", run.string()}),
              in_namespace(ns));
  // 6 s of plant time in real time, then a clean exit by itself.
  const auto sim_end = sim.wait_exit(milliseconds(20000));
  ASSERT_TRUE(sim_end.has_value()) << "dozer-sim did not finish";
  EXPECT_TRUE(sim_end->exited && sim_end->exit_code == 0) << sim_end->describe();
  ASSERT_TRUE(probe.wait_exit(milliseconds(10000)).has_value());
  ASSERT_TRUE(probe.wait_drained(milliseconds(2000)));

  std::string error;
  const auto summary = parse_json(probe.text(Stream::kStdout).substr(probe.text(Stream::kStdout).find('{')), &error);
  ASSERT_TRUE(summary.has_value()) << error << "\n" << probe.text();
  std::cout << probe.text(Stream::kStdout) << "\n";
  const JsonValue& streams = *summary->find("streams");
  const std::pair<const char*, double> expected[] = {
      {"lidar", 20.0},        {"gga", 10.0},          {"angular_rate", 200.0}, {"acceleration", 200.0},
      {"slope", 100.0},       {"blade_joint", 100.0}, {"track_speed", 100.0}, {"hst_pressure", 100.0}, {"joystick", 50.0},
      {"valve_status", 100.0}};
  for (const auto& [name, rate] : expected) {
    const JsonValue* s = streams.find(name);
    ASSERT_NE(s, nullptr) << name;
    EXPECT_GE(number(*s, "span_s"), 3.0) << name << " measured over too short a span";
    EXPECT_NEAR(number(*s, "rate_hz"), rate, 0.15 * rate) << name;
  }
  EXPECT_EQ(summary->find("lidar_frame_id")->string, "s");
  EXPECT_EQ(number(*summary, "lidar_bad_layout"), 0.0) << "PointCloud2 without the t field";
  // Returns only (no-return beams are left out): at least 30 % of the 2590 beams of the 210° fan
  // reach the flat ground within range.
  EXPECT_GT(number(*summary, "lidar_min_width"), 0.3 * 2590.0);
  EXPECT_LE(number(*summary, "lidar_min_width"), 2590.0);  // one point per beam at most
  EXPECT_EQ(number(*summary, "can_decode_errors"), 0.0);
  EXPECT_GT(number(*summary, "joystick_accepted"), 200.0);
  EXPECT_EQ(number(*summary, "joystick_rejected"), 0.0);
  EXPECT_GE(number(*summary, "nmea_accepted"), 3.0 * 50.0);  // GGA + HDT + GST per epoch
  EXPECT_EQ(number(*summary, "nmea_rejected"), 0.0);
  EXPECT_GE(number(*summary, "gga_fixed"), 50.0);
  // The operator's first command: not engaged yet (flat engages at 2 m, after ≈ 6.5 s).
  EXPECT_GE(number(*summary, "operator_count"), 1.0);
  EXPECT_FALSE(summary->find("operator_first_engage")->boolean);
  EXPECT_NEAR(number(*summary, "operator_target"), 0.55, 1e-6);
  EXPECT_GT(number(*summary, "valve_status_active"), 50.0) << "the valve driver followed the commands";

  // The truth log: the spool moved to the commanded +0.8 while commands came, and fell back to
  // neutral (timed out) after they stopped.
  std::vector<std::string> header;
  const auto rows = read_csv(run / "truth.csv", &header);
  ASSERT_GT(rows.size(), 250U);
  const std::size_t spool = column(header, "spool");
  const std::size_t timed_out = column(header, "valve_timed_out");
  double spool_max = 0.0;
  for (const auto& r : rows) spool_max = std::max(spool_max, r[spool]);
  EXPECT_NEAR(spool_max, 0.8, 0.05);
  EXPECT_EQ(rows.back()[timed_out], 1.0);
  EXPECT_NEAR(rows.back()[spool], 0.0, 0.01);

  // The corrupt frame was rejected and counted (meta.json and the log), the others accepted.
  const auto meta = parse_json(slurp(run / "meta.json"), &error);
  ASSERT_TRUE(meta.has_value()) << error;
  const JsonValue& counters = *meta->find("counters");
  EXPECT_EQ(number(counters, "valve_rejected_corrupt"), number(*summary, "corrupt_sent"));
  EXPECT_EQ(number(counters, "valve_rejected_corrupt"), 1.0);
  EXPECT_EQ(number(counters, "valve_accepted"), number(*summary, "valve_sent"));
  EXPECT_TRUE(sim.wait_for_line(std::regex("valve frames rejected: corrupt=1"), milliseconds(100)));
  std::cout << "dozer-sim loop: overruns " << number(counters, "loop_overruns") << " of "
            << number(counters, "loop_cycles") << " cycles, jitter p99 " << number(counters, "loop_jitter_p99_us")
            << " us, compute p99 " << number(counters, "loop_compute_p99_us") << " us\n";
  fs::remove_all(run);
}

TEST(DozerSim, OpenLoopWritesTheGroundTruthFolder) {
  NetNamespace ns("simol");
  const fs::path run = fresh_dir("sim_open_loop");
  const fs::path script = run / "valve.csv";
  std::ofstream(script) << "t,u\n0.5,-0.5\n2.0,0.7\n";
  Process sim("dozer-sim",
              sim_command({"--open-loop", script.string(), "--duration", "3", "--speed", "3", "--out",
                           (run / "out").string()}),
              in_namespace(ns));
  const auto end = sim.wait_exit(milliseconds(15000));
  ASSERT_TRUE(end.has_value());
  EXPECT_TRUE(end->exited && end->exit_code == 0) << end->describe();

  std::vector<std::string> header;
  const auto rows = read_csv(run / "out" / "truth.csv", &header);
  // t = 0, 50 Hz over 3 s, the final row.
  ASSERT_EQ(rows.size(), 152U);
  const std::size_t t = column(header, "t");
  const std::size_t cmd = column(header, "spool_command");
  for (const auto& r : rows) {
    if (r[t] > 0.6 && r[t] < 1.9) {
      EXPECT_EQ(r[cmd], -0.5) << "t = " << r[t];
    }
    if (r[t] > 2.1) {
      EXPECT_EQ(r[cmd], 0.7) << "t = " << r[t];
    }
  }
  for (const char* f : {"profile_before.csv", "profile_after.csv"}) {
    std::vector<std::string> h;
    EXPECT_EQ(read_csv(run / "out" / f, &h).size(), 861U) << f;  // flat: 43 m every 0.05 m
    EXPECT_EQ(h, (std::vector<std::string>{"s", "x", "y", "z_surface", "z_frozen"}));
  }
  EXPECT_TRUE(fs::exists(run / "out" / "scenario.yaml"));
  const auto meta = parse_json(slurp(run / "out" / "meta.json"));
  ASSERT_TRUE(meta.has_value());
  EXPECT_TRUE(meta->find("open_loop")->boolean);
  EXPECT_EQ(meta->find("scenario")->string, "flat");
  fs::remove_all(run);
}

TEST(DozerSim, BadScenarioOrScriptIsBadInputWithExitCode2) {
  NetNamespace ns("simbad");
  const fs::path dir = fresh_dir("sim_bad");
  std::ofstream(dir / "bad.csv") << "t,u\n1,2\n";
  Process a("dozer-sim", sim_command({"--scenario", "no/such.yaml"}), in_namespace(ns));
  Process b("dozer-sim", sim_command({"--open-loop", (dir / "bad.csv").string()}), in_namespace(ns));
  for (Process* p : {&a, &b}) {
    const auto end = p->wait_exit(milliseconds(10000));
    ASSERT_TRUE(end.has_value());
    EXPECT_EQ(end->exit_code, 2) << end->describe();
  }
  EXPECT_TRUE(a.wait_for_line(std::regex("dozer-sim: error: .*no/such.yaml"), milliseconds(100)));
  EXPECT_TRUE(b.wait_for_line(std::regex("bad.csv:2: u = 2 out of range"), milliseconds(100)));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dozer::itest
