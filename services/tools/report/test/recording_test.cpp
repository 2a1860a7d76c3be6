// closedloop::load_run on small synthetic run folders of both kinds; expected values derived by
// hand in the comments.
#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "dozer/closedloop/recording.hpp"
#include "dozer/report/report.hpp"

namespace fs = std::filesystem;
using namespace dozer::closedloop;

namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("dozer_recording_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void write(const fs::path& f, const std::string& text) {
  fs::create_directories(f.parent_path());
  std::ofstream(f) << text;
}

const char* kControlHeader =
    "t,distance,mode,subtask,engaged,c_L_raw,c_L_filtered,alpha,c_Ld,slip_left,slip_right,z_d,zdot_d,z_G,dzG_ds,"
    "z_edge,z_edge_true,valve,feedforward_active,faults,compute_us,path_age\n";

// Five records 20 ms apart, 0.01 m apart; engaged from the second. Filtered c_L 0.3 0.5 0.6 0.4
// 0.5 against c_Ld 0.5: reached at the second record (0.5 ≥ 0.5); after it the errors are
// 0, 0.1, −0.1, 0 → RMS √(0.02 / 4) = 0.0707107, overshoot 0.1. Slip max 0.2 (record 4, right).
// Edge − z_d: 0.01, 0, −0.01, 0.02 → RMS √(0.0006 / 4) = 0.0122474.
fs::path in_process_folder() {
  const fs::path d = fresh_dir("inproc");
  write(d / "control.csv", std::string(kControlHeader) +
                               "0.02,1.00,1,0,0,0.2,0.3,0.1,0.5,0.01,0.02,0,0,0,0,0,0,0,0,0,10,0\n"
                               "0.04,1.01,2,1,1,0.6,0.5,0.2,0.5,0.05,0.04,-0.10,0,-0.1,0,-0.09,-0.09,0.5,1,0,11,0.5\n"
                               "0.06,1.02,2,1,1,0.7,0.6,0.3,0.5,0.10,0.12,-0.10,0,-0.1,0,-0.10,-0.10,0.5,1,0,12,0.52\n"
                               "0.08,1.03,3,2,1,0.3,0.4,0.4,0.5,0.15,0.20,-0.10,0,-0.1,0,-0.11,-0.11,-0.5,1,8,13,0.54\n"
                               "0.10,1.04,3,2,1,0.5,0.5,0.5,0.5,0.10,0.10,-0.10,0,-0.1,0,-0.08,-0.08,-0.5,1,0,14,0.56\n");
  write(d / "summary.json",
        "{\n  \"soil_moved_m3\": 1.25,\n  \"map_rmse_m\": 0.0085,\n  \"lidar_to_path_latency_ms\": {\"p50\": 55, "
        "\"p99\": 60},\n  \"loop_overruns\": 3,\n  \"loop_compute_us_p99\": 12.7\n}\n");
  write(d / "profile_before.csv", "s,x,y,z_surface,z_frozen\n0,0,0,0,-0.4\n0.05,0.05,0,0.001,-0.399\n");
  write(d / "map.csv", "x,y,z,variance,count\n1.1,0.1,0.02,0.0001,4\n");
  return d;
}

}  // namespace

TEST(Recording, DetectsBothKindsAndRejectsOtherFolders) {
  const fs::path d = fresh_dir("detect");
  try {
    detect_run_kind(d);
    FAIL() << "an empty folder is not a run folder";
  } catch (const RunFolderError& e) {
    EXPECT_NE(std::string(e.what()).find("not a run folder"), std::string::npos) << e.what();
  }
  EXPECT_THROW(detect_run_kind(d / "missing"), RunFolderError);
  write(d / "control-status.jsonl", "");
  EXPECT_EQ(detect_run_kind(d), RunKind::kLive);
  write(d / "control.csv", kControlHeader);
  EXPECT_EQ(detect_run_kind(d), RunKind::kInProcess);
}

TEST(Recording, InProcessFolderGivesTheHandDerivedSummary) {
  const fs::path d = in_process_folder();
  const RunRecording rec = load_run(d, 0.15, 0.005);
  EXPECT_EQ(rec.kind, RunKind::kInProcess);
  ASSERT_EQ(rec.series.rows.size(), 5u);
  EXPECT_FALSE(rec.series.rows[0].engaged);
  EXPECT_TRUE(rec.series.rows[1].engaged);
  EXPECT_EQ(rec.series.rows[3].faults, 8u);
  EXPECT_EQ(rec.series.rows[3].subtask, 2);
  EXPECT_DOUBLE_EQ(rec.series.rows[4].path_age, 0.56);
  ASSERT_EQ(rec.profile_before.size(), 2u);
  EXPECT_DOUBLE_EQ(rec.profile_before[1].z_frozen, -0.399);

  const Summary s = summarize(rec);
  EXPECT_TRUE(s.reached);
  EXPECT_NEAR(s.t_reached, 0.04, 1e-12);
  EXPECT_NEAR(s.distance_m, 0.04, 1e-12);
  EXPECT_NEAR(s.load_rms_error, std::sqrt(0.02 / 4.0), 1e-12);
  EXPECT_NEAR(s.load_max_overshoot, 0.1, 1e-12);
  EXPECT_NEAR(s.slip_max, 0.2, 1e-12);
  EXPECT_NEAR(s.full_slip_s, 0.02, 1e-12);  // only record 4 (0.2 > 0.15), until record 5
  EXPECT_NEAR(s.edge_rmse_m, std::sqrt(0.0006 / 4.0), 1e-12);
  EXPECT_EQ(s.fault_flags, 8u);  // the stale-path flag of record 4
  EXPECT_EQ(s.faults, 0u);       // never in FAULT mode
  EXPECT_NEAR(s.path_age_max_s, 0.56, 1e-12);
  // From the run's summary.json: the folder has no per-cycle series for these.
  EXPECT_DOUBLE_EQ(s.soil_moved_m3, 1.25);
  EXPECT_DOUBLE_EQ(s.map_rmse_m, 0.0085);
  EXPECT_DOUBLE_EQ(s.latency_p50_ms, 55.0);
  EXPECT_DOUBLE_EQ(s.latency_p99_ms, 60.0);
  EXPECT_EQ(s.loop_overruns, 3u);
  EXPECT_DOUBLE_EQ(s.loop_compute_us_p99, 12.7);
  EXPECT_EQ(rec.notes.size(), 5u);

  const auto cells = load_map_csv(d / "map.csv");
  ASSERT_EQ(cells.size(), 1u);
  EXPECT_EQ(cells[0].count, 4u);
  EXPECT_DOUBLE_EQ(cells[0].z, 0.02);
}

TEST(Recording, MalformedControlCsvNamesFileLineAndColumn) {
  const fs::path d = fresh_dir("bad");
  write(d / "control.csv", std::string(kControlHeader) + "0.02,1.00,1,0,0,0.2,abc,0.1,0.5,0,0,0,0,0,0,0,0,0,0,0,10,0\n");
  try {
    load_run(d);
    FAIL() << "a bad value must be rejected";
  } catch (const RunFolderError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("control.csv:2"), std::string::npos) << m;
    EXPECT_NE(m.find("c_L_filtered"), std::string::npos) << m;
    EXPECT_NE(m.find("'abc'"), std::string::npos) << m;
  }
  write(d / "control.csv", "t,distance\n0,0\n");
  try {
    load_run(d);
    FAIL() << "a missing column must be rejected";
  } catch (const RunFolderError& e) {
    EXPECT_NE(std::string(e.what()).find("no column 'mode'"), std::string::npos) << e.what();
  }
}

namespace {

constexpr long long kEpoch = 1700000000000000000LL;

std::string stamp(double t) {
  const long long ns = kEpoch + static_cast<long long>(std::llround(t * 1e9));
  return "{\"sec\":" + std::to_string(ns / 1000000000LL) + ",\"nanosec\":" + std::to_string(ns % 1000000000LL) + "}";
}

std::string status(std::uint64_t cycle, double t, double c_l, double slip_r, double z_edge, const std::string& alpha,
                   int overruns, double compute_us) {
  return "{\"_topic\":\"rt/dozer/control/status\",\"_stamp_ns\":0,\"data\":{\"header\":{\"stamp\":" + stamp(t) +
         ",\"frame_id\":\"I\"},\"cycle\":" + std::to_string(cycle) +
         ",\"mode\":2,\"subtask\":1,\"c_L_raw\":0.5,\"c_L_filtered\":" + std::to_string(c_l) +
         ",\"alpha\":" + alpha + ",\"c_Ld\":0.5,\"slip_left\":0.01,\"slip_right\":" + std::to_string(slip_r) +
         ",\"distance\":0.0,\"z_d\":-0.05,\"zdot_d\":0,\"z_G\":-0.04,\"dzG_ds\":0,\"z_edge\":" + std::to_string(z_edge) +
         ",\"valve_command\":0.1,\"feedforward_enabled\":true,\"feedforward_active\":true,\"fault_flags\":0,"
         "\"loop_jitter_us\":3,\"loop_compute_us\":" + std::to_string(compute_us) +
         ",\"loop_overruns\":" + std::to_string(overruns) + "}}\n";
}

std::string path(std::uint64_t seq, double t, bool valid, double lidar_t) {
  return "{\"_topic\":\"rt/dozer/reference/nominal_path\",\"data\":{\"header\":{\"stamp\":" + stamp(t) +
         ",\"frame_id\":\"I\"},\"seq\":" + std::to_string(seq) +
         ",\"start\":{\"x\":0,\"y\":0,\"z\":0},\"heading\":0,\"segments\":[],\"s_end\":0,\"start_constraint\":0,"
         "\"start_z\":0,\"start_dzds\":0,\"confidence\":0.9,\"valid\":" + (valid ? "true" : "false") +
         ",\"invalid_reason\":\"\",\"newest_lidar_stamp\":" + stamp(lidar_t) + "}}\n";
}

// Truth at 0.5 m/s: distance = 0.5 t; edge z = −0.01 t; operator engaged (mode 2) from t = 1 to
// t = 3; soil moved 0 → 0.3 bank m³.
fs::path live_folder() {
  const fs::path d = fresh_dir("live");
  write(d / "sim" / "meta.json", "{\"scenario\": \"gentle\", \"epoch_ns\": " + std::to_string(kEpoch) + "}\n");
  write(d / "sim" / "truth.csv",
        "t,distance,x,y,z,roll,pitch,yaw,edge_x,edge_y,edge_z,beta,load_force,c_l,slip_l,slip_r,pile_volume,"
        "soil_moved,spool,spool_command,valve_timed_out,mode\n"
        "0,0,0,0,0,0,0,0,3,0,0,0,0,0,0,0,0,0,0,0,0,1\n"
        "1,0.5,0.5,0,0,0,0,0,3.5,0,-0.01,0,0,0,0,0,0,0.1,0,0,0,2\n"
        "2,1.0,1.0,0,0,0,0,0,4.0,0,-0.02,0,0,0,0,0,0,0.2,0,0,0,2\n"
        "3,1.5,1.5,0,0,0,0,0,4.5,0,-0.03,0,0,0,0,0,0,0.25,0,0,0,3\n"
        "4,2.0,2.0,0,0,0,0,0,5.0,0,-0.04,0,0,0,0,0,0,0.3,0,0,0,3\n");
  // Statuses at t = 0.5, 1.5, 2.0 (twice: a duplicate by cycle), 2.5, 3.5, the last line torn.
  write(d / "control-status.jsonl",
        status(100, 0.5, 0.3, 0.02, -0.004, "0.1", 1, 20) + status(300, 1.5, 0.45, 0.05, -0.05, "\"nan\"", 1, 22) +
            status(400, 2.0, 0.6, 0.20, -0.04, "0.3", 2, 30) + status(400, 2.0, 0.6, 0.20, -0.04, "0.3", 2, 30) +
            status(500, 2.5, 0.4, 0.05, -0.06, "0.3", 4, 24) + status(700, 3.5, 0.5, 0.0, 0.0, "0.3", 5, 21) +
            "{\"_topic\":\"rt/dozer/control/status\",\"data\":{\"hea");
  // Paths: valid at 1.2 (lidar 1.15 → 50 ms), invalid at 2.2, valid at 3.2 (lidar 3.1 → 100 ms),
  // valid at 3.9 with no newer frame (times no frame), valid at 4.5 with a newer one but fitted
  // after the simulator's end at 4 (not timed either).
  write(d / "nominal-path.jsonl", path(1, 1.2, true, 1.15) + path(2, 2.2, false, 2.1) + path(3, 3.2, true, 3.1) +
                                      path(4, 3.9, true, 3.1) + path(5, 4.5, true, 3.95));
  const auto vehicle = [](double t, double x, int loc) {
    return "{\"_topic\":\"rt/dozer/state/vehicle\",\"data\":{\"header\":{\"stamp\":" + stamp(t) +
           ",\"frame_id\":\"I\"},\"seq\":1,\"pose_IE\":{\"position\":{\"x\":" + std::to_string(x) +
           ",\"y\":0.5,\"z\":-0.02},\"orientation\":{\"w\":1,\"x\":0,\"y\":0,\"z\":0}},\"speed_V\":0.45,"
           "\"gnss_quality\":4,\"localization_status\":" + std::to_string(loc) + "}}\n";
  };
  write(d / "vehicle-state.jsonl", vehicle(1.0, 3.5, 2) + vehicle(0.5, 3.25, 1));
  return d;
}

}  // namespace

TEST(Recording, LiveFolderAlignsStatusWithTruthAndPaths) {
  const RunRecording rec = load_run(live_folder(), 0.15, 0.005);
  EXPECT_EQ(rec.kind, RunKind::kLive);
  EXPECT_EQ(rec.scenario, "gentle");
  ASSERT_EQ(rec.series.rows.size(), 5u);  // the duplicate and the torn line dropped
  const auto& r = rec.series.rows;
  EXPECT_NEAR(r[0].t, 0.5, 1e-9);
  EXPECT_NEAR(r[1].distance, 0.75, 1e-9);      // truth at t = 1.5
  EXPECT_NEAR(r[1].z_edge_true, -0.015, 1e-9);
  EXPECT_TRUE(std::isnan(r[1].alpha));         // "nan" from dozer-spy
  EXPECT_FALSE(r[0].engaged);                  // operator mode 1 at 0.5
  EXPECT_TRUE(r[1].engaged);
  EXPECT_TRUE(r[3].engaged);                   // t = 2.5, mode 2 (row at t = 2)
  EXPECT_FALSE(r[4].engaged);                  // t = 3.5, finished
  EXPECT_DOUBLE_EQ(r[0].path_age, 0.0);        // no path yet
  EXPECT_NEAR(r[2].path_age, 0.8, 1e-9);       // t 2.0 − path 1 at 1.2
  EXPECT_NEAR(r[3].path_age, 1.3, 1e-9);       // the invalid path at 2.2 is not used
  EXPECT_NEAR(r[4].path_age, 0.3, 1e-9);       // path 3 at 3.2
  ASSERT_EQ(rec.series.lidar_to_path_latency.size(), 2u) << "paths 4 and 5 time no frame";
  ASSERT_EQ(rec.edge_estimates.size(), 2u);  // sorted by stamp
  EXPECT_NEAR(rec.edge_estimates[0].t, 0.5, 1e-9);
  EXPECT_EQ(rec.edge_estimates[0].localization, 1);
  EXPECT_DOUBLE_EQ(rec.edge_estimates[1].x, 3.5);
  EXPECT_DOUBLE_EQ(rec.edge_estimates[1].y, 0.5);

  const Summary s = summarize(rec);
  // Engaged records 1..3 (t 1.5, 2.0, 2.5); reached at t 2.0 (0.6 ≥ 0.5): errors 0.1, −0.1 →
  // RMS 0.1; slip max 0.2 > s0 for 2.5 − 2.0 = 0.5 s; edge − z_d 0.01, −0.01 → RMS 0.01.
  EXPECT_TRUE(s.reached);
  EXPECT_NEAR(s.t_reached, 2.0, 1e-9);
  EXPECT_NEAR(s.load_rms_error, 0.1, 1e-6);
  EXPECT_NEAR(s.slip_max, 0.2, 1e-6);
  EXPECT_NEAR(s.full_slip_s, 0.5, 1e-9);
  EXPECT_NEAR(s.edge_rmse_m, 0.01, 1e-9);
  EXPECT_NEAR(s.distance_m, 1.75 - 0.25, 1e-9);  // truth distance at 3.5 − at 0.5
  EXPECT_NEAR(s.latency_p50_ms, 50.0, 1e-6);
  EXPECT_NEAR(s.latency_p99_ms, 100.0, 1e-6);
  EXPECT_EQ(s.loop_overruns, 4u);                // counter 5 − 1
  EXPECT_NEAR(s.loop_compute_us_p99, 30.0, 1e-9);
  EXPECT_NEAR(s.soil_moved_m3, 0.3, 1e-12);
}

// ControlStatus with path_taken_stamp / path_lidar_stamp (t_taken, t_lidar [s] from the epoch; 0: none).
static std::string with_path_stamps(std::string line, double t_taken, double t_lidar) {
  const auto at = line.rfind("}}");
  const auto st = [](double t) { return t == 0.0 ? std::string("{\"sec\":0,\"nanosec\":0}") : stamp(t); };
  line.insert(at, ",\"path_lidar_stamp\":" + st(t_lidar) + ",\"path_taken_stamp\":" + st(t_taken));
  return line;
}

TEST(Recording, LiveLatencyIsWhenControlTookThePathWhereItSaysSo) {
  // dozer-control's own word: path 1 (lidar 1.15) taken at 1.23 → 80 ms; path 3 (lidar 3.1)
  // taken at 3.26 → 160 ms; the same taking seen again is one sample. Without the fields (older
  // recordings) the publish stamps of nominal-path.jsonl give 50 and 100 ms (test above).
  const fs::path d = live_folder();
  write(d / "control-status.jsonl",
        with_path_stamps(status(100, 0.5, 0.3, 0.02, -0.004, "0.1", 1, 20), 0.0, 0.0) +
            with_path_stamps(status(300, 1.5, 0.45, 0.05, -0.05, "0.1", 1, 22), 1.23, 1.15) +
            with_path_stamps(status(400, 2.0, 0.6, 0.20, -0.04, "0.3", 2, 30), 1.23, 1.15) +
            with_path_stamps(status(700, 3.5, 0.5, 0.0, 0.0, "0.3", 5, 21), 3.26, 3.1));
  const RunRecording rec = load_run(d, 0.15, 0.005);
  ASSERT_EQ(rec.series.lidar_to_path_latency.size(), 2u);
  EXPECT_NEAR(rec.series.lidar_to_path_latency[0], 0.08, 1e-6);
  EXPECT_NEAR(rec.series.lidar_to_path_latency[1], 0.16, 1e-6);
  const Summary s = summarize(rec);
  EXPECT_NEAR(s.latency_p50_ms, 80.0, 1e-3);
  EXPECT_NEAR(s.latency_p99_ms, 160.0, 1e-3);
  EXPECT_TRUE(std::any_of(rec.notes.begin(), rec.notes.end(),
                          [](const std::string& n) { return n.find("path_taken_stamp") != std::string::npos; }));
}

TEST(Recording, LiveFolderWithoutTruthIsRejectedNamingTheFile) {
  const fs::path d = fresh_dir("live_notruth");
  write(d / "control-status.jsonl", status(1, 0.5, 0.3, 0.0, 0.0, "0.1", 0, 10));
  try {
    load_run(d);
    FAIL() << "live runs need sim/truth.csv";
  } catch (const RunFolderError& e) {
    EXPECT_NE(std::string(e.what()).find("truth.csv"), std::string::npos) << e.what();
  }
}

TEST(Recording, TruthIsInterpolatedAndClamped) {
  std::vector<TruthRow> t(2);
  t[0].t = 0.0;
  t[1].t = 2.0;
  t[1].distance = 1.0;
  t[1].edge_z = -0.2;
  EXPECT_NEAR(truth_at(t, 0.5).distance, 0.25, 1e-12);
  EXPECT_NEAR(truth_at(t, 1.5).edge_z, -0.15, 1e-12);
  EXPECT_DOUBLE_EQ(truth_at(t, -1.0).distance, 0.0);
  EXPECT_DOUBLE_EQ(truth_at(t, 9.0).distance, 1.0);
}

TEST(Report, LiveFolderGetsItsSummaryJsonAndAnHtmlWithoutTheMapFigure) {
  const fs::path d = live_folder();
  dozer::report::ReportOptions o;
  o.plots = false;  // scripts and data only; the gnuplot run is ReportRun's
  const auto res = dozer::report::write_report(load_run(d), o);
  EXPECT_TRUE(res.wrote_summary);
  std::ifstream in(d / "summary.json");
  std::stringstream text;
  text << in.rdbuf();
  const std::string json = text.str();
  EXPECT_NE(json.find("\"load_rms_error\": 0.1,"), std::string::npos) << json;
  EXPECT_NE(json.find("\"soil_moved_m3\": 0.3,"), std::string::npos) << json;
  ASSERT_EQ(res.figures.size(), 4u);  // no map.csv, no map-store/
  std::ifstream h(d / "report.html");
  std::stringstream html;
  html << h.rdbuf();
  for (const auto& f : res.figures) EXPECT_NE(html.str().find("src=\"" + f + "\""), std::string::npos) << f;
  EXPECT_NE(html.str().find("no map.csv or map-store/"), std::string::npos);
  EXPECT_TRUE(fs::exists(d / "figures" / "a_terrain.gp"));
  EXPECT_TRUE(fs::exists(d / "figures" / "control.dat"));
}

TEST(Report, LinksTheRunsMcapRecording) {
  const fs::path d = live_folder();
  std::ofstream(d / "recording.mcap") << std::string(1500000, 'x');
  dozer::report::ReportOptions o;
  o.plots = false;
  dozer::report::write_report(load_run(d), o);
  std::ifstream h(d / "report.html");
  std::stringstream html;
  html << h.rdbuf();
  EXPECT_NE(html.str().find("<a href=\"recording.mcap\">recording.mcap</a> (1.5 MB)"), std::string::npos)
      << html.str();
}

TEST(Report, CompareSummariesNamesTheKeysOutsideTheTolerance) {
  const std::string a = R"({"x": 1.0, "y": {"p50": 2.0}, "b": true, "only_a": 1})";
  const std::string b = R"({"x": 1.0005, "y": {"p50": 2.1}, "b": true})";
  // x: |Δ| 5e-4 ≤ 1e-6 + 1e-3·1.0005; y.p50: 0.1 > 1e-6 + 1e-3·2.1.
  const auto d = dozer::report::compare_summaries(a, b, 1e-3, 1e-6);
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d[0], "y.p50 (2.0 vs 2.1)");
  EXPECT_EQ(d[1], "only_a (missing in the second)");
  EXPECT_TRUE(dozer::report::compare_summaries(a, b, 1e-3, 1e-6, {{"y.p50", 0.05}}).size() == 1u);
}
