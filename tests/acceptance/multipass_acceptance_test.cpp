// Issue 16 items 3 and 4 in process: config/scenarios/multipass.yaml, two passes side by side
// with the simulated operator backing up between them (and after the last), the closed loop
// (dozer::closedloop) with the shipped configs. The mapper's as-built survey gives the volumes
// per pass (docs/mapping.md "As-built surface and volumes"), compared here with the plant's
// truth for the same pass: the goal is 5 %. gentle (one pass, no back-up) checks that
// the blade edge's path alone gives the cut the lidar never sees. Run folders land in
// <build>/acceptance/<scenario>/.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include "dozer/closedloop/closed_loop.hpp"
#include "shipped_options.hpp"

namespace dozer::closedloop {
namespace {

// Issue 16's goal, 5 %, on the cut; measured 2026-12-24 (after the blade ends' share and the
// heap): multipass +4.5 % and −1.0 %, gentle −1.5 % (docs/mapping.md "As-built surface and
// volumes"). The placed and carried soil are not there yet (the heap's lee side is hidden from
// the lidar behind its crest): the bounds below are what holds today, so that a regression fails.
constexpr double kGoal = 0.05;
// The two-pass run holds the goal since the frame registration (docs/mapping.md "Registration"):
// pass 0 −2.2 %, pass 1 −3.0 % (4.38 of 4.52 m³; 10 % and −8.9 % before). Seed 1 pass 0, +30.7 %
// before (the EKF's pitch +3 to +4 mrad while backing up: the map 3 cm under the plant), +4.2 %;
// seed 1 pass 1 −10.9 % is open (docs/results.md "Volumes per pass against the plant's truth").
constexpr double kTwoPassCut = 0.05;
constexpr double kPlacedFloor = 0.55;  // placed ≥ this share of the truth (measured 0.79 / 0.91)
// The heap's hidden side completed at the angle of repose (*_est), on the simulator whose
// released pile slumps to the angle of repose (h-heap's Terrain::slump_loose): measured
// 2026-12-24 on this run (seed 2) carried_est +14.1 % / −3.4 % and placed_est +6.9 % / −0.1 %
// of the truth (with the frame registration; +11.0 / −0.3 and +4.5 / +11.7 % before); seeds 1
// and 3 −10 to +22 % and −7 to +19 % (docs/results.md "Volumes per pass
// against the plant's truth"). Not the goal's 5 %: the bounds are what holds on this run, so
// that a regression fails.
constexpr double kCarriedEst = 0.15;
constexpr double kPlacedEst = 0.15;

const RunResult& run(const std::string& scenario) {
  static std::map<std::string, RunResult> cache;
  auto it = cache.find(scenario);
  if (it != cache.end()) return it->second;
  ClosedLoopOptions o = shipped_options(scenario, scenario);
  RunResult r = run_closed_loop(o);
  std::printf("== %s: %.1f s simulated\n%s", scenario.c_str(), r.sim_time, to_json(r.summary).c_str());
  for (const PassVolumeRow& v : r.volumes) {
    std::printf("pass %d [%.1f, %.1f] s: cut %.3f (truth %.3f) bank m3, placed %.3f est %.3f (truth %.3f) loose m3, "
                "carried %.3f est %.3f (truth %.3f), %g cells\n",
                v.pass, v.t_start, v.t_end, v.cut_bank_m3, v.truth_cut_bank_m3, v.placed_loose_m3,
                v.placed_est_loose_m3, v.truth_placed_loose_m3, v.carried_loose_m3, v.carried_est_loose_m3,
                v.truth_carried_loose_m3, v.cells);
  }
  return cache.emplace(scenario, std::move(r)).first->second;
}

TEST(MultiPassAcceptance, BothPassesAreEngagedAndTheirCutIsWithin5PercentOfTruth) {
  const RunResult& r = run("multipass");
  // The operator engaged twice: two rising edges of `engaged`, AUTO in each.
  int engages = 0;
  bool was = false;
  for (const ControlRecord& c : r.series.rows) {
    if (c.engaged && !was) ++engages;
    was = c.engaged;
  }
  EXPECT_EQ(engages, 2);
  ASSERT_EQ(r.volumes.size(), 2U) << "one survey pass per pass";
  for (const PassVolumeRow& v : r.volumes) {
    ASSERT_TRUE(std::isfinite(v.truth_cut_bank_m3));
    EXPECT_GT(v.truth_cut_bank_m3, 2.0) << "pass " << v.pass << " cut something";
    EXPECT_NEAR(v.cut_bank_m3, v.truth_cut_bank_m3, kTwoPassCut * v.truth_cut_bank_m3)
        << "pass " << v.pass;
    // The soil placed (windrows seen while backing up, the heap's visible part) is counted, and
    // never more than there is.
    EXPECT_GE(v.placed_loose_m3, kPlacedFloor * v.truth_placed_loose_m3) << "pass " << v.pass;
    EXPECT_LE(v.placed_loose_m3, (1.0 + kGoal) * v.truth_placed_loose_m3) << "pass " << v.pass;
    // The heap's hidden side completed at the angle of repose (the *_est figures): never less
    // than the map shows, and within kCarriedEst / kPlacedEst of the truth.
    EXPECT_GE(v.carried_est_loose_m3, v.carried_loose_m3) << "pass " << v.pass;
    EXPECT_GE(v.placed_est_loose_m3, v.placed_loose_m3) << "pass " << v.pass;
    EXPECT_NEAR(v.carried_est_loose_m3, v.truth_carried_loose_m3, kCarriedEst * v.truth_carried_loose_m3)
        << "pass " << v.pass;
    EXPECT_NEAR(v.placed_est_loose_m3, v.truth_placed_loose_m3, kPlacedEst * v.truth_placed_loose_m3)
        << "pass " << v.pass;
  }
  EXPECT_LE(r.summary.volumes.volume_error_ratio, kTwoPassCut);
}

TEST(MultiPassAcceptance, OnePassWithoutBackingUpGetsItsCutFromTheBladeEdge) {
  const RunResult& r = run("gentle");
  ASSERT_EQ(r.volumes.size(), 1U);
  const PassVolumeRow& v = r.volumes.front();
  EXPECT_NEAR(v.cut_bank_m3, v.truth_cut_bank_m3, kGoal * v.truth_cut_bank_m3);
}

}  // namespace
}  // namespace dozer::closedloop
