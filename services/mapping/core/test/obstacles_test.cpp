#include "dozer/mapping/obstacles.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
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

}  // namespace
}  // namespace dozer::mapping
