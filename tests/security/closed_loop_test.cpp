// Issue 13 item 2, first and last sentences: the two-host closed loop (as
// tests/acceptance/distributed_test.cpp runs it: dozer-mapping in namespace perception, dozer-sim +
// dozer-control in rtbox, over a veth pair) in real time on a 15 m gentle pass
// (tests/security/gentle_short.yaml, seed 2), once on deploy/fastdds/machine.xml and once on
// machine-secure.xml with every process under its own identity (documents generated at test time).
// The secure run's figures must stay within 20 % of the unsecured run's (the same figures and
// rule as the distributed test compares with the in-process loop). Printed, not asserted (no timed
// assertions): what security costs — CPU seconds of each process over the run, lidar → path
// latency (p50, p99) and the path's age at the controller.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <thread>

#include "dozer/closedloop/closed_loop.hpp"
#include "dozer/closedloop/recording.hpp"
#include "figures.hpp"
#include "security_env.hpp"

namespace dozer::security_test {
namespace {

using namespace dozer::itest;
namespace cl = dozer::closedloop;
using std::chrono::milliseconds;

constexpr double kTolerance = 0.20;

struct PassResult {
  cl::Summary summary;
  double cpu_mapping = 0, cpu_control = 0, cpu_sim = 0, wall = 0;
  std::size_t paths = 0;
  bool ok = false;
};

std::size_t write_lines(const Process& spy, const fs::path& file) {
  std::ofstream out(file);
  std::size_t n = 0;
  for (const auto& line : spy.lines()) {
    if (line.stream != Stream::kStdout || line.text.empty()) continue;
    out << line.text << '\n';
    ++n;
  }
  return n;
}

void run_pass(bool secure, const Provisioned& docs, PassResult& result) {
  const fs::path run = fs::path(DOZER_BINARY_DIR) / "security" / (secure ? "closed-loop-secure" : "closed-loop-unsecured");
  fs::remove_all(run);
  fs::create_directories(run);
  NetNamespace perception("perception");
  NetNamespace rtbox("rtbox");
  VethLink link(perception, "perc0", rtbox, "rt0");
  const auto env_a = [&](const std::string& id) {
    return secure ? secure_env(link, true, docs.dir(), id) : machine_profile_env(link, true);
  };
  const auto env_b = [&](const std::string& id) {
    return secure ? secure_env(link, false, docs.dir(), id) : machine_profile_env(link, false);
  };
  auto quiet = [](SpawnOptions o) {
    o.transcript_on_failure = false;
    return o;
  };
  const auto echo = [](const std::string& topic) {
    return std::vector<std::string>{binary("dozer-spy"), "echo", topic, "--timeout", "150"};
  };

  Process mapping("dozer-mapping", service_command(kMapping, {"--set", "store.directory=off"}),
                  in_namespace(perception, env_a("dozer-mapping")));
  ASSERT_TRUE(mapping.wait_for_line(std::regex("started"), milliseconds(15000)));
  Process control("dozer-control", service_command(kControl), in_namespace(rtbox, env_b("dozer-control")));
  ASSERT_TRUE(control.wait_for_line(std::regex("rt loop running"), milliseconds(15000)));
  ASSERT_TRUE(mapping.wait_for_line(peer_seen(kControl.name), milliseconds(20000)))
      << "mapping did not see control across the link";
  ASSERT_TRUE(control.wait_for_line(peer_seen(kMapping.name), milliseconds(20000)))
      << "control did not see mapping across the link";
  Process status_spy("status-spy", echo("rt/dozer/control/status"), quiet(in_namespace(rtbox, env_b("dozer-spy"))));
  Process vehicle_spy("vehicle-spy", echo("rt/dozer/state/vehicle"), quiet(in_namespace(rtbox, env_b("dozer-spy"))));
  Process path_spy("path-spy", echo("rt/dozer/reference/nominal_path"), quiet(in_namespace(rtbox, env_b("dozer-spy"))));
  ASSERT_TRUE(status_spy.wait_for_line(std::regex("\"_topic\""), milliseconds(20000), Stream::kStdout))
      << "recording of rt/dozer/control/status not confirmed:\n" << status_spy.text(Stream::kStderr);

  const double cpu_m0 = cpu_seconds(mapping.pid()), cpu_c0 = cpu_seconds(control.pid());
  const auto t0 = Clock::now();
  Process sim("dozer-sim",
              {binary("dozer-sim"), "--config", source_path("config/sim.yaml"), "--scenario",
               source_path("tests/security/gentle_short.yaml"), "--seed", "2", "--out", (run / "sim").string(), "--set",
               "sim.realtime.fifo_priority=70", "--set", "sim.realtime.lock_memory=true"},
              in_namespace(rtbox, env_b("dozer-sim")));
  ASSERT_TRUE(control.wait_for_line(std::regex("mode STANDBY"), milliseconds(20000)))
      << "dozer-control did not localize on the sim's CAN and NMEA";
  ASSERT_TRUE(sim.wait_for_line(std::regex("operator: engage at t="), milliseconds(30000)))
      << "the scenario's operator did not engage (over the secure link: dozer-sim's identity publishes it)";
  ASSERT_TRUE(control.wait_for_line(std::regex("mode AUTO_(LOADING|CARRYING)"), milliseconds(10000)))
      << "no AUTO after the operator engaged";
  // The sim's CPU is read just before it ends: sample it while it runs.
  double cpu_s = 0;
  for (int i = 0; i < 1200; ++i) {  // bounded: 120 s
    const double c = cpu_seconds(sim.pid());
    if (c >= 0) cpu_s = c;
    if (sim.wait_exit(milliseconds(100)).has_value()) break;
  }
  const auto sim_end = sim.wait_exit(milliseconds(1000));
  ASSERT_TRUE(sim_end.has_value()) << "dozer-sim did not finish the pass within 120 s";
  EXPECT_TRUE(sim_end->exited && sim_end->exit_code == 0) << sim_end->describe();
  result.wall = seconds(Clock::now() - t0);
  result.cpu_mapping = cpu_seconds(mapping.pid()) - cpu_m0;
  result.cpu_control = cpu_seconds(control.pid()) - cpu_c0;
  result.cpu_sim = cpu_s;
  std::this_thread::sleep_for(milliseconds(500));
  for (Process* spy : {&status_spy, &vehicle_spy, &path_spy}) {
    spy->stop(milliseconds(2000));
    spy->wait_drained(milliseconds(2000));
  }
  const auto st_c = control.stop(milliseconds(3000));
  EXPECT_TRUE(st_c.exited && st_c.exit_code == 0) << st_c.describe();
  const auto st_m = mapping.stop(milliseconds(3000));
  EXPECT_TRUE(st_m.exited && st_m.exit_code == 0) << st_m.describe();

  write_lines(status_spy, run / "control-status.jsonl");
  write_lines(vehicle_spy, run / "vehicle-state.jsonl");
  result.paths = write_lines(path_spy, run / "nominal-path.jsonl");
  fs::copy_file(source_path("config/control.yaml"), run / "control.yaml");
  const cl::RunRecording rec = cl::load_run(run);
  result.summary = cl::summarize(rec);
  std::ofstream(run / "summary.json") << cl::to_json(result.summary);
  EXPECT_GT(result.paths, 0U) << "no nominal path reached rtbox over the link";
  EXPECT_TRUE(result.summary.reached) << "the load never reached c_Ld";
  result.ok = true;
}

using itest::FigurePair;  // {name, secure, unsecured}

// The figures of one secure and one unsecured run, side by side.
std::vector<FigurePair> control_figures(const cl::Summary& s, const cl::Summary& p) {
  return {
      {"distance_m", s.distance_m, p.distance_m},
      {"load_rms_error", s.load_rms_error, p.load_rms_error},
      {"slip_max", s.slip_max, p.slip_max},
      {"edge_rmse_m", s.edge_rmse_m, p.edge_rmse_m},
      {"zd_roughness", s.zd_roughness, p.zd_roughness},
      {"soil_moved_m3", s.soil_moved_m3, p.soil_moved_m3},
      {"faults", static_cast<double>(s.faults), static_cast<double>(p.faults)},
  };
}

bool all_within(const std::vector<FigurePair>& figures) {
  for (const FigurePair& f : figures) {
    if (!itest::within(f, kTolerance)) return false;
  }
  return true;
}

// Two real-time runs differ by their timing even with the same code: z_d roughness, a sum over
// 5 ms cycles, moved by up to 30 % between an unsecured and a secure run on an idle machine
// (2026-12-24: 0.0212 vs 0.0163, both runs otherwise alike; the next two pairs within 20 %).
// So one pair judges when it agrees; when a figure of it is outside, a second pair is run and
// the means of the two pairs judge (docs/security.md "Cost"). A cost that security really adds
// moves both pairs, and fails.
TEST(SecureClosedLoop, FiguresWithin20PercentOfTheUnsecuredRunAndTheCostPrinted) {
  const Provisioned docs;
  PassResult plain, secure;
  run_pass(false, docs, plain);
  ASSERT_TRUE(plain.ok) << "the unsecured run failed";
  run_pass(true, docs, secure);
  ASSERT_TRUE(secure.ok) << "the secure run failed";
  const cl::Summary& p = plain.summary;
  const cl::Summary& s = secure.summary;
  std::vector<FigurePair> compared = control_figures(s, p);
  const std::vector<FigurePair> cost{
      {"cpu_s dozer-mapping", secure.cpu_mapping, plain.cpu_mapping},
      {"cpu_s dozer-control", secure.cpu_control, plain.cpu_control},
      {"cpu_s dozer-sim", secure.cpu_sim, plain.cpu_sim},
      {"wall_s (sim start..end)", secure.wall, plain.wall},
      {"lidar_to_path_p50_ms", s.latency_p50_ms, p.latency_p50_ms},
      {"lidar_to_path_p99_ms", s.latency_p99_ms, p.latency_p99_ms},
      {"path_age_max_s", s.path_age_max_s, p.path_age_max_s},
      {"paths recorded", static_cast<double>(secure.paths), static_cast<double>(plain.paths)},
  };
  itest::print_figures("secure", "unsecured", compared, cost, kTolerance, "(cost, printed)");
  if (!all_within(compared)) {
    std::printf("a figure of this pair is outside 20 %%: a second pair of runs, the means of both judge\n");
    PassResult plain2, secure2;
    run_pass(false, docs, plain2);
    ASSERT_TRUE(plain2.ok) << "the second unsecured run failed";
    run_pass(true, docs, secure2);
    ASSERT_TRUE(secure2.ok) << "the second secure run failed";
    const std::vector<FigurePair> second = control_figures(secure2.summary, plain2.summary);
    for (std::size_t i = 0; i < compared.size(); ++i) {
      compared[i].run = 0.5 * (compared[i].run + second[i].run);
      compared[i].reference = 0.5 * (compared[i].reference + second[i].reference);
    }
    itest::print_figures("secure (mean of 2)", "unsecured (mean of 2)", compared, {}, kTolerance, "");
  }
  for (const FigurePair& f : compared) {
    EXPECT_TRUE(itest::within(f, kTolerance)) << f.name << ": secure " << f.run << " vs unsecured " << f.reference
                                              << ", more than 20 % apart";
  }
}

}  // namespace
}  // namespace dozer::security_test
