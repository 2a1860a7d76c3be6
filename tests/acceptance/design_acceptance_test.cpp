// Issue 16 item 4 in process: digging to a design surface in several passes. The scenarios
// (config/scenarios/design_*.yaml) name their design with `design:` (a plane YAML or a LandXML
// TIN), which the closed loop (dozer::closedloop) hands to control as dozer-mapping does: a
// DesignSurface through control's DesignIntake checks into the loop's DesignExchange. The
// operator works three passes in the same lane; the design lies 3–15 cm below the ground, so
// more than one pass cuts. The figures are on the plant's TRUE final surface
// (closedloop::DesignTracker, design_figures.hpp): where a pass reached grade — the edge's last
// crossing with control's reference on the design — within ±3 cm of the design, and nowhere more
// than 2 cm below it. Run folders land in <build>/acceptance/<scenario>/ (dozer-report draws
// figure (g) from them).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include "dozer/closedloop/closed_loop.hpp"
#include "shipped_options.hpp"

namespace dozer::closedloop {
namespace {

// Bounds; measured 2026-12-24 with config/control.yaml (clearance_target 0.01 m) and the shipped
// mapping config (obstacle layer on), docs/design.md "Design scenarios": pad 69.8 % graded,
// 99.9 % of it within ±3 cm, lowest node −1.1 cm; slope 75.2 %, 100 %, −1.6 cm. Where a graded
// node misses ±3 cm it is above (the 1 cm clearance target plus the tracking error).
constexpr double kMinGradedFraction = 0.6;  // of the worked nodes, a pass reached grade
constexpr double kWithin3cm = 0.95;         // of those, within ±3 cm
// Volumes: issue 16's goal is 5 % of truth; the survey's total cut over these three same-lane
// passes measured +11.9 % (pad) and +11.1 % (slope) before the slump/dust/heap work, then (dozer-sim
// --in-process on the scenario) +3.7 % and +5.1 %; with the frame registration (2026-12-24,
// docs/mapping.md "Registration") +4.8 % (5.41 of 5.16 m³) and +3.7 % (4.66 of 4.49 m³), here and
// on dozer-sim alike (docs/results.md "Volumes per pass against the plant's truth"). The bound is
// what holds with a margin, so that a regression fails; tighten it to 5 % when the survey reaches it.
constexpr double kVolumeBound = 0.07;

const RunResult& run(const std::string& scenario) {
  static std::map<std::string, RunResult> cache;
  auto it = cache.find(scenario);
  if (it != cache.end()) return it->second;
  // The shipped mapping config, obstacle layer on: the heap each pass leaves at the lane's end is
  // terrain for it (docs/mapping.md "Soil the machine moved"), so the next pass is not stopped.
  const ClosedLoopOptions o = shipped_options(scenario, scenario);
  RunResult r = run_closed_loop(o);
  std::printf("== %s: %.1f s simulated\n%s", scenario.c_str(), r.sim_time, to_json(r.summary).c_str());
  for (const PassVolumeRow& v : r.volumes) {
    std::printf("pass %d [%.1f, %.1f] s: cut %.3f (truth %.3f) bank m3, placed %.3f (truth %.3f) loose m3\n", v.pass,
                v.t_start, v.t_end, v.cut_bank_m3, v.truth_cut_bank_m3, v.placed_loose_m3, v.truth_placed_loose_m3);
  }
  return cache.emplace(scenario, std::move(r)).first->second;
}

int engages(const RunResult& r) {
  int n = 0;
  bool was = false;
  for (const ControlRecord& c : r.series.rows) {
    if (c.engaged && !was) ++n;
    was = c.engaged;
  }
  return n;
}

// How often AUTO (modes 2, 3) was entered.
int autos(const RunResult& r) {
  int n = 0;
  bool was_auto = false;
  for (const ControlRecord& c : r.series.rows) {
    const bool in_auto = c.mode == 2 || c.mode == 3;
    if (in_auto && !was_auto) ++n;
    was_auto = in_auto;
  }
  return n;
}

// How often AUTO was left with FAULT_OBSTACLE (1024) raised.
int obstacle_stops(const RunResult& r) {
  int n = 0;
  bool was_auto = false;
  for (const ControlRecord& c : r.series.rows) {
    const bool in_auto = c.mode == 2 || c.mode == 3;
    if (was_auto && !in_auto && (c.faults & 1024U) != 0) ++n;
    was_auto = in_auto;
  }
  return n;
}

void expect_on_grade(const std::string& scenario) {
  const RunResult& r = run(scenario);
  EXPECT_EQ(engages(r), 3) << "three passes, each engaged";
  // With the obstacle layer on, neither the pile ahead of the blade nor the heap of the pass
  // before stops a pass.
  EXPECT_EQ(autos(r), 3) << "each engage reached AUTO (an obstacle in range refuses it)";
  EXPECT_EQ(obstacle_stops(r), 0) << "AUTO left for FAULT_OBSTACLE";
  ASSERT_TRUE(r.design.has_value()) << "the scenario's design reached the run";
  const DesignFigures& d = *r.design;
  ASSERT_TRUE(d.any_auto);
  // The passes reached grade over most of what the blade worked (not only the first metres).
  EXPECT_GE(d.graded_fraction, kMinGradedFraction) << d.graded_nodes << " of " << d.worked_nodes;
  // Where they did: within ±3 cm of the design.
  EXPECT_GE(d.graded_within_3cm, kWithin3cm);
  EXPECT_GE(d.graded_dz_min_m, -0.03);
  // Anywhere: never more than 2 cm below it.
  EXPECT_GE(d.dz_min_m, -0.02) << "at (" << d.dz_min_x << ", " << d.dz_min_y << ")";
  EXPECT_EQ(d.below_2cm_nodes, 0U);
  // The true edge itself in AUTO: the clearance target keeps its tracking error above −2 cm.
  EXPECT_GE(d.edge_clearance_min_m, -0.02);
  // Volumes over the three passes: the map's survey against the plant's truth.
  double cut = 0.0, truth = 0.0;
  for (const PassVolumeRow& v : r.volumes) {
    cut += v.cut_bank_m3;
    if (std::isfinite(v.truth_cut_bank_m3)) truth += v.truth_cut_bank_m3;
  }
  EXPECT_GT(truth, 3.0) << "the passes cut";
  EXPECT_NEAR(cut, truth, kVolumeBound * truth);
}

TEST(DesignAcceptance, WithoutADesignTheSummaryHasNoDesignFigures) {
  // The design code runs only with a design: the existing scenarios' figures are those of
  // before (their own acceptance tests); here only that nothing of it shows without one.
  ClosedLoopOptions o = shipped_options("flat", "");
  o.duration = 8.0;
  const RunResult r = run_closed_loop(o);
  EXPECT_FALSE(r.design.has_value());
  EXPECT_EQ(to_json(r.summary).find("\"design\""), std::string::npos);
}

TEST(DesignAcceptance, LevelPadOverGentleGroundIsOnGradeWhereThePassesReachedIt) {
  expect_on_grade("design_pad_gentle");
}

TEST(DesignAcceptance, TwoPercentSlopeFromLandXmlOverUndulatingGroundIsOnGradeWhereThePassesReachedIt) {
  expect_on_grade("design_slope_undulating");
}

}  // namespace
}  // namespace dozer::closedloop
