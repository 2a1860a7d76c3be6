// Issue 6 item 4 (in-process part) and issue 5's closed-loop lines: the full loop (simulator,
// mapping core, control core) on `gentle` and `undulating`, feedforward on and off on the same
// seed. Thresholds are the issue's; the figures are printed. Run folders land in
// <build>/acceptance/<scenario>-ff-<on|off>/.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <string>

#include "dozer/closedloop/closed_loop.hpp"
#include "shipped_options.hpp"

namespace dozer::closedloop {
namespace {

const RunResult& run(const std::string& scenario, bool feedforward) {
  static std::map<std::string, RunResult> cache;
  const std::string key = scenario + (feedforward ? "-ff-on" : "-ff-off");
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  ClosedLoopOptions o = shipped_options(scenario, key);
  o.feedforward = feedforward;
  RunResult r = run_closed_loop(o);
  std::printf("== %s: %llu lidar frames, %llu paths (%llu valid), %.1f s simulated\n%s", key.c_str(),
              static_cast<unsigned long long>(r.lidar_frames), static_cast<unsigned long long>(r.paths),
              static_cast<unsigned long long>(r.valid_paths), r.sim_time, to_json(r.summary).c_str());
  return cache.emplace(key, std::move(r)).first->second;
}

TEST(Acceptance, GentleReachesTheTargetCarriesAndTracks) {
  const Summary& m = run("gentle", true).summary;
  EXPECT_EQ(m.faults, 0u) << "entries into FAULT while engaged (flags seen: " << m.fault_flags << ")";
  EXPECT_TRUE(m.reached) << "the load reaches c_Ld";
  EXPECT_TRUE(m.carrying) << "the transition to carrying happens";
  EXPECT_LE(m.load_rms_error, 0.05);
  EXPECT_LT(m.slip_max, 0.15);
  EXPECT_LT(m.edge_rmse_m, 0.03) << "the edge tracks z_d";
  EXPECT_GT(m.distance_m, 30.0) << "the pass was driven";
}

void feedforward_beats_reactive(const std::string& scenario) {
  const Summary& on = run(scenario, true).summary;
  const Summary& off = run(scenario, false).summary;
  const double load_ratio = off.load_rms_error > 0.0 ? on.load_rms_error / off.load_rms_error : 0.0;
  const double rough_ratio = off.zd_roughness > 0.0 ? on.zd_roughness / off.zd_roughness : 0.0;
  std::printf("%s feedforward on/off: load_rms_error %.4f / %.4f = %.3f, zd_roughness %.4f / %.4f = %.3f\n",
              scenario.c_str(), on.load_rms_error, off.load_rms_error, load_ratio, on.zd_roughness,
              off.zd_roughness, rough_ratio);
  EXPECT_LT(on.load_rms_error, off.load_rms_error);
  EXPECT_LT(on.zd_roughness, off.zd_roughness);
}

TEST(Acceptance, GentleFeedforwardBeatsReactiveOnly) { feedforward_beats_reactive("gentle"); }

// Issue 17 item 3 with confirmed paths (docs/mapping.md "Confirmed paths", off by default): a fit
// after every frame, the path in use re-sent unless the map disagrees with it. Every frame is in
// (checked against) the path in use within 100 ms of its stamp, in the loop's simulated time, and
// gentle's figures stay those of the shipped 1 Hz path (docs/performance.md: within 3 % over 10
// seeds; 10 % asserted on this one).
TEST(Acceptance, ConfirmedPathsCheckEveryFrameWithin100msAndKeepGentlesFigures) {
  ClosedLoopOptions o = shipped_options("gentle", "gentle-confirmed");
  o.mapping_set = {"mapping.path.period=0.05", "mapping.path.confirm_tolerance=0.01"};
  const RunResult r = run_closed_loop(o);
  const Summary& m = r.summary;
  const Summary& shipped = run("gentle", true).summary;
  std::printf("gentle confirmed: %llu paths, %llu confirmed; frame to path p50 %.1f p99 %.1f ms; load %.4f (shipped "
              "%.4f), zd_roughness %.4f (%.4f), slip_max %.3f (%.3f)\n",
              static_cast<unsigned long long>(r.paths), static_cast<unsigned long long>(r.paths_confirmed),
              m.frame_latency_p50_ms, m.frame_latency_p99_ms, m.load_rms_error, shipped.load_rms_error,
              m.zd_roughness, shipped.zd_roughness, m.slip_max, shipped.slip_max);
  EXPECT_EQ(m.faults, 0u);
  ASSERT_TRUE(m.has_frame_latency);
  EXPECT_LE(m.frame_latency_p99_ms, 100.0);
  EXPECT_GT(r.paths_confirmed, r.paths / 2) << "most fits confirm the path in use on gentle";
  EXPECT_LT(r.paths_confirmed, r.paths) << "and some replace it";
  EXPECT_LE(m.load_rms_error, 1.1 * shipped.load_rms_error);
  EXPECT_LE(m.zd_roughness, 1.1 * shipped.zd_roughness);
  EXPECT_LT(m.slip_max, 0.15);
}

TEST(Acceptance, UndulatingRecoversFromFullSlipWithin5m) {
  const RunResult& r = run("undulating", true);
  const auto& rows = r.series.rows;
  const double s0 = r.series.s0;
  ASSERT_TRUE(r.summary.reached) << "the load first reaches c_Ld";
  // The first episode with max slip > s0 after reaching: slip back below s0 within 5 m, then
  // the load target is regained.
  std::size_t i = 0;
  while (i < rows.size() && !(rows[i].engaged && rows[i].t >= r.summary.t_reached &&
                              std::max(rows[i].slip_left, rows[i].slip_right) > s0))
    ++i;
  ASSERT_LT(i, rows.size()) << "a full-slip episode happens on undulating";
  const double d_start = rows[i].distance;
  while (i < rows.size() && std::max(rows[i].slip_left, rows[i].slip_right) > s0) ++i;
  ASSERT_LT(i, rows.size()) << "slip falls below s0 before the run ends";
  EXPECT_LE(rows[i].distance - d_start, 5.0) << "slip below s0 within 5 m";
  bool regained = false;
  for (; i < rows.size() && rows[i].engaged; ++i) regained = regained || rows[i].c_L_filtered >= rows[i].c_Ld;
  EXPECT_TRUE(regained) << "the load target is regained";
}

TEST(Acceptance, UndulatingFeedforwardBeatsReactiveOnly) { feedforward_beats_reactive("undulating"); }

}  // namespace
}  // namespace dozer::closedloop
