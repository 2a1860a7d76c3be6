#include "dozer/mapping/obstacles.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

namespace dozer::mapping {
namespace {

// A sensor 2.1 m above flat ground at the origin; a person (0.4 m wide, 0.7..1.5 m) 5 m ahead.
std::vector<ObstaclePoint> person_frame() {
  std::vector<ObstaclePoint> pts;
  for (double z = 0.7; z <= 1.5; z += 0.1) {
    for (double y = -0.2; y <= 0.2; y += 0.1) {
      pts.push_back({Eigen::Vector3f(5.0F, static_cast<float>(y), static_cast<float>(z)), true});
    }
  }
  return pts;
}

// Ground returns 6..40 m ahead: their rays pass 5 m ahead at 2.1·(1 − 5/x) = 0.35..1.84 m.
std::vector<ObstaclePoint> ground_frame() {
  std::vector<ObstaclePoint> pts;
  for (double x = 6.0; x <= 40.0; x += 0.1) {
    for (double y = -0.5; y <= 0.5; y += 0.1) {
      pts.push_back({Eigen::Vector3f(static_cast<float>(x), static_cast<float>(y), 0.0F), false});
    }
  }
  return pts;
}

TEST(ObstacleMap, PersonInTheBladePathIsReportedThenClearedWhenGone) {
  ObstacleMap om(ObstacleParams{}, 0.2);
  const Eigen::Vector3d sensor(0.0, 0.0, 2.1);
  const Eigen::Vector3d e(1.0, 0.0, 0.0);
  const auto person = person_frame();
  om.insert(sensor, person);
  // One hit (p = 0.6) is below the 0.7 occupancy threshold: dust does not persist.
  EXPECT_FALSE(om.query(e, 0.0, 8.0).in_path);
  for (int i = 0; i < 3; ++i) om.insert(sensor, person);
  const ObstacleReport r = om.query(e, 0.0, 8.0);
  EXPECT_TRUE(r.in_path);
  EXPECT_NEAR(r.distance, 4.0, 0.2);  // from e at x = 1 to the person at x = 5
  EXPECT_FALSE(om.query(e, 3.14159, 8.0).in_path);  // not behind
  // The person walks away; rays to the ground through that space clear it.
  const auto ground = ground_frame();
  for (int i = 0; i < 10; ++i) om.insert(sensor, ground);
  EXPECT_FALSE(om.query(e, 0.0, 8.0).in_path);
  const auto file = std::filesystem::temp_directory_path() / "dozer_obstacles_test.bt";
  ASSERT_TRUE(om.save(file.string()));
  EXPECT_GT(std::filesystem::file_size(file), 0U);
  std::filesystem::remove(file);
}

// Eviction (the layer follows the elevation map's evict_distance): a person 200 m away and the
// free space around it go, the person near the machine stays, and the tree takes new points
// afterwards (OctoMap's own deleteNode aborts on a node it emptied: EvictingOcTree).
TEST(ObstacleMap, EvictFarDropsFarVoxelsAndKeepsNearOnes) {
  ObstacleMap om(ObstacleParams{}, 0.2);
  auto shifted = [](std::vector<ObstaclePoint> pts, float dx, float dy) {
    for (auto& q : pts) {
      q.p_I.x() += dx;
      q.p_I.y() += dy;
    }
    return pts;
  };
  const Eigen::Vector3d near_sensor(0.0, 0.0, 2.1);
  const Eigen::Vector3d far_sensor(200.0, 0.0, 2.1);
  for (int i = 0; i < 4; ++i) {
    om.insert(near_sensor, person_frame());
    om.insert(far_sensor, shifted(person_frame(), 200.0F, 0.0F));
    om.insert(far_sensor, shifted(ground_frame(), 200.0F, 20.0F));  // rays clear of the person
  }
  const Eigen::Vector3d e_near(1.0, 0.0, 0.0);
  const Eigen::Vector3d e_far(201.0, 0.0, 0.0);
  ASSERT_TRUE(om.query(e_near, 0.0, 8.0).in_path);
  ASSERT_TRUE(om.query(e_far, 0.0, 8.0).in_path);
  const std::size_t bytes = om.memory_bytes();
  const std::size_t occupied = om.occupied_leaves();
  EXPECT_GT(om.evict_far(Eigen::Vector2d(0.0, 0.0), 60.0), 0U);
  EXPECT_TRUE(om.query(e_near, 0.0, 8.0).in_path);
  EXPECT_FALSE(om.query(e_far, 0.0, 8.0).in_path);
  EXPECT_LT(om.occupied_leaves(), occupied);
  EXPECT_LT(om.memory_bytes(), bytes / 2) << "the far ground's free voxels went too";
  EXPECT_EQ(om.evict_far(Eigen::Vector2d(0.0, 0.0), 60.0), 0U) << "nothing left to drop";
  // Everything (the root emptied), then new points again.
  EXPECT_GT(om.evict_far(Eigen::Vector2d(1000.0, 0.0), 1.0), 0U);
  EXPECT_FALSE(om.query(e_near, 0.0, 8.0).in_path);
  EXPECT_EQ(om.occupied_leaves(), 0U);
  for (int i = 0; i < 4; ++i) om.insert(near_sensor, person_frame());
  EXPECT_TRUE(om.query(e_near, 0.0, 8.0).in_path);
}

// query() reads only the tree's shape and its leaves, so it does not refresh the inner nodes
// (a walk of the whole tree, once per frame in the pipeline): the reports are the same with the
// inner nodes brought up to date before every query (save() does) and never. Random frames of
// people, posts and ground around a moving sensor, fixed seed, with eviction in between.
TEST(ObstacleMap, QueriesDoNotDependOnTheInnerNodes) {
  ObstacleParams params;
  ObstacleMap fresh(params, 0.2), lazy(params, 0.2);
  std::mt19937 rng(17);
  std::uniform_real_distribution<float> u(0.0F, 1.0F);
  const std::string bt = (std::filesystem::temp_directory_path() / "dozer_obstacles_inner.bt").string();
  std::size_t in_path = 0, clear = 0;
  for (int f = 0; f < 40; ++f) {
    const Eigen::Vector3d sensor(0.3 * f, 0.1 * f, 2.1);
    std::vector<ObstaclePoint> pts;
    for (int k = 0; k < 400; ++k) {
      const float x = static_cast<float>(sensor.x()) + 2.0F + 12.0F * u(rng);
      const float y = static_cast<float>(sensor.y()) - 6.0F + 12.0F * u(rng);
      const bool up = u(rng) < 0.3F;
      pts.push_back({Eigen::Vector3f(x, y, up ? 0.7F + 1.0F * u(rng) : 0.0F), up});
    }
    // A person standing at (9, 1) for a while, then gone.
    if (f < 25) {
      for (const ObstaclePoint& q : person_frame()) pts.push_back({q.p_I + Eigen::Vector3f(4.0F, 1.0F, 0.0F), true});
    }
    fresh.insert(sensor, pts);
    lazy.insert(sensor, pts);
    if (f % 10 == 9) {
      EXPECT_EQ(fresh.evict_far(sensor.head<2>(), 12.0), lazy.evict_far(sensor.head<2>(), 12.0));
    }
    ASSERT_TRUE(fresh.save(bt));  // updateInnerOccupancy() on `fresh` only
    for (int h = 0; h < 8; ++h) {
      const Eigen::Vector3d e = sensor + Eigen::Vector3d(1.0, 0.0, -2.1);
      const double heading = -0.6 + 0.15 * h;
      const ObstacleReport a = fresh.query(e, heading, 8.0);
      const ObstacleReport b = lazy.query(e, heading, 8.0);
      EXPECT_EQ(a.in_path, b.in_path);
      EXPECT_EQ(a.ahead, b.ahead);
      EXPECT_EQ(a.occupied_voxels, b.occupied_voxels);
      EXPECT_EQ(a.distance, b.distance);
      EXPECT_EQ(a.ahead_distance, b.ahead_distance);
      (a.ahead ? in_path : clear) += 1;
    }
    EXPECT_EQ(fresh.occupied_leaves(), lazy.occupied_leaves());
  }
  std::filesystem::remove(bt);
  EXPECT_GT(in_path, 10U);  // both answers occur
  EXPECT_GT(clear, 10U);
}

// Non-finite or out-of-range coordinates (a corrupt pose or point) are skipped without a word
// from OctoMap (it logged one "out of bounds" line per point: a stream of them flooded stderr, and
// a huge finite one was undefined behaviour in its key cast) and change nothing.
TEST(ObstacleMap, NonFiniteAndOutOfRangeCoordinatesAreSkippedSilently) {
  ObstacleMap om(ObstacleParams{}, 0.2);
  const Eigen::Vector3d e(1.0, 0.0, 0.0);
  std::vector<ObstaclePoint> bad = person_frame();
  for (auto& q : bad) q.p_I.x() = std::nanf("");
  testing::internal::CaptureStderr();
  for (int i = 0; i < 4; ++i) om.insert(Eigen::Vector3d(0.0, 0.0, 2.1), bad);
  for (int i = 0; i < 4; ++i) om.insert(Eigen::Vector3d(std::nan(""), 0.0, 2.1), person_frame());
  // Finite but far beyond OctoMap's key range (±32768 voxels): its int cast would be undefined
  // behaviour (fuzz_mapping_intake, UBSan: -4.37e29 outside the range of int).
  std::vector<ObstaclePoint> far = person_frame();
  for (auto& q : far) q.p_I.x() = -4.37e29F;
  for (int i = 0; i < 4; ++i) om.insert(Eigen::Vector3d(0.0, 0.0, 2.1), far);
  for (int i = 0; i < 4; ++i) om.insert(Eigen::Vector3d(1e12, 0.0, 2.1), person_frame());
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(err, "");
  EXPECT_FALSE(om.query(e, 0.0, 8.0).in_path);
  EXPECT_FALSE(om.query(Eigen::Vector3d(-4.37e29, 0.0, 0.0), 0.0, 8.0).in_path);
  EXPECT_FALSE(om.query(Eigen::Vector3d(std::nan(""), 0.0, 0.0), 0.0, 8.0).in_path);
}

// What control is told (ahead, ahead_distance) starts corridor_start ahead of e: a voxel at the
// blade's own fringe (a mast top 0.1 m ahead of the edge) zeroes the confidence (in_path) but
// is not an obstacle for control; the person 4 m ahead is both.
TEST(ObstacleMap, TheSignalToControlStartsAtCorridorStart) {
  ObstacleParams params;
  ASSERT_DOUBLE_EQ(params.corridor_start, 0.5);
  ObstacleMap om(params, 0.2);
  const Eigen::Vector3d sensor(0.0, 0.0, 2.1);
  const Eigen::Vector3d e(1.0, 0.0, 0.0);
  const std::vector<ObstaclePoint> mast{{Eigen::Vector3f(1.1F, -1.85F, 2.1F), true}};
  for (int i = 0; i < 4; ++i) om.insert(sensor, mast);
  const ObstacleReport fringe = om.query(e, 0.0, 8.0);
  EXPECT_TRUE(fringe.in_path);
  EXPECT_FALSE(fringe.ahead) << "the blade's own parts are not an obstacle for control";
  EXPECT_DOUBLE_EQ(fringe.ahead_distance, 8.0);
  const auto person = person_frame();
  for (int i = 0; i < 4; ++i) om.insert(sensor, person);
  const ObstacleReport r = om.query(e, 0.0, 8.0);
  EXPECT_TRUE(r.ahead);
  EXPECT_NEAR(r.ahead_distance, 4.0, 0.2);
  EXPECT_LT(r.distance, 0.5) << "the confidence's corridor still starts at e";
}


// ---- Soil the machine moved is terrain (ObstacleParams::terrain_slope) ----
// The scene of the rule, as the integrator leaves it: the ground z = 0 observed everywhere in
// the map; where the true surface rises less than height_above_ground (0.6 m) above a cell its
// returns were fused (the cell follows the surface), where it rises more the cell stays at the
// old ground and the returns go to the obstacle layer as above-ground points.
constexpr double kRes = 0.2;
constexpr double kHeight = 0.6;  // ObstacleParams::height_above_ground

// A heap across the lane: rises at `slope` from x = 6 m to its crest, 1.26 m high at slope 0.7
// (tan 35°, inside the 30–40° of loose soil), and falls beyond it; |y| ≤ 1.6 m (a blade's width).
double heap_z(double x, double y, double slope = 0.7) {
  if (std::fabs(y) > 1.6) return 0.0;
  const double crest = 6.0 + 1.26 / slope;
  return std::max(0.0, 1.26 - slope * std::fabs(x - crest));
}

ElevationMap ground_map(const std::function<double(double, double)>& surface) {
  GridParams g;
  g.resolution = kRes;
  ElevationMap map(g, ForgetParams{});
  map.set_time_origin(0.0);
  for (int iy = -20; iy < 20; ++iy) {
    for (int ix = -5; ix < 60; ++ix) {
      const CellIndex c{ix, iy};
      Cell& cell = map.tile_for_update(tile_of(c))->cells[static_cast<std::size_t>(offset_in_tile(c))];
      const Position p = center_of(c, kRes);
      const double z = surface(p.x(), p.y());
      cell.z = z <= kHeight ? static_cast<float>(z) : 0.0F;  // fused, or left at the old ground
      cell.variance = 1e-4F;
      cell.count = 20;
    }
  }
  return map;
}

// The returns of a surface over [xa, xb] × [ya, yb] that stand more than kHeight above the map:
// the obstacle layer's above-ground points (a 5 cm lattice).
void add_points(const ElevationMap& map, const std::function<double(double, double)>& surface,
                double xa, double xb, double ya, double yb, std::vector<ObstaclePoint>& out) {
  for (double x = xa; x <= xb + 1e-9; x += 0.05) {
    for (double y = ya; y <= yb + 1e-9; y += 0.05) {
      const double z = surface(x, y);
      const Cell* c = map.find_cell(index_of(Position(x, y), kRes));
      if (c != nullptr && z - static_cast<double>(c->z) > kHeight) {
        out.push_back({Eigen::Vector3f(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)), true});
      }
    }
  }
}

// A person-sized box (0.5 × 0.5 × 1.8 m, the simulator's obstacle.yaml) standing at x0 on the
// ground g: its front face toward the sensor (x = x0) and its top.
void add_box(double x0, double g, std::vector<ObstaclePoint>& out) {
  for (double y = -0.25; y <= 0.25 + 1e-9; y += 0.05) {
    for (double z = g + 0.05; z <= g + 1.8 + 1e-9; z += 0.05) {
      out.push_back({Eigen::Vector3f(static_cast<float>(x0), static_cast<float>(y), static_cast<float>(z)), true});
    }
    for (double x = x0; x <= x0 + 0.5 + 1e-9; x += 0.05) {
      out.push_back({Eigen::Vector3f(static_cast<float>(x), static_cast<float>(y), static_cast<float>(g + 1.8)), true});
    }
  }
}

// The shipped layer after four frames of the points from a sensor 3 m up at the origin (three
// hits occupy a voxel).
std::unique_ptr<ObstacleMap> layer_of(const std::vector<ObstaclePoint>& pts) {
  auto om = std::make_unique<ObstacleMap>(ObstacleParams{}, kRes);
  for (int i = 0; i < 4; ++i) om->insert(Eigen::Vector3d(0.0, 0.0, 3.0), pts);
  return om;
}

TEST(ObstacleTerrain, AHeapRisingAtTheAngleOfReposeIsTerrain) {
  const auto heap = [](double x, double y) { return heap_z(x, y); };
  const ElevationMap map = ground_map(heap);
  std::vector<ObstaclePoint> pts;
  add_points(map, heap, 6.0, 7.8, -1.6, 1.6, pts);  // up to the crest: the lee is hidden
  ASSERT_GT(pts.size(), 100U);
  const auto om = layer_of(pts);
  const Eigen::Vector3d e(3.0, 0.0, 0.0);
  // Without the rule every occupied voxel of the heap is an obstacle (what stopped the passes).
  const ObstacleReport bare = om->query(e, 0.0, 8.0);
  ASSERT_TRUE(bare.ahead);
  EXPECT_NEAR(bare.ahead_distance, 4.0, 0.3);  // the heap's face at x ≈ 6.9 m
  // With the map: the heap's voxels climb from the fused foot at ≤ 0.7 per metre.
  const ObstacleReport r = om->query(e, 0.0, 8.0, &map);
  EXPECT_FALSE(r.in_path);
  EXPECT_FALSE(r.ahead);
  EXPECT_EQ(r.occupied_voxels, 0U);
  EXPECT_EQ(r.terrain_voxels, bare.occupied_voxels);
}

TEST(ObstacleTerrain, ASteeperThanReposeFaceIsAnObstacle) {
  // The same heap with a 1.5 (56°) face: no soil stands so; something else does (a wall, a
  // machine's side). Its first voxel column stands 0.3 m above its foot over one cell.
  const auto wall = [](double x, double y) { return heap_z(x, y, 3.0); };
  const ElevationMap map = ground_map(wall);
  std::vector<ObstaclePoint> pts;
  add_points(map, wall, 6.0, 7.0, -1.6, 1.6, pts);
  ASSERT_GT(pts.size(), 50U);
  const ObstacleReport r = layer_of(pts)->query(Eigen::Vector3d(3.0, 0.0, 0.0), 0.0, 8.0, &map);
  EXPECT_TRUE(r.ahead);
  EXPECT_NEAR(r.ahead_distance, 3.2, 0.3);
}

// The cells of the box's face (x = 7.05 m, the box's width) at height z [m]: its low returns
// fused into them pulled them up.
void raise_face_cells(ElevationMap& map, float z) {
  for (int iy = -2; iy <= 1; ++iy) {
    const CellIndex c = index_of(Position(7.05, iy * kRes + 0.1), kRes);
    map.tile_for_update(tile_of(c))->cells[static_cast<std::size_t>(offset_in_tile(c))].z = z;
  }
}

TEST(ObstacleTerrain, ABoxOnFlatGroundIsAnObstacle) {
  const auto flat = [](double, double) { return 0.0; };
  ElevationMap map = ground_map(flat);
  // The box's low face returns (< 0.6 m) were fused into the face's own cells and pulled them
  // up (docs/reliability.md): the worst case measured, 0.5 m.
  raise_face_cells(map, 0.5F);
  std::vector<ObstaclePoint> pts;
  add_box(7.02, 0.0, pts);
  const auto om = layer_of(pts);
  const ObstacleReport r = om->query(Eigen::Vector3d(3.0, 0.0, 0.0), 0.0, 8.0, &map);
  EXPECT_TRUE(r.ahead);
  EXPECT_NEAR(r.ahead_distance, 4.0, 0.2);
  EXPECT_EQ(r.terrain_voxels, 0U);
  EXPECT_EQ(r.occupied_voxels, om->query(Eigen::Vector3d(3.0, 0.0, 0.0), 0.0, 8.0).occupied_voxels);
}

TEST(ObstacleTerrain, ABoxWhoseFaceCellsClimbedItIsStillAnObstacle) {
  // The face's cells fused their way up to 1.6 m: the box's top (1.8 m) is then less than a
  // step above them, but they are no ground (a step above the ground in front of them), so
  // they carry nothing.
  const auto flat = [](double, double) { return 0.0; };
  ElevationMap map = ground_map(flat);
  raise_face_cells(map, 1.6F);
  std::vector<ObstaclePoint> pts;
  add_box(7.02, 0.0, pts);
  const auto om = layer_of(pts);
  const ObstacleReport r = om->query(Eigen::Vector3d(3.0, 0.0, 0.0), 0.0, 8.0, &map);
  EXPECT_TRUE(r.ahead);
  EXPECT_NEAR(r.ahead_distance, 4.0, 0.2);
  EXPECT_EQ(r.terrain_voxels, 0U);
}

TEST(ObstacleTerrain, ABoxStandingOnAHeapIsAnObstacleAndTheHeapAroundItTerrain) {
  const auto heap = [](double x, double y) { return heap_z(x, y); };
  const ElevationMap map = ground_map(heap);
  std::vector<ObstaclePoint> pts;
  add_points(map, heap, 6.0, 7.8, -1.6, 1.6, pts);  // up to the crest: the lee is hidden
  add_box(7.5, heap_z(7.5, 0.0), pts);  // on the heap's slope, 1.05 m up
  const auto om = layer_of(pts);
  const ObstacleReport r = om->query(Eigen::Vector3d(3.0, 0.0, 0.0), 0.0, 8.0, &map);
  EXPECT_TRUE(r.ahead);
  EXPECT_NEAR(r.ahead_distance, 4.5, 0.2);  // the box's face, not the heap's foot at 3.9 m
  EXPECT_GT(r.terrain_voxels, 0U);          // the heap beside the box is still terrain
}

TEST(ObstacleTerrain, SlopeZeroSwitchesTheRuleOff) {
  const auto heap = [](double x, double y) { return heap_z(x, y); };
  const ElevationMap map = ground_map(heap);
  std::vector<ObstaclePoint> pts;
  add_points(map, heap, 6.0, 7.8, -1.6, 1.6, pts);  // up to the crest: the lee is hidden
  ObstacleParams p;
  p.terrain_slope = 0.0;
  ObstacleMap om(p, kRes);
  for (int i = 0; i < 4; ++i) om.insert(Eigen::Vector3d(0.0, 0.0, 3.0), pts);
  EXPECT_TRUE(om.query(Eigen::Vector3d(3.0, 0.0, 0.0), 0.0, 8.0, &map).ahead);
}

}  // namespace
}  // namespace dozer::mapping
