// Fault matrix, an obstacle in the blade's path (issue 12 deliverables 6 and 7): dozer-sim,
// dozer-mapping and dozer-control in one private network namespace, in real time, on
// config/scenarios/obstacle.yaml (a person, a 0.5 m × 0.5 m × 1.8 m box, on the pass line at
// x = 20 m). The simulated lidar sees it, mapping's obstacle layer flags it in the nominal path,
// and control must leave AUTO and hold the blade with the edge at least kStatedDistance short
// of the object's face (docs/control.md §Obstacle rule), ControlStatus telling the operator why
// (FAULT_OBSTACLE, obstacle_distance), and never re-engage by itself.
//
// Measured from the sim's own records (run folder: truth.csv, meta.json): the edge's true
// position at the stop, and the time from the object entering the obstacle layer's range
// (15 m from the lidar) to the stop.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "dozer_itest.hpp"
#include "fault_report.hpp"
#include "json.hpp"
#include "spy_json.hpp"

namespace dozer::itest {
namespace {

namespace fs = std::filesystem;
using faults::FaultCase;
using std::chrono::milliseconds;

constexpr std::uint32_t kObstacleFlag = 1024;  // ControlStatus_Constants FAULT_OBSTACLE
constexpr double kStatedDistance = 2.5;        // [m] docs/control.md §Obstacle rule
constexpr double kFaceX = 19.75;               // [m] obstacle.yaml: centre x 20, size_x 0.5
constexpr double kLidarAheadOfV = 0.8;         // [m] dh13k mounts.lidar p_VS_V.x
constexpr double kLayerRange = 15.0;           // [m] config/mapping.yaml obstacle.max_range

// header.stamp of a sample [s].
double stamp_of(const JsonValue& d) {
  const JsonValue* h = d.find("header");
  const JsonValue* s = h != nullptr ? h->find("stamp") : nullptr;
  return number(s, "sec") + 1e-9 * number(s, "nanosec");
}

std::vector<JsonValue> samples(const Process& spy) {
  std::vector<JsonValue> out;
  for (const auto& line : spy.lines()) {
    if (line.stream != Stream::kStdout || line.text.empty()) continue;
    if (auto v = parse_json(line.text)) out.push_back(sample_data(*v));
  }
  return out;
}

struct TruthRow {
  double t = 0.0, x = 0.0, yaw = 0.0, edge_x = 0.0;
};

// The sim's truth.csv: t [s plant time], V's x and yaw, the edge's x.
std::vector<TruthRow> load_truth(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  {
    std::stringstream h(line);
    for (std::string c; std::getline(h, c, ',');) names.push_back(c);
  }
  const auto col = [&](const std::string& n) {
    return static_cast<std::size_t>(std::find(names.begin(), names.end(), n) - names.begin());
  };
  const std::size_t ct = col("t"), cx = col("x"), cyaw = col("yaw"), ce = col("edge_x");
  std::vector<TruthRow> rows;
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream s(line);
    for (std::string c; std::getline(s, c, ',');) v.push_back(std::atof(c.c_str()));
    if (v.size() <= std::max({ct, cx, cyaw, ce})) continue;
    rows.push_back({v[ct], v[cx], v[cyaw], v[ce]});
  }
  return rows;
}

const TruthRow* truth_at(const std::vector<TruthRow>& rows, double t) {
  const TruthRow* best = nullptr;
  for (const TruthRow& r : rows) {
    if (best == nullptr || std::abs(r.t - t) < std::abs(best->t - t)) best = &r;
  }
  return best;
}

TEST(FaultObstacle, PersonInTheBladePathStopsAutoShortOfItAndNeverReengages) {
  NetNamespace ns("obstacle");
  const fs::path run = fs::path(DOZER_BINARY_DIR) / "faults" / "obstacle-run";
  fs::remove_all(run);
  fs::create_directories(run);

  Process mapping("dozer-mapping", service_command(kMapping, {"--set", "store.directory=off"}),
                  in_namespace(ns));
  ASSERT_TRUE(mapping.wait_for_line(std::regex("started"), milliseconds(15000)));
  Process control("dozer-control", service_command(kControl), in_namespace(ns));
  ASSERT_TRUE(control.wait_for_line(std::regex("rt loop running"), milliseconds(15000)));
  SpawnOptions quiet = in_namespace(ns);
  quiet.transcript_on_failure = false;
  Process status_spy("status-spy",
                     {binary("dozer-spy"), "echo", "rt/dozer/control/status", "--timeout", "120"},
                     quiet);
  Process path_spy(
      "path-spy",
      {binary("dozer-spy"), "echo", "rt/dozer/reference/nominal_path", "--timeout", "120"}, quiet);
  ASSERT_TRUE(
      status_spy.wait_for_line(std::regex("\"_topic\""), milliseconds(20000), Stream::kStdout));

  // obstacle.yaml: 1 s standstill, 0.4 m/s, engage at 2 m; the stop comes near t = 36 s. The
  // plant thread runs SCHED_FIFO below control's loop (tests/integration_control).
  Process sim("dozer-sim",
              {binary("dozer-sim"), "--config", source_path("config/sim.yaml"), "--scenario",
               source_path("config/scenarios/obstacle.yaml"), "--duration", "42", "--out",
               (run / "sim").string(), "--set", "sim.realtime.fifo_priority=70", "--set",
               "sim.realtime.lock_memory=true"},
              in_namespace(ns));
  ASSERT_TRUE(control.wait_for_line(std::regex("mode STANDBY"), milliseconds(20000)));
  ASSERT_TRUE(sim.wait_for_line(std::regex("operator: engage at t="), milliseconds(30000)));
  ASSERT_TRUE(
      control.wait_for_line(std::regex("mode AUTO_(LOADING|CARRYING)"), milliseconds(10000)));
  const auto sim_end = sim.wait_exit(milliseconds(90000));
  ASSERT_TRUE(sim_end.has_value()) << "dozer-sim did not finish within 90 s";
  EXPECT_TRUE(sim_end->exited && sim_end->exit_code == 0) << sim_end->describe();
  for (Process* spy : {&status_spy, &path_spy}) {
    spy->stop(milliseconds(2000));
    spy->wait_drained(milliseconds(2000));
  }
  const auto st_c = control.stop(milliseconds(3000));
  EXPECT_TRUE(st_c.exited && st_c.exit_code == 0) << st_c.describe();
  const auto st_m = mapping.stop(milliseconds(3000));
  EXPECT_TRUE(st_m.exited && st_m.exit_code == 0) << st_m.describe();

  // The sim's clock: plant time t ↔ stamps (epoch_ns + t).
  std::ifstream meta_in(run / "sim" / "meta.json");
  std::stringstream meta_text;
  meta_text << meta_in.rdbuf();
  const auto meta = parse_json(meta_text.str());
  ASSERT_TRUE(meta.has_value()) << "no sim meta.json";
  const double epoch = number(&*meta, "epoch_ns") * 1e-9;
  const std::vector<TruthRow> truth = load_truth(run / "sim" / "truth.csv");
  ASSERT_FALSE(truth.empty());

  double t_in_range = -1.0;  // [s] plant time
  for (const TruthRow& r : truth) {
    if (kFaceX - (r.x + kLidarAheadOfV * std::cos(r.yaw)) <= kLayerRange) {
      t_in_range = r.t;
      break;
    }
  }
  double t_flag = -1.0;
  for (const JsonValue& p : samples(path_spy)) {
    const JsonValue* o = p.find("obstacle");
    if (o != nullptr && o->boolean) {
      t_flag = stamp_of(p) - epoch;
      break;
    }
  }

  const std::vector<JsonValue> status = samples(status_spy);
  ASSERT_GT(status.size(), 100U);
  bool was_auto = false, stopped = false, auto_after = false, valve_after = false;
  double t_stop = 0.0, reported = std::nan(""), min_auto_distance = 1e9;
  for (const JsonValue& s : status) {
    const int mode = static_cast<int>(number(&s, "mode"));
    const auto flags = static_cast<std::uint32_t>(number(&s, "fault_flags"));
    const double t = stamp_of(s) - epoch;
    const bool is_auto = mode == 2 || mode == 3;
    if (is_auto) {
      if (const TruthRow* r = truth_at(truth, t))
        min_auto_distance = std::min(min_auto_distance, kFaceX - r->edge_x);
    }
    if (!stopped && was_auto && mode == 1 && (flags & kObstacleFlag) != 0) {
      stopped = true;
      t_stop = t;
      reported = number(&s, "obstacle_distance");
    } else if (stopped) {
      auto_after = auto_after || is_auto;
      valve_after = valve_after || number(&s, "valve_command") != 0.0;
      // Latched in STANDBY (when the sim ends, stale sensors put control in FAULT, which
      // shows its own cause).
      if (mode == 1) {
        EXPECT_NE(flags & kObstacleFlag, 0u)
            << "t = " << t << ": FAULT_OBSTACLE latched after the stop";
      }
    }
    was_auto = was_auto || is_auto;
  }
  ASSERT_TRUE(was_auto);
  const TruthRow* at_stop = stopped ? truth_at(truth, t_stop) : nullptr;
  const double distance = at_stop != nullptr ? kFaceX - at_stop->edge_x : std::nan("");
  std::cout << "object within " << kLayerRange << " m of the lidar at t = " << t_in_range
            << " s, flagged in a path at " << t_flag << " s, AUTO left at " << t_stop
            << " s with the edge " << distance << " m from its face (control's estimate "
            << reported << " m), nearest in AUTO " << min_auto_distance << " m\n";

  EXPECT_TRUE(stopped) << "control never left AUTO for the person (nearest in AUTO: "
                       << min_auto_distance << " m)";
  EXPECT_GE(distance, kStatedDistance);
  EXPECT_GE(min_auto_distance, kStatedDistance);
  EXPECT_FALSE(auto_after) << "AUTO again without a fresh engage";
  EXPECT_FALSE(valve_after) << "the valve moved after the stop";

  FaultCase c;
  c.id = "obstacle.person_ahead";
  c.group = "Obstacle";
  c.fault =
      "a person (0.5 × 0.5 × 1.8 m) standing on the pass line ahead of the blade, engaged at 0.4 "
      "m/s";
  c.detected = stopped;
  c.t_detect_ms =
      stopped && t_in_range >= 0.0 ? 1e3 * (t_stop - t_in_range) : faults::kNotApplicable;
  c.t_neutral_ms = c.t_detect_ms;  // the same ControlStatus: STANDBY, valve_command 0
  c.mode = stopped ? "STANDBY" : "AUTO";
  char sees[200];
  std::snprintf(sees, sizeof sees,
                "FAULT_OBSTACLE, obstacle_distance %.2f m; edge %.2f m from it at the stop (stop "
                "distance 3 m)",
                reported, distance);
  c.operator_sees = sees;
  c.map_lost = "none";
  c.self_engaged = auto_after;
  c.hang = false;
  char note[200];
  std::snprintf(
      note, sizeof note,
      "time is from the object within 15 m of the lidar; mapping flagged it %.1f s before the stop",
      t_stop - t_flag);
  c.note = note;
  faults::record(c);
}

}  // namespace
}  // namespace dozer::itest
