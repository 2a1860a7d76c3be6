// compute_summary on hand-made series: every figure against a hand-derived value.
#include "dozer/closedloop/summary.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace dozer::closedloop {
namespace {

// 0.1 m per record at 0.5 m/s (0.2 s apart), engaged from record 2 on.
RunSeries base(int n) {
  RunSeries s;
  for (int i = 0; i < n; ++i) {
    ControlRecord r;
    r.t = 0.2 * i;
    r.distance = 0.1 * i;
    r.engaged = i >= 2;
    r.c_Ld = 0.5;
    s.rows.push_back(r);
  }
  return s;
}

TEST(Summary, LoadFiguresStartWhenTheTargetIsFirstReached) {
  RunSeries s = base(6);
  // c_L: 0.9 before engaging (ignored), 0.3 engaged below target (ignored), then 0.5, 0.6, 0.4, 0.5.
  const double c[] = {0.9, 0.9, 0.3, 0.5, 0.6, 0.4};
  for (int i = 0; i < 6; ++i) s.rows[static_cast<std::size_t>(i)].c_L_filtered = c[i];
  s.rows.push_back(s.rows.back());
  s.rows.back().t = 1.2;
  s.rows.back().distance = 0.6;
  s.rows.back().c_L_filtered = 0.5;
  const Summary m = compute_summary(s);
  ASSERT_TRUE(m.reached);
  EXPECT_DOUBLE_EQ(m.t_reached, 0.6);
  // Errors after reaching: 0, 0.1, -0.1, 0 → RMS = sqrt(0.02 / 4).
  EXPECT_NEAR(m.load_rms_error, std::sqrt(0.005), 1e-12);
  EXPECT_NEAR(m.load_max_overshoot, 0.1, 1e-12);
  EXPECT_NEAR(m.distance_m, 0.6, 1e-12) << "the whole run";
}

TEST(Summary, SlipEdgeFaultsAndCarrying) {
  RunSeries s = base(5);
  for (auto& r : s.rows) r.c_L_filtered = 0.5;  // reached at the first engaged record (index 2)
  s.rows[0].slip_left = 0.9;                        // before engaging: ignored
  s.rows[3].slip_right = 0.2;                       // > s0 for one 0.2 s interval
  s.rows[2].z_edge = 0.03;                          // edge errors 0.03, -0.03, 0
  s.rows[3].z_edge = -0.03;
  s.rows[3].z_edge_true = 0.04;
  s.rows[4].subtask = 2;
  s.rows[3].faults = 8;  // a stale path in AUTO_LOADING: feedforward off, not a fault
  s.rows[3].mode = 2;
  s.rows[2].mode = 2;
  s.rows[2].feedforward_active = true;
  s.rows[4].faults = 2;  // stale CAN: FAULT mode
  s.rows[4].mode = 4;
  const Summary m = compute_summary(s);
  EXPECT_DOUBLE_EQ(m.slip_max, 0.2);
  EXPECT_NEAR(m.full_slip_s, 0.2, 1e-12);
  EXPECT_NEAR(m.edge_rmse_m, std::sqrt((0.0009 + 0.0009) / 3.0), 1e-12);
  EXPECT_NEAR(m.edge_true_rmse_m, std::sqrt(0.0016 / 3.0), 1e-12);
  EXPECT_TRUE(m.carrying);
  EXPECT_EQ(m.faults, 1u) << "one entry into FAULT";
  EXPECT_EQ(m.fault_flags, 10u);
  EXPECT_EQ(m.fault_records, 2u);
  EXPECT_NEAR(m.feedforward_off_s, 0.2, 1e-12) << "record 3, AUTO without feedforward, until record 4";
}

TEST(Summary, RoughnessOfAParabolaIsItsSecondDerivative) {
  // z_d = 0.05 s² over 2 m: second difference / step² = 0.1 everywhere.
  RunSeries s = base(22);
  for (auto& r : s.rows) {
    r.c_L_filtered = 0.5;
    r.z_d = 0.05 * (r.distance - 0.2) * (r.distance - 0.2);
  }
  s.roughness_step = 0.1;
  EXPECT_NEAR(compute_summary(s).zd_roughness, 0.1, 1e-6);
  for (auto& r : s.rows) r.z_d = -0.05 * r.distance + 1.0;  // a straight line: 0
  EXPECT_NEAR(compute_summary(s).zd_roughness, 0.0, 1e-9);
}

TEST(Summary, ValveReversalsIgnoreTheDeadbandAndCountPer10m) {
  RunSeries s = base(12);  // engaged from 0.2 m to 1.1 m: 0.9 m
  for (auto& r : s.rows) r.c_L_filtered = 0.5;
  const double u[] = {0, 0, 0.5, 0.02, -0.3, -0.01, -0.4, 0.3, 0.3, 0, -0.2, 0.1};
  for (int i = 0; i < 12; ++i) s.rows[static_cast<std::size_t>(i)].valve = u[i];
  // Signs outside ±0.05: + − − + + − + → 4 reversals over 0.9 m.
  EXPECT_NEAR(compute_summary(s).valve_reversals_per_10m, 4.0 * 10.0 / 0.9, 1e-9);
}

TEST(Summary, SpoolFlowReversalsCountOnlyTheSpoolPastItsDeadband) {
  RunSeries s = base(12);  // engaged from 0.2 m to 1.1 m: 0.9 m
  for (auto& r : s.rows) r.c_L_filtered = 0.5;
  // The true spool: inside ±0.1 (the valve's overlap) no oil flows, whatever the command did.
  const double spool[] = {0, 0.15, 0.05, -0.08, 0.12, -0.11, -0.3, 0.09, -0.05, 0.2, 0.1, -0.1};
  for (int i = 0; i < 12; ++i) s.rows[static_cast<std::size_t>(i)].spool_true = spool[i];
  // Flow from record 2 on: + (0.12) − (−0.11) − + (0.2) → 2 reversals over 0.9 m.
  EXPECT_NEAR(compute_summary(s).spool_reversals_per_10m, 2.0 * 10.0 / 0.9, 1e-9);
  s.spool_deadband = 0.2;  // a wider overlap: only −0.3 is flow
  EXPECT_DOUBLE_EQ(compute_summary(s).spool_reversals_per_10m, 0.0);
}

TEST(Summary, PercentilesLatencyOverrunsAndMap) {
  RunSeries s = base(3);
  for (int i = 1; i <= 100; ++i) s.compute_us.push_back(i);  // 1..100 µs
  s.compute_us.push_back(6000.0);                            // one overrun of the 5 ms period
  s.lidar_to_path_latency = {0.10, 0.30, 0.20};
  s.map_errors = {0.03, -0.04};
  const Summary m = compute_summary(s);
  EXPECT_EQ(m.loop_overruns, 1u);
  EXPECT_DOUBLE_EQ(m.loop_compute_us_p99, 100.0);  // rank ceil(0.99 · 101) = 100
  EXPECT_NEAR(m.latency_p50_ms, 200.0, 1e-9);
  EXPECT_NEAR(m.latency_p99_ms, 300.0, 1e-9);
  EXPECT_NEAR(m.map_rmse_m, std::sqrt((0.0009 + 0.0016) / 2.0), 1e-12);
  EXPECT_DOUBLE_EQ(percentile({}, 50.0), 0.0);
}

TEST(Summary, EveryFramesLatencyIsWrittenWhenTheRunHasOne) {
  RunSeries s = base(3);
  EXPECT_EQ(to_json(compute_summary(s)).find("frame_to_path_latency_ms"), std::string::npos)
      << "live runs have no per-frame series: no key, not a 0";
  s.frame_to_path_latency = {0.06, 0.11, 0.06, 0.06};  // fitted after every second frame
  const Summary m = compute_summary(s);
  EXPECT_TRUE(m.has_frame_latency);
  EXPECT_NEAR(m.frame_latency_p50_ms, 60.0, 1e-9);
  EXPECT_NEAR(m.frame_latency_p99_ms, 110.0, 1e-9);
  EXPECT_NE(to_json(m).find("\"frame_to_path_latency_ms\": {\"p50\": 60, \"p99\": 110}"), std::string::npos)
      << to_json(m);
}

TEST(Summary, EachLidarFrameIsTimedOnceWithTheFirstValidPathThatHoldsIt) {
  FrameLatencyTimer timer;
  std::vector<double> out;
  timer.on_path(1.00, 0.95, false, out);  // invalid: times nothing
  timer.on_path(2.00, 1.95, true, out);   // 50 ms
  timer.on_path(3.00, 1.95, true, out);   // no new frame since: nothing
  timer.on_path(4.00, 3.90, true, out);   // 100 ms
  timer.on_path(4.50, 3.80, true, out);   // an older frame: nothing
  const double no_frame = -std::numeric_limits<double>::infinity();
  FrameLatencyTimer fresh;
  fresh.on_path(5.0, no_frame, true, out);  // a path without frames times nothing
  ASSERT_EQ(out.size(), 2U);
  EXPECT_NEAR(out[0], 0.05, 1e-12);
  EXPECT_NEAR(out[1], 0.10, 1e-12);
}

TEST(Summary, SlipRecoveryIsTheLongestFullSlipEpisodeInMetres) {
  RunSeries s = base(12);  // 0.1 m per record, engaged from record 2
  for (auto& r : s.rows) r.c_L_filtered = 0.5;
  // Episode 1: records 3–4 above s0, below again at record 5 → 0.2 m.
  s.rows[3].slip_left = 0.3;
  s.rows[4].slip_right = 0.2;
  // Episode 2: from record 8 to the end (never recovers) → 0.3 m (record 11 is the last).
  for (int i = 8; i < 12; ++i) s.rows[static_cast<std::size_t>(i)].slip_left = 0.5;
  s.rows[1].slip_left = 0.9;  // before engaging: ignored
  EXPECT_NEAR(compute_summary(s).slip_recovery_max_m, 0.3, 1e-12);
  s.rows[11].slip_left = 0.1;  // recovers at the last record: 0.3 m as well
  EXPECT_NEAR(compute_summary(s).slip_recovery_max_m, 0.3, 1e-12);
  for (int i = 8; i < 12; ++i) s.rows[static_cast<std::size_t>(i)].slip_left = 0.0;
  EXPECT_NEAR(compute_summary(s).slip_recovery_max_m, 0.2, 1e-12);
}

TEST(Summary, EdgeEstimateErrorCountsOnlyAuto) {
  RunSeries s = base(6);
  for (auto& r : s.rows) r.c_L_filtered = 0.5;
  s.rows[3].mode = 2;  // AUTO_LOADING: estimate 0.02 above the true edge
  s.rows[3].z_edge = 0.02;
  s.rows[4].mode = 3;  // AUTO_CARRYING: 0.04 below
  s.rows[4].z_edge_true = 0.04;
  s.rows[5].mode = 1;  // not AUTO: ignored
  s.rows[5].z_edge = 0.5;
  EXPECT_NEAR(compute_summary(s).edge_estimate_error_max_m, 0.04, 1e-12);
}

// Two engagements with a release between them (a multi-pass run backing up): each pass's
// figures come from its own records only; the run-wide load error takes the released records
// (c_L 0 against c_Ld 0.5) in, the passes do not. One engagement: no passes.
TEST(Summary, EachEngagementHasItsOwnFiguresAndTheReleaseBetweenStaysOut) {
  RunSeries s;
  for (int i = 0; i < 30; ++i) {
    ControlRecord r;
    r.t = 0.2 * i;
    r.distance = 0.1 * i;
    r.c_Ld = 0.5;
    r.engaged = (i >= 2 && i < 10) || (i >= 18 && i < 28);  // pass 0: 2..9, pass 1: 18..27
    r.c_L_filtered = r.engaged ? (i < 10 ? 0.5 : 0.6) : 0.0;  // pass 1 sits 0.1 above the target
    r.slip_left = (i == 5) ? 0.3 : 0.05;                          // a slip spike in pass 0 only
    s.rows.push_back(r);
  }
  const Summary m = compute_summary(s);
  ASSERT_EQ(m.passes.size(), 2U);
  const PassSummary& a = m.passes[0];
  const PassSummary& b = m.passes[1];
  EXPECT_DOUBLE_EQ(a.t_start, 0.4);
  EXPECT_DOUBLE_EQ(a.t_end, 1.8);
  EXPECT_NEAR(a.distance_m, 0.7, 1e-12);
  EXPECT_TRUE(a.reached);
  EXPECT_NEAR(a.load_rms_error, 0.0, 1e-12);
  EXPECT_NEAR(a.slip_max, 0.3, 1e-12);
  EXPECT_DOUBLE_EQ(b.t_start, 3.6);
  EXPECT_DOUBLE_EQ(b.t_end, 5.4);
  EXPECT_TRUE(b.reached);
  EXPECT_NEAR(b.load_rms_error, 0.1, 1e-12);
  EXPECT_NEAR(b.slip_max, 0.05, 1e-12);
  // Run-wide, from pass 0's reaching (record 2) to the last engaged record (27): the released
  // records 10..17 count with an error of −0.5.
  EXPECT_GT(m.load_rms_error, 0.25);
  const std::string j = to_json(m);
  EXPECT_NE(j.find("\"passes\": {\n    \"0\": {\"t_start_s\": 0.4, \"t_end_s\": 1.8"), std::string::npos) << j;
  EXPECT_NE(j.find("\"1\": {\"t_start_s\": 3.6"), std::string::npos) << j;

  RunSeries single = base(6);
  for (auto& r : single.rows) r.c_L_filtered = 0.5;
  const Summary one = compute_summary(single);
  EXPECT_TRUE(one.passes.empty());
  EXPECT_EQ(to_json(one).find("\"passes\""), std::string::npos);
}

TEST(Summary, JsonHasEveryKeyOfTheIssue) {
  const std::string j = to_json(Summary{});
  for (const char* k : {"distance_m", "load_rms_error", "load_max_overshoot", "slip_max", "full_slip_s",
                        "edge_rmse_m", "zd_roughness", "slip_recovery_max_m", "edge_estimate_error_max_m", "valve_reversals_per_10m", "spool_reversals_per_10m",
                        "soil_moved_m3", "map_rmse_m",
                        "path_age_max_s", "lidar_to_path_latency_ms", "\"p50\"", "\"p99\"", "loop_overruns",
                        "loop_compute_us_p99", "faults"})
    EXPECT_NE(j.find(k), std::string::npos) << k;
}

}  // namespace
}  // namespace dozer::closedloop
