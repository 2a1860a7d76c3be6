// Issue 6 item 4, last sentence: the `gentle` pass in real time on "two computers" — dozer-mapping
// in network namespace *perception*, dozer-sim + dozer-control in namespace *rtbox*, joined by a
// veth pair and talking DDS over deploy/fastdds/machine.xml (UDP only, unicast to the peer's
// address) — and its figures within 20 % of the in-process run (dozer::closedloop) on the same
// seed. The CAN tunnel and NMEA stay on rtbox's loopback (the sim stands for the machine next to
// the real-time box); lidar frames and VehicleState cross the link to mapping, nominal paths and
// tiles cross back to control.
//
// The run is recorded like tests/demo/run-demo.sh does: dozer-spy echo of rt/dozer/control/status,
// rt/dozer/state/vehicle and rt/dozer/reference/nominal_path in rtbox (where the controller is:
// the paths are recorded as they arrive at the controller's side of the link), plus the sim's
// --out folder. The folder is loaded with dozer::closedloop::load_run (what dozer-report RUN_DIR
// does) and left in <build>/acceptance/distributed-gentle/ with its summary.json.
//
// Compared (each within 20 % of the in-process figure): the figures of the machine's behaviour
// that the acceptance is stated in, which do not depend on how the loop is hosted —
//   distance_m      the plant's odometer over the run (does the pass happen the same way)
//   load_rms_error  RMS of c_L filtered − c_Ld after the load first reaches c_Ld
//   slip_max        max track slip after reaching c_Ld
//   edge_rmse_m     RMS of measured edge − z_d
//   zd_roughness    RMS second difference of z_d(s)
//   soil_moved_m3   bank volume cut during the pass (plant truth)
//   faults          entries into FAULT while engaged (a count: must be equal)
// Printed, not compared:
//   lidar_to_path_latency_ms, path_age_max_s — the in-process loop hands the path over in the
//     same step, so these are ~0 there by construction; live they measure the DDS link and the
//     mapping worker.
//   loop_compute_us_p99, loop_overruns — in-process compute is measured on a thread running
//     faster than real time with nothing else to do, live on the SCHED_FIFO loop (and live
//     compute is the max over 4 cycles per ControlStatus); not the same quantity.
//   map_rmse_m — a live folder holds no true surface (the loader leaves it at 0).
//   load_max_overshoot, full_slip_s, valve_reversals_per_10m — an extreme, a time above a
//     threshold and a count on a noisy 20 ms series: one short episode more or less changes them
//     by a large factor (slip_max already covers slip), and reversals count sensor-noise chatter
//     whose rate depends on when the samples are taken.
// On failure the test also prints both runs side by side every 2.5 m of the pass, to show where
// the real-time loop parts from the in-process one.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include "dozer/closedloop/closed_loop.hpp"
#include "dozer/closedloop/recording.hpp"
#include "dozer_itest.hpp"
#include "figures.hpp"

namespace dozer::itest {
namespace {

namespace fs = std::filesystem;
namespace cl = dozer::closedloop;
using std::chrono::milliseconds;

// gentle.yaml's own seed, passed explicitly to both runs so they see the same terrain and noise.
constexpr std::uint64_t kSeed = 2;
constexpr double kTolerance = 0.20;  // issue 6: "within 20 % of the in-process run"
const char* const kScenario = "config/scenarios/gentle.yaml";

// A dozer-spy echo that records until it is stopped (the bound is the test's, not the spy's).
std::vector<std::string> echo(const std::string& topic) {
  return {binary("dozer-spy"), "echo", topic, "--timeout", "240"};
}

// Writes the spy's stdout lines (JSON lines) to `file`; returns how many.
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

using itest::FigurePair;  // {name, live, in-process}
using itest::ratio;

// Both runs side by side every 2.5 m of distance travelled (the first record at or past it).
void print_side_by_side(const std::vector<cl::ControlRecord>& live, const std::vector<cl::ControlRecord>& ip) {
  const auto at = [](const std::vector<cl::ControlRecord>& rows, double d) -> const cl::ControlRecord* {
    for (const auto& r : rows) {
      if (r.distance >= d) return &r;
    }
    return nullptr;
  };
  const auto cell = [](const cl::ControlRecord* r) {
    char b[96] = "-";
    if (r != nullptr) {
      std::snprintf(b, sizeof b, "%5.1f %d %5.2f %5.2f %+6.3f %+6.3f %+6.3f", r->t, r->mode, r->c_L_filtered,
                    std::max(r->slip_left, r->slip_right), r->z_d, r->z_G, r->z_edge);
    }
    return std::string(b);
  };
  std::printf("s [m] | live: t mode c_L slip z_d z_G z_edge      | in-process: t mode c_L slip z_d z_G z_edge\n");
  for (double d = 0.0; d <= 35.0; d += 2.5) {
    std::printf("%5.1f | %-43s | %s\n", d, cell(at(live, d)).c_str(), cell(at(ip, d)).c_str());
  }
}

TEST(Distributed, GentleInRealTimeOverVethWithin20PercentOfInProcess) {
  const fs::path run = fs::path(DOZER_BINARY_DIR) / "acceptance" / "distributed-gentle";
  fs::remove_all(run);
  fs::create_directories(run);

  NetNamespace perception("perception");
  NetNamespace rtbox("rtbox");
  VethLink link(perception, "perc0", rtbox, "rt0");
  const auto perc_before = perception.counters("perc0");
  const auto rt_before = rtbox.counters("rt0");

  const std::vector<std::string> env_a = machine_profile_env(link, true);
  const std::vector<std::string> env_b = machine_profile_env(link, false);
  auto quiet = [](SpawnOptions o) {  // the spies' transcripts are the recordings: too long to print
    o.transcript_on_failure = false;
    return o;
  };

  Process mapping("dozer-mapping", service_command(kMapping, {"--set", "store.directory=off"}),
                  in_namespace(perception, env_a));
  ASSERT_TRUE(mapping.wait_for_line(std::regex("started"), milliseconds(15000)));
  Process control("dozer-control", service_command(kControl), in_namespace(rtbox, env_b));
  ASSERT_TRUE(control.wait_for_line(std::regex("rt loop running"), milliseconds(15000)));
  ASSERT_TRUE(mapping.wait_for_line(peer_seen(kControl.name), milliseconds(15000)))
      << "mapping did not see control across the link";
  ASSERT_TRUE(control.wait_for_line(peer_seen(kMapping.name), milliseconds(15000)))
      << "control did not see mapping across the link";

  Process status_spy("status-spy", echo("rt/dozer/control/status"), quiet(in_namespace(rtbox, env_b)));
  Process vehicle_spy("vehicle-spy", echo("rt/dozer/state/vehicle"), quiet(in_namespace(rtbox, env_b)));
  Process path_spy("path-spy", echo("rt/dozer/reference/nominal_path"), quiet(in_namespace(rtbox, env_b)));
  // The controller publishes its status from the start: its first sample says the recording is on.
  ASSERT_TRUE(status_spy.wait_for_line(std::regex("\"_topic\""), milliseconds(20000), Stream::kStdout))
      << "recording of rt/dozer/control/status not confirmed:\n" << status_spy.text(Stream::kStderr);

  // Real time with the plant thread SCHED_FIFO 70 (below control's 80), as the machine's hardware
  // keeps its time whatever the computer does (tests/integration_control/sim_control_itest.cpp).
  Process sim("dozer-sim",
              {binary("dozer-sim"), "--config", source_path("config/sim.yaml"), "--scenario", source_path(kScenario),
               "--seed", std::to_string(kSeed), "--out", (run / "sim").string(), "--set",
               "sim.realtime.fifo_priority=70", "--set", "sim.realtime.lock_memory=true"},
              in_namespace(rtbox, env_b));
  ASSERT_TRUE(control.wait_for_line(std::regex("mode STANDBY"), milliseconds(20000)))
      << "dozer-control did not localize on the sim's CAN and NMEA";
  ASSERT_TRUE(sim.wait_for_line(std::regex("operator: engage at t="), milliseconds(30000)))
      << "the scenario's operator did not engage";
  ASSERT_TRUE(control.wait_for_line(std::regex("mode AUTO_(LOADING|CARRYING)"), milliseconds(10000)))
      << "no AUTO after the operator engaged";

  // gentle: 1 s start delay + 35 m at 0.45 m/s ≈ 79 s, bounded by its duration (95 s).
  const auto sim_end = sim.wait_exit(milliseconds(150000));
  ASSERT_TRUE(sim_end.has_value()) << "dozer-sim did not finish the pass within 150 s";
  EXPECT_TRUE(sim_end->exited && sim_end->exit_code == 0) << sim_end->describe();
  std::this_thread::sleep_for(milliseconds(500));  // the last samples in flight
  for (Process* spy : {&status_spy, &vehicle_spy, &path_spy}) {
    spy->stop(milliseconds(2000));
    spy->wait_drained(milliseconds(2000));
  }
  const auto perc_after = perception.counters("perc0");
  const auto rt_after = rtbox.counters("rt0");
  const auto st_c = control.stop(milliseconds(3000));
  EXPECT_TRUE(st_c.exited && st_c.exit_code == 0) << st_c.describe();
  const auto st_m = mapping.stop(milliseconds(3000));
  EXPECT_TRUE(st_m.exited && st_m.exit_code == 0) << st_m.describe();

  // DDS crossed the link: each namespace has its own lo and machine.xml has no SHM, so lidar
  // frames and VehicleState (rtbox → perception) and paths (perception → rtbox) had no other way.
  std::cout << "perc0 " << perc_after.describe() << " (before: " << perc_before.describe() << ")\n"
            << "rt0   " << rt_after.describe() << " (before: " << rt_before.describe() << ")\n";
  EXPECT_GT(perc_after.tx_packets, perc_before.tx_packets);
  EXPECT_GT(perc_after.rx_packets, perc_before.rx_packets);
  EXPECT_GT(rt_after.tx_packets, rt_before.tx_packets);
  EXPECT_GT(rt_after.rx_packets, rt_before.rx_packets);

  const std::size_t n_status = write_lines(status_spy, run / "control-status.jsonl");
  const std::size_t n_vehicle = write_lines(vehicle_spy, run / "vehicle-state.jsonl");
  const std::size_t n_path = write_lines(path_spy, run / "nominal-path.jsonl");
  fs::copy_file(source_path("config/control.yaml"), run / "control.yaml");  // for dozer-report RUN_DIR
  std::cout << "recorded in rtbox: " << n_status << " ControlStatus, " << n_vehicle << " VehicleState, "
            << n_path << " NominalPath samples\n";
  EXPECT_GT(n_path, 0U) << "no nominal path reached rtbox over the link";

  // The in-process run on the same seed, the same configs (tests/acceptance/closed_loop_acceptance_test.cpp).
  cl::ClosedLoopOptions o;
  o.scenario = source_path(kScenario);
  o.control_config = source_path("config/control.yaml");
  o.mapping_config = source_path("config/mapping.yaml");
  o.out = fs::path(DOZER_BINARY_DIR) / "acceptance" / "distributed-gentle-in-process";
  o.seed = kSeed;
  const cl::RunResult ip = cl::run_closed_loop(o);
  const cl::Summary& m = ip.summary;

  // The live folder, with the same s_0 and control period the in-process run used.
  const cl::RunRecording rec = cl::load_run(run, ip.series.s0, ip.series.period);
  const cl::Summary live = cl::summarize(rec);
  {
    std::ofstream(run / "summary.json") << cl::to_json(live);
  }
  std::cout << "== live (two namespaces over veth, real time), " << rec.series.rows.size()
            << " control rows:\n" << cl::to_json(live) << "== in-process, " << ip.series.rows.size()
            << " control rows:\n" << cl::to_json(m);
  for (const auto& note : rec.notes) std::cout << "live note: " << note << "\n";

  EXPECT_TRUE(live.reached) << "the live load never reached c_Ld: the figures after reaching are not comparable";
  const std::vector<FigurePair> compared{
      {"distance_m", live.distance_m, m.distance_m},
      {"load_rms_error", live.load_rms_error, m.load_rms_error},
      {"slip_max", live.slip_max, m.slip_max},
      {"edge_rmse_m", live.edge_rmse_m, m.edge_rmse_m},
      {"zd_roughness", live.zd_roughness, m.zd_roughness},
      {"soil_moved_m3", live.soil_moved_m3, m.soil_moved_m3},
      {"faults", static_cast<double>(live.faults), static_cast<double>(m.faults)},
  };
  const std::vector<FigurePair> printed{
      {"distance_reached_m", live.distance_reached, m.distance_reached},
      {"load_max_overshoot", live.load_max_overshoot, m.load_max_overshoot},
      {"full_slip_s", live.full_slip_s, m.full_slip_s},
      {"edge_true_rmse_m", live.edge_true_rmse_m, m.edge_true_rmse_m},
      {"valve_reversals_per_10m", live.valve_reversals_per_10m, m.valve_reversals_per_10m},
      {"spool_reversals_per_10m", live.spool_reversals_per_10m, m.spool_reversals_per_10m},
      {"feedforward_off_s", live.feedforward_off_s, m.feedforward_off_s},
      {"fault_records", static_cast<double>(live.fault_records), static_cast<double>(m.fault_records)},
      {"path_age_max_s", live.path_age_max_s, m.path_age_max_s},
      {"latency_p50_ms", live.latency_p50_ms, m.latency_p50_ms},
      {"latency_p99_ms", live.latency_p99_ms, m.latency_p99_ms},
      {"loop_compute_us_p99", live.loop_compute_us_p99, m.loop_compute_us_p99},
      {"loop_overruns", static_cast<double>(live.loop_overruns), static_cast<double>(m.loop_overruns)},
  };
  itest::print_figures("live", "in-process", compared, printed, kTolerance);
  std::printf("live fault flags 0x%x, in-process 0x%x (OR while engaged)\n", live.fault_flags, m.fault_flags);
  bool all_within = true;
  for (const FigurePair& f : compared) all_within = all_within && itest::within(f, kTolerance);
  if (!all_within) print_side_by_side(rec.series.rows, ip.series.rows);
  std::fflush(stdout);
  for (const FigurePair& f : compared) {
    EXPECT_TRUE(itest::within(f, kTolerance)) << f.name << ": live " << f.run << " vs in-process " << f.reference
                                              << " (ratio " << ratio(f.run, f.reference) << "), more than 20 % apart";
  }
}

}  // namespace
}  // namespace dozer::itest
