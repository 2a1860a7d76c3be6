// dozer-sim + dozer-control, the real processes with their default configs, over the UDP CAN
// tunnel and NMEA/UDP in one private network namespace, in real time (issue 5, integration):
// the `flat` scenario drives, dozer-control reaches STANDBY on the sim's sensors and AUTO when
// the scenario's operator engages (OperatorCommand over DDS), the sim's valve driver accepts
// LIFT_VALVE_CMD at the 200 Hz cycle rate with valid counters and CRC (its own Health and
// meta.json counters), and dozer-control publishes its loop timing (ControlStatus and Health).
// The loop's overruns and jitter are printed for the closing note.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "dozer_itest.hpp"
#include "json.hpp"
#include "spy_json.hpp"

namespace dozer::itest {
namespace {

namespace fs = std::filesystem;
using std::chrono::milliseconds;

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Parsed "data" of every JSON line on the spy's stdout.
std::vector<JsonValue> samples(const Process& spy) {
  std::vector<JsonValue> out;
  for (auto& s : spy_samples(spy)) out.push_back(std::move(s.data));
  return out;
}

double field(const std::string& text, const std::string& key) {
  const auto p = text.find(key);
  return p == std::string::npos ? std::nan("") : std::stod(text.substr(p + key.size()));
}

TEST(SimAndControl, FlatInRealTimeStandbyAutoValveFramesAndLoopTiming) {
  NetNamespace ns("simctl");
  const fs::path run = fs::temp_directory_path() / ("dozer_itest_simctl_" + std::to_string(::getpid()));
  fs::remove_all(run);

  Process control("dozer-control", service_command(kControl), in_namespace(ns));
  ASSERT_TRUE(control.wait_for_line(std::regex("rt loop running"), milliseconds(10000)));
  // flat: drives at 0.4 m/s after 1 s, the operator engages at 2 m (≈ 6.5 s); 16 s of plant time.
  // The sim stands for the machine's hardware, which keeps its time whatever the computer does:
  // its plant thread runs SCHED_FIFO (below dozer-control's loop), else a loaded test machine
  // starves it and dozer-control rightly faults on stale sensors.
  Process sim("dozer-sim",
              {binary("dozer-sim"), "--config", source_path("config/sim.yaml"), "--scenario",
               source_path("config/scenarios/flat.yaml"), "--duration", "16", "--out", run.string(), "--set",
               "sim.realtime.fifo_priority=70", "--set", "sim.realtime.lock_memory=true"},
              in_namespace(ns));

  const auto standby = control.wait_for_line(std::regex("mode STANDBY"), milliseconds(15000));
  ASSERT_TRUE(standby) << "no STANDBY on the sim's sensors";
  const auto engage = sim.wait_for_line(std::regex("operator: engage at t="), milliseconds(20000));
  ASSERT_TRUE(engage) << "the scenario's operator did not engage";
  const auto autom = control.wait_for_line(std::regex("mode AUTO_(LOADING|CARRYING)"), milliseconds(5000));
  ASSERT_TRUE(autom) << "no AUTO after the operator engaged";
  std::cout << "STANDBY after " << seconds(standby->arrived - sim.started()) << " s, AUTO "
            << seconds(autom->arrived - engage->arrived) << " s after the engage\n";

  // While in AUTO: ControlStatus at 50 Hz carries the loop figures; Health of both services.
  Process status_spy("status-spy", spy_echo("rt/dozer/control/status", 8, 50), in_namespace(ns));
  Process health_spy("health-spy", spy_echo("rt/dozer/health", 5), in_namespace(ns));
  const auto ss = status_spy.wait_exit(milliseconds(12000));
  ASSERT_TRUE(ss.has_value());
  EXPECT_TRUE(ss->exited && ss->exit_code == 0) << ss->describe();
  status_spy.wait_drained(milliseconds(1000));
  ASSERT_TRUE(health_spy.wait_exit(milliseconds(10000)).has_value());
  health_spy.wait_drained(milliseconds(1000));

  const auto status = samples(status_spy);
  ASSERT_EQ(status.size(), 50U);
  int auto_samples = 0;
  double jitter_max_us = 0.0;
  for (const auto& s : status) {
    const double mode = number(s, "mode");
    if (mode == 2.0 || mode == 3.0) ++auto_samples;
    EXPECT_TRUE(std::isfinite(number(s, "loop_jitter_us"))) << "ControlStatus without loop_jitter_us";
    EXPECT_TRUE(std::isfinite(number(s, "loop_compute_us")));
    EXPECT_TRUE(std::isfinite(number(s, "loop_overruns")));
    EXPECT_GT(number(s, "loop_compute_us"), 0.0) << "compute time not measured";
    jitter_max_us = std::max(jitter_max_us, number(s, "loop_jitter_us"));
  }
  EXPECT_EQ(auto_samples, 50) << "control left AUTO while the flat pass ran";
  std::cout << "ControlStatus: window-max jitter up to " << jitter_max_us << " us over 50 samples, overruns "
            << number(status.back(), "loop_overruns") << "\n";

  // The sim's valve driver: accepted frames at the cycle rate (from its Health counters over the
  // spy's window), none rejected. dozer-control's Health: the loop gauges.
  // (sim_time_s, valve_accepted): both from the same snapshot of the plant thread.
  std::vector<std::pair<double, double>> accepted;
  bool control_gauges = false;
  for (const auto& h : samples(health_spy)) {
    const JsonValue* svc = h.find("service");
    if (svc == nullptr) continue;
    if (svc->string == "dozer-sim") {
      accepted.emplace_back(named(h, "gauges", "sim_time_s"), named(h, "counters", "valve_accepted"));
      for (const char* c :
           {"valve_rejected_corrupt", "valve_rejected_repeated", "valve_rejected_wrong_frame", "valve_decode_errors"}) {
        EXPECT_EQ(named(h, "counters", c), 0.0) << c;
      }
    } else if (svc->string == "dozer-control") {
      control_gauges = std::isfinite(named(h, "gauges", "loop_jitter_p99_us")) &&
                       std::isfinite(named(h, "gauges", "loop_compute_p99_us")) &&
                       std::isfinite(named(h, "counters", "loop_overruns"));
      EXPECT_EQ(named(h, "counters", "nmea_rejected"), 0.0);
      EXPECT_EQ(named(h, "counters", "valve_send_failed"), 0.0);
    }
  }
  EXPECT_TRUE(control_gauges) << "dozer-control's Health without loop_jitter_p99_us/loop_compute_p99_us/loop_overruns";
  ASSERT_GE(accepted.size(), 4U) << health_spy.transcript();
  const double span = accepted.back().first - accepted.front().first;
  const double rate = (accepted.back().second - accepted.front().second) / span;
  std::cout << "valve frames accepted by dozer-sim: " << rate << " Hz over " << span << " s of plant time\n";
  EXPECT_GE(span, 2.0);
  EXPECT_NEAR(rate, 200.0, 20.0);

  // The run ends by itself (--duration); control then loses its sensors (FAULT, neutral).
  const auto sim_end = sim.wait_exit(milliseconds(30000));
  ASSERT_TRUE(sim_end.has_value()) << "dozer-sim did not finish";
  EXPECT_TRUE(sim_end->exited && sim_end->exit_code == 0) << sim_end->describe();
  EXPECT_TRUE(control.wait_for_line(std::regex("mode FAULT"), milliseconds(3000)));
  const auto st = control.stop(milliseconds(3000));
  EXPECT_TRUE(st.exited && st.exit_code == 0) << st.describe();
  ASSERT_TRUE(control.wait_drained(milliseconds(2000)));

  std::string error;
  const auto meta = parse_json(slurp(run / "meta.json"), &error);
  ASSERT_TRUE(meta.has_value()) << error;
  const JsonValue& c = *meta->find("counters");
  const double ok = number(c, "valve_accepted");
  const double stale = number(c, "valve_rejected_stale");
  std::cout << "dozer-sim meta.json: valve_accepted " << ok << ", corrupt " << number(c, "valve_rejected_corrupt")
            << ", stale " << stale << ", repeated " << number(c, "valve_rejected_repeated") << ", skipped "
            << number(c, "valve_rejected_skipped") << "; sim loop overruns " << number(c, "loop_overruns")
            << " of " << number(c, "loop_cycles") << "\n";
  // 200 Hz from STANDBY (≈ 0.3 s after the first frames) to the end of the 16 s run.
  EXPECT_GT(ok, 0.9 * 200.0 * 14.0);
  // Counter and CRC valid on every frame: none corrupt, repeated or of the wrong kind.
  for (const char* k :
       {"valve_rejected_corrupt", "valve_rejected_repeated", "valve_rejected_wrong_frame", "valve_decode_errors"}) {
    EXPECT_EQ(number(c, k), 0.0) << k;
  }
  // A frame the scheduler held back > 50 ms is stale by design, and the one after it then
  // counts as skipped; on a loaded machine a few may be.
  EXPECT_LE(stale + number(c, "valve_rejected_skipped"), 0.005 * ok);

  const auto timing = control.wait_for_line(std::regex("loop timing:"), milliseconds(100));
  ASSERT_TRUE(timing) << control.transcript();
  const double cycles = field(timing->text, "cycles ");
  const double overruns = field(timing->text, "overruns ");
  EXPECT_GT(cycles, 200.0 * 14.0);
  EXPECT_GE(overruns, 0.0);
  std::cout << "control: " << timing->text << "\n"
            << "loop: jitter p50/p99 " << field(timing->text, "jitter p50 ") << "/"
            << field(timing->text, " p99 ") << " us, overruns " << overruns << " of " << cycles
            << " cycles\n";
  for (const auto& l : control.lines()) {
    if (l.text.find("rt: ") != std::string::npos) std::cout << "control: " << l.text << "\n";
  }
  fs::remove_all(run);
}

}  // namespace
}  // namespace dozer::itest
