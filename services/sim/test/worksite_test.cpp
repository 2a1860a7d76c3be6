// The worksite pieces of the plant (docs/simulator.md §1 "Worksite window", §8 "Route"): the
// terrain moving by blocks, the route's geometry and operator, and a plant whose window follows
// the machine over a route and back, remembering what changed and conserving the soil.
#include "dozer/sim/plant.hpp"
#include "dozer/sim/route.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace dozer::sim {
namespace {

constexpr double kPi = 3.141592653589793;

TEST(TerrainShift, MovesTheNodesAndFillsTheNewOnes) {
  Terrain t({0.0, 0.0}, 0.1, 33, 33, 0.5);  // 2 × 2 blocks of 16 cells
  for (int iy = 0; iy < 33; ++iy)
    for (int ix = 0; ix < 33; ++ix) t.set_node({ix, iy}, 0.01 * ix + 1.0 * iy, -1.0);
  int filled = 0;
  t.shift(16, 0, [&](NodeIndex n) {
    ++filled;
    return Terrain::NodeValues{-5.0 - n.ix, -6.0, 0.0};
  });
  EXPECT_EQ(filled, 16 * 33);  // nodes 17..32 of each row had no predecessor
  EXPECT_DOUBLE_EQ(t.origin().x(), 1.6);
  EXPECT_DOUBLE_EQ(t.surface_at({0, 3}), 0.16 + 3.0);  // old node (16, 3)
  EXPECT_DOUBLE_EQ(t.surface_at({16, 2}), 0.32 + 2.0);  // old node (32, 2)
  EXPECT_DOUBLE_EQ(t.surface_at({17, 2}), -22.0);       // filled
  EXPECT_DOUBLE_EQ(t.frozen_at({17, 2}), -22.0);        // clamped to the surface
  // Heights by position are where they were: old node (20, 5) at x = 2.0 m.
  EXPECT_NEAR(t.surface_height(2.0, 0.5), 0.20 + 5.0, 1e-12);
  // Exact bounds after a move: a ray from above the filled, lower part hits it.
  const auto hit = t.intersect_ray({3.6, 1.0, 0.0}, {0.0, 0.0, -1.0}, 100.0);
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->z(), -25.0, 1e-9);  // filled node 20: −5 − 20
  EXPECT_THROW(t.shift(8, 0, [](NodeIndex) { return Terrain::NodeValues{}; }),
               std::invalid_argument);
}

RouteSpec lawnmower() {
  RouteSpec r;
  r.passes = 3;
  r.length = 50.0;
  r.spacing = 12.0;
  r.turn_radius = 4.0;
  r.work_start = 5.0;
  r.work_end = 6.0;
  r.lower_distance = 3.0;
  r.raise_beta = 0.25;
  return r;
}

TEST(Route, LawnmowerGeometry) {
  const RouteSpec r = lawnmower();
  const RouteFollower f(r, {2.0, 1.0}, 0.0, 0.05);
  // Pass 1 from x = 2 to its stop 6 m short of x = 52; backed up 8 m; the turn (two quarter
  // circles, π·r, and a straight of spacing − 2r) lands on pass 2 at x = 38, which runs back to
  // its stop at x = 8; backed up to 16; pass 3 from x = 16 to its stop at 46.
  const double turn = kPi * r.turn_radius + (r.spacing - 2.0 * r.turn_radius);
  EXPECT_NEAR(f.length(), 44.0 + 8.0 + turn + 30.0 + 8.0 + turn + 30.0, 0.01);
  const auto& pts = f.points();
  auto near = [&](double x, double y) {
    double best = 1e9;
    for (const auto& p : pts) best = std::min(best, (p - Eigen::Vector2d(x, y)).norm());
    return best;
  };
  EXPECT_LT(near(27.0, 13.0), 0.2);
  EXPECT_LT(near(27.0, 25.0), 0.2);
  EXPECT_LT(near(42.0, 7.0), 0.2);  // the first turn's straight, r beyond the backed-up point
  EXPECT_GT(near(50.0, 7.0), 3.0);  // not beyond the pile
  EXPECT_NEAR((pts.back() - Eigen::Vector2d(46.0, 25.0)).norm(), 0.0, 1e-9);
  // Legs between changes of direction: pass, back-up, turn and pass, back-up, turn and pass.
  ASSERT_EQ(f.legs(), 5u);
  EXPECT_FALSE(f.leg_reverse(0));
  EXPECT_TRUE(f.leg_reverse(1));
  EXPECT_FALSE(f.leg_reverse(2));
  EXPECT_TRUE(f.leg_reverse(3));
  // AUTO from 5 m into a pass to its stop; blade up in between, down 3 m before the engage.
  EXPECT_FALSE(f.work_at(4.9));
  EXPECT_TRUE(f.work_at(5.0));
  EXPECT_TRUE(f.work_at(43.9));
  EXPECT_FALSE(f.work_at(44.0));
  const double s2 = 44.0 + 8.0 + turn;  // pass 2 begins
  EXPECT_NEAR(f.work_begin(1), s2 + 5.0, 0.01);  // the arcs as chords
  EXPECT_NEAR(f.work_end(1), s2 + 30.0, 0.01);
  EXPECT_DOUBLE_EQ(f.beta_at(1.0), 0.05);
  EXPECT_DOUBLE_EQ(f.beta_at(45.0), 0.25);
  EXPECT_DOUBLE_EQ(f.beta_at(s2 + 1.0), 0.25);
  EXPECT_DOUBLE_EQ(f.beta_at(s2 + 2.5), 0.05);
  EXPECT_TRUE(f.work_at(s2 + 5.5));
}

// The pile a pass leaves lies ahead of its stop: from the blade's reach to a few metres beyond,
// as wide as the blade. Over the back-up and the turn after it, no corner of the blade or the
// tracks comes into that box (driving on over the heap, the lifted blade dug in behind it and
// the machine stalled in full slip). Without the back-up the turn's blade sweeps it.
double deepest_into_pile(const RouteSpec& r) {
  const RouteFollower f(r, {0.0, 0.0}, 0.0, 0.05);
  const auto& pts = f.points();
  constexpr double kReach = 4.0;       // [m] blade edge ahead of the tracks' middle (dh13k 3.65)
  constexpr double kHalfWidth = 1.9;   // [m] half the blade (3.2 m) and its spill windrow
  constexpr double kPileLength = 3.0;  // [m]
  const Eigen::Vector2d stop(r.length - r.work_end, 0.0);  // pass 1's stop, heading +x
  std::size_t i = 0;
  while (pts[i].x() < stop.x() - 1e-9) ++i;  // pass 1 up to its stop
  double deepest = -1e9;                      // > 0: inside the pile's box
  for (++i; i < pts.size() && pts[i].y() < r.spacing - 1e-6; ++i) {  // until on pass 2
    Eigen::Vector2d h = (pts[i] - pts[i - 1]).normalized();
    if (h.x() < 0.0 && std::abs(pts[i].y()) < 1e-9) h = -h;  // backing up: the nose ahead
    const Eigen::Vector2d side(-h.y(), h.x());
    for (double along : {kReach, -2.0}) {
      for (double across : {-kHalfWidth, kHalfWidth}) {
        const Eigen::Vector2d c = pts[i] + along * h + across * side - stop;
        // The pile from 0.1 m ahead of the edge at the stop.
        const double in = std::min({c.x() - kReach - 0.1, kReach + kPileLength - c.x(),
                                    kHalfWidth - std::abs(c.y())});
        deepest = std::max(deepest, in);
      }
    }
  }
  return deepest;
}

TEST(Route, TheTurnKeepsClearOfThePileItLeft) {
  RouteSpec r = lawnmower();
  r.passes = 2;
  EXPECT_LT(deepest_into_pile(r), 0.0) << "back_up 8 m, turn radius 4 m";
  r.back_up = r.turn_radius;  // the least validate() takes
  EXPECT_LT(deepest_into_pile(r), 0.0);
  r.turn_radius = 1.0;
  r.back_up = 1.0;
  EXPECT_LT(deepest_into_pile(r), 0.0);
  r = lawnmower();
  r.passes = 2;
  r.back_up = 0.0;  // turning on from the stop
  EXPECT_GT(deepest_into_pile(r), 0.5);
}

TEST(Route, BadRoutesAreRejectedNamingTheKey) {
  Scenario s;
  s.route = lawnmower();
  s.route.spacing = 7.0;  // < 2 × 4 m
  try {
    validate(s);
    FAIL() << "spacing below two turn radii accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("route.spacing"), std::string::npos) << e.what();
  }
  s.route = lawnmower();
  s.route.work_start = 45.0;  // + work_end 6 > length 50
  EXPECT_THROW(validate(s), std::invalid_argument);
  s.route = lawnmower();
  s.route.back_up = 3.0;  // < turn radius 4 m: the turn reaches the pile
  try {
    validate(s);
    FAIL() << "back_up below the turn radius accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("route.back_up"), std::string::npos) << e.what();
  }
  s.route = lawnmower();
  s.route.work_start = 31.0;  // 31 + 6 + 6 + 8 > 50: no AUTO left in the passes after a turn
  EXPECT_THROW(validate(s), std::invalid_argument);
  s.route.passes = 0;  // no route: its other keys are not checked
  EXPECT_NO_THROW(validate(s));
  s.terrain.window = 20.0;
  EXPECT_THROW(validate(s), std::invalid_argument);
}

Scenario worksite_scenario() {
  Scenario s;
  s.name = "test-worksite";
  s.terrain.x_min = -20.0;
  s.terrain.x_max = 480.0;
  s.terrain.y_min = -250.0;
  s.terrain.y_max = 250.0;
  s.terrain.cell_size = 0.1;
  s.terrain.window = 40.0;
  s.terrain.frozen_depth = {{0.0, 0.5}};
  s.terrain.segments = {{100.0, 0.01}};
  s.terrain.roughness = 0.01;
  s.driver.speed = 1.0;
  s.driver.start_delay = 0.5;
  s.driver.initial_beta = 0.25;  // blade clear of the ground all along: nothing is cut
  s.route = lawnmower();
  s.route.raise_beta = 0.25;
  s.route.max_track_difference = 0.6;  // 1 m/s on a 4 m radius: v·B/r = 0.48 m/s
  s.duration = 1000.0;
  s.pass_length = 1000.0;
  return s;
}

TEST(WorksiteWindow, FollowsTheMachineOverARouteAndRemembersWhatChanged) {
  MachineParams m;
  Plant p(m, worksite_scenario(), 3);
  const int nodes = p.terrain().nx() * p.terrain().ny();
  EXPECT_EQ(p.terrain().nx(), 401);  // 40 m of 0.1 m cells, whole blocks
  // A hole dug by hand at (6, 3) (within the first window), and the soil volume then.
  const NodeIndex hole = p.terrain().nearest(6.0, 3.0);
  const double z_hole = p.terrain().surface_at(hole) - 0.3;
  p.terrain_mut().set_node(hole, z_hole, p.terrain().frozen_at(hole));
  const double v0 = p.total_bank_volume();
  std::size_t held_max = 0;
  double off_line_max = 0.0;  // |y − 12| in the middle of pass 2
  bool engaged = false;
  int engage_edges = 0;
  double z_back_seen = -1e9;
  while (!p.finished()) {
    p.step(0.01);
    held_max = std::max(held_max, p.nodes_held_outside());
    const PlantState& s = p.state();
    if (s.distance > 80.0 && s.distance < 95.0 && std::abs(s.yaw) > 3.0)
      off_line_max = std::max(off_line_max, std::abs(s.p_IV_I.y() - 12.0));
    // Back on pass 2 near the hole (the window reaches it again): the hole is as it was left.
    if (std::abs(s.yaw) > 3.0 && s.p_IV_I.x() < 12.0 && z_back_seen < -1e8)
      z_back_seen = p.terrain().surface_at(p.terrain().nearest(6.0, 3.0));
    if (p.engaged() && !engaged) ++engage_edges;
    engaged = p.engaged();
  }
  const PlantState& s = p.state();
  EXPECT_LT(s.t, 900.0) << "the route's end finishes the run";
  // The last pass stops work_end (6 m) short of its line's end at x = 50.
  EXPECT_LT((p.route()->points().back() - Eigen::Vector2d(44.0, 24.0)).norm(), 1e-9);
  EXPECT_LT((s.p_IV_I.head<2>() - Eigen::Vector2d(44.0, 24.0)).norm(), 1.0);
  EXPECT_GT(p.terrain_moves(), 5u);
  EXPECT_EQ(p.terrain().nx() * p.terrain().ny(), nodes);
  EXPECT_EQ(held_max, 1u) << "the hole, while outside the window";
  EXPECT_EQ(engage_edges, 3);
  EXPECT_LT(off_line_max, 0.5) << "the operator keeps to the pass line";
  // Soil conserved across every move (nothing was cut); the hole is back where it was.
  EXPECT_NEAR(p.total_bank_volume(), v0, 1e-9 * std::abs(v0) + 1e-9);
  EXPECT_NEAR(p.soil_moved_bank(), 0.3 * 0.01, 1e-9);
  EXPECT_DOUBLE_EQ(z_back_seen, z_hole);
}

}  // namespace
}  // namespace dozer::sim
