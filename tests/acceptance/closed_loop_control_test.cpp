// Issue 5's closed-loop lines, in `make test`: the control core with the in-process simulator
// and mapping core (dozer::closedloop), faster than real time, on the shipped configs.
//   flat:   the blade edge (the plant's true edge) tracks the controller's z_d, RMSE < 3 cm
//   gentle: the load reaches the target c_Ld, the loading → carrying transition happens, and
//           the loop never enters FAULT.
// The issue 6 figures (load error, slip, feedforward on/off) are the acceptance label's.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "dozer/closedloop/closed_loop.hpp"
#include "shipped_options.hpp"

namespace dozer::closedloop {
namespace {

RunResult run(const std::string& scenario) {
  ClosedLoopOptions o = shipped_options(scenario, scenario, "closed-loop-control");
  RunResult r = run_closed_loop(o);
  std::printf("== %s: %.1f s simulated, %llu valid paths of %llu\n%s", scenario.c_str(), r.sim_time,
              static_cast<unsigned long long>(r.valid_paths), static_cast<unsigned long long>(r.paths),
              to_json(r.summary).c_str());
  return r;
}

TEST(ClosedLoopControl, FlatEdgeTracksTheReferenceWithin3cm) {
  const RunResult r = run("flat");
  EXPECT_GT(r.summary.distance_m, 20.0);
  EXPECT_LT(r.summary.edge_true_rmse_m, 0.03) << "true edge vs z_d";
  EXPECT_LT(r.summary.edge_rmse_m, 0.03) << "estimated edge vs z_d";
  EXPECT_EQ(r.summary.faults, 0u);
}

TEST(ClosedLoopControl, GentleReachesTheTargetAndCarries) {
  const RunResult r = run("gentle");
  EXPECT_TRUE(r.summary.reached) << "c_L filtered reached c_Ld";
  EXPECT_TRUE(r.summary.carrying) << "loading → carrying";
  EXPECT_EQ(r.summary.faults, 0u) << "flags seen: " << r.summary.fault_flags;
  EXPECT_GT(r.valid_paths, r.paths / 2) << "the nominal path is valid most of the pass";
}

}  // namespace
}  // namespace dozer::closedloop
