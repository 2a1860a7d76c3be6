// Issue 12 item 6 in process: a person (0.5 m × 0.5 m × 1.8 m box) stands in the blade's path
// (config/scenarios/obstacle.yaml), and one walks away again after the stop (obstacle_leaves).
// The simulated lidar sees it, dozer-mapping's obstacle layer flags it in the nominal path,
// dozer-control leaves AUTO and holds the blade with the edge still at least kStatedDistance
// short of the object's face (docs/control.md §Obstacle rule), and ControlStatus' flags say
// why; after the object leaves, the flag clears and control does not re-engage by itself.
// Run folders (summary.json with "obstacle") land in <build>/acceptance/<scenario>/.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "dozer/closedloop/closed_loop.hpp"
#include "shipped_options.hpp"
#include "dozer/control/modes.hpp"

namespace dozer::closedloop {
namespace {

// [m] control.modes.obstacle_stop_distance (3 m) less the obstacle layer's voxel (0.2 m: the
// report measures to a voxel's near face), the edge estimate's error and one cycle's travel.
constexpr double kStatedDistance = 2.5;

const RunResult& run(const std::string& scenario) {
  static std::map<std::string, RunResult> cache;
  auto it = cache.find(scenario);
  if (it != cache.end()) return it->second;
  ClosedLoopOptions o = shipped_options(scenario, scenario);
  RunResult r = run_closed_loop(o);
  std::printf("== %s: %llu lidar frames, %llu paths, %.1f s simulated\n%s", scenario.c_str(),
              static_cast<unsigned long long>(r.lidar_frames),
              static_cast<unsigned long long>(r.paths), r.sim_time, to_json(r.summary).c_str());
  return cache.emplace(scenario, std::move(r)).first->second;
}

bool is_auto(int mode) {
  return mode == static_cast<int>(control::Mode::kAutoLoading) ||
         mode == static_cast<int>(control::Mode::kAutoCarrying);
}

TEST(ObstacleAcceptance, ControlLeavesAutoAndHoldsTheBladeBeforeTheObject) {
  const RunResult& r = run("obstacle");
  const ObstacleStop& b = r.summary.obstacle;
  ASSERT_TRUE(r.summary.has_obstacle);
  ASSERT_TRUE(b.stopped) << "control left AUTO with FAULT_OBSTACLE (nearest approach in AUTO: "
                         << b.min_distance_auto_m << " m)";
  EXPECT_GE(b.distance_m, kStatedDistance) << "edge to the object's face at the stop";
  EXPECT_GE(b.min_distance_auto_m, kStatedDistance) << "never nearer while in AUTO";
  EXPECT_LE(b.distance_m, 3.2) << "not stopped far too early either (3 m rule)";
  EXPECT_GT(b.t_in_range, 0.0);
  EXPECT_LT(b.t_in_range, b.t_stop);
  // From the stop on: STANDBY, valve neutral, FAULT_OBSTACLE shown, never AUTO again.
  bool after = false;
  for (const ControlRecord& row : r.series.rows) {
    if (row.t < b.t_stop + 0.02) continue;
    after = true;
    ASSERT_EQ(row.mode, static_cast<int>(control::Mode::kStandby)) << "t = " << row.t;
    ASSERT_EQ(row.valve, 0.0) << "t = " << row.t;
    ASSERT_NE(row.faults & control::fault::kObstacle, 0u)
        << "t = " << row.t << ": the operator sees why";
  }
  EXPECT_TRUE(after);
  EXPECT_FALSE(b.reengaged);
  std::ifstream j(std::string(DOZER_BINARY_DIR) + "/acceptance/obstacle/summary.json");
  std::stringstream text;
  text << j.rdbuf();
  EXPECT_NE(text.str().find("\"distance_at_stop_m\""), std::string::npos) << text.str();
}

TEST(ObstacleAcceptance, WhenTheObjectLeavesTheFlagClearsAndControlStaysOut) {
  const RunResult& r = run("obstacle_leaves");
  const ObstacleStop& b = r.summary.obstacle;
  ASSERT_TRUE(b.stopped);
  EXPECT_GE(b.distance_m, kStatedDistance);
  constexpr double kLeave = 36.2;  // obstacle_leaves.yaml
  ASSERT_LT(b.t_stop, kLeave) << "the scenario's leave time must follow the stop";
  ASSERT_GT(b.t_clear, 0.0) << "control heard that the corridor is clear again";
  EXPECT_GE(b.t_clear, kLeave);
  // The layer's voxels clear within a few frames (prob_miss 0.4 against the hits' log-odds).
  EXPECT_LE(b.t_clear, kLeave + 2.0);
  EXPECT_FALSE(b.reengaged) << "no self re-engage with the operator's engage still held";
  EXPECT_EQ(b.mode_at_end, static_cast<int>(control::Mode::kStandby));
  for (const ControlRecord& row : r.series.rows) {
    if (row.t < b.t_stop + 0.02) continue;
    ASSERT_FALSE(is_auto(row.mode)) << "t = " << row.t;
    ASSERT_EQ(row.valve, 0.0) << "t = " << row.t;
    if (row.t > b.t_clear) {
      ASSERT_TRUE(row.engaged) << "the operator's engage is still on (a level)";
    }
  }
}

}  // namespace
}  // namespace dozer::closedloop
