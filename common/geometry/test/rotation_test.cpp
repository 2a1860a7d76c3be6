#include "dozer/geometry/rotation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace dozer::geometry {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(Rotation, SingleAxesByHand) {
  // Yaw 90°: x_B points north (+y of A), y_B points west (−x of A).
  const Eigen::Matrix3d Rz = R_from_rpy(0.0, 0.0, 0.5 * kPi);
  EXPECT_TRUE((Rz * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
  EXPECT_TRUE((Rz * Eigen::Vector3d::UnitY()).isApprox(-Eigen::Vector3d::UnitX(), 1e-12));
  // Pitch 25° (the lidar mount): the forward axis looks down, x = (cos 25°, 0, −sin 25°).
  const double p = 0.436332312998582;
  const Eigen::Vector3d x = R_from_rpy(0.0, p, 0.0) * Eigen::Vector3d::UnitX();
  EXPECT_NEAR(x.x(), 0.906307787, 1e-9);
  EXPECT_NEAR(x.y(), 0.0, 1e-15);
  EXPECT_NEAR(x.z(), -0.422618262, 1e-9);
  // Roll 30°: y_B tilts up, y = (0, cos 30°, sin 30°).
  const Eigen::Vector3d y = R_from_rpy(kPi / 6, 0.0, 0.0) * Eigen::Vector3d::UnitY();
  EXPECT_TRUE(y.isApprox(Eigen::Vector3d(0.0, std::sqrt(3.0) / 2, 0.5), 1e-12));
}

TEST(Rotation, ZyxOrderIsYawOfThePitchedFrame) {
  // Pitch 90° then yaw 90° (about the fixed z): x_B = Rz(90°) (0, 0, −1) = (0, 0, −1) and
  // z_B = Rz(90°) (1, 0, 0) = (0, 1, 0); the other order, Ry(90°) Rz(90°), gives z_B = (1, 0, 0).
  const Eigen::Matrix3d R = R_from_rpy(0.0, 0.5 * kPi, 0.5 * kPi);
  EXPECT_TRUE((R * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d(0, 0, -1), 1e-12));
  EXPECT_TRUE((R * Eigen::Vector3d::UnitZ()).isApprox(Eigen::Vector3d(0, 1, 0), 1e-12));
  const Eigen::Vector3d rpy(0.1, -0.2, 2.5);
  EXPECT_TRUE(
      R_from_rpy(rpy).isApprox(Eigen::Matrix3d(Eigen::AngleAxisd(2.5, Eigen::Vector3d::UnitZ()) *
                                               Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitY()) *
                                               Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX())),
                               1e-15));
  EXPECT_TRUE(q_from_rpy(0.1, -0.2, 2.5).toRotationMatrix().isApprox(R_from_rpy(rpy), 1e-15));
}

TEST(Rotation, RpyRoundTripsOverTheRange) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> angle(-kPi + 1e-6, kPi);
  std::uniform_real_distribution<double> pitch(-0.5 * kPi + 1e-3, 0.5 * kPi - 1e-3);
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d rpy(angle(rng), pitch(rng), angle(rng));
    const Eigen::Matrix3d R = R_from_rpy(rpy);
    const Eigen::Vector3d back = rpy_of(R);
    EXPECT_NEAR(back.x(), rpy.x(), 1e-9) << i;
    EXPECT_NEAR(back.y(), rpy.y(), 1e-9) << i;
    EXPECT_NEAR(back.z(), rpy.z(), 1e-9) << i;
    EXPECT_NEAR(yaw_of(R), rpy.z(), 1e-9) << i;
    EXPECT_NEAR(yaw_of(Eigen::Quaterniond(R)), rpy.z(), 1e-9) << i;
  }
}

TEST(Rotation, GimbalLockKeepsTheRotation) {
  const Eigen::Matrix3d R = R_from_rpy(0.3, 0.5 * kPi, 1.0);
  const Eigen::Vector3d rpy = rpy_of(R);
  EXPECT_EQ(rpy.x(), 0.0);
  EXPECT_NEAR(rpy.y(), 0.5 * kPi, 1e-9);
  EXPECT_TRUE(R_from_rpy(rpy).isApprox(R, 1e-9));  // yaw carries yaw − roll = 0.7
  EXPECT_NEAR(rpy.z(), 0.7, 1e-9);
}

TEST(Rotation, YawIgnoresPitchAndRoll) {
  // A dozer nosing 20° down a slope and rolled 5° still heads where its x axis points.
  EXPECT_NEAR(yaw_of(R_from_rpy(0.087, 0.35, -2.0)), -2.0, 1e-12);
  EXPECT_NEAR(yaw_of(Eigen::Matrix3d::Identity()), 0.0, 0.0);
  EXPECT_NEAR(yaw_of(R_from_rpy(0.0, 0.0, kPi)), kPi, 1e-12);  // (−π, π]: +π, not −π
}

TEST(Heading, TrueHeadingIsClockwiseFromNorth) {
  EXPECT_NEAR(true_heading_from_yaw(0.0), kPi / 2, 1e-12);    // facing east
  EXPECT_NEAR(true_heading_from_yaw(kPi / 2), 0.0, 1e-12);    // north
  EXPECT_NEAR(true_heading_from_yaw(-kPi / 2), kPi, 1e-12);   // south
  EXPECT_NEAR(true_heading_from_yaw(kPi), 1.5 * kPi, 1e-12);  // west
  EXPECT_NEAR(yaw_from_true_heading(0.0), kPi / 2, 1e-12);
  EXPECT_NEAR(yaw_from_true_heading(kPi / 2), 0.0, 1e-12);
  EXPECT_NEAR(yaw_from_true_heading(1.5 * kPi), kPi, 1e-12);  // west: +π
  for (double yaw = -3.1; yaw <= 3.1; yaw += 0.05) {
    const double h = true_heading_from_yaw(yaw);
    EXPECT_GE(h, 0.0);
    EXPECT_LT(h, 2.0 * kPi);
    EXPECT_NEAR(yaw_from_true_heading(h), yaw, 1e-12);
  }
}

TEST(Pose, MountPoseMapsSensorPointsIntoTheBody) {
  // Lidar 0.8 m ahead of and 1.3 m above V, pitched 90° down: a point 2 m along x_s lies 2 m
  // below the sensor.
  const Eigen::Isometry3d X_VS = pose_from_xyz_rpy({0.8, 0.0, 1.3}, {0.0, 0.5 * kPi, 0.0});
  EXPECT_TRUE(
      (X_VS * Eigen::Vector3d(2.0, 0.0, 0.0)).isApprox(Eigen::Vector3d(0.8, 0.0, -0.7), 1e-12));
  // Composition by matching letters: X_IS = X_IV · X_VS.
  const Eigen::Isometry3d X_IV =
      make_pose(Eigen::Vector3d(10.0, 5.0, 0.0), q_from_rpy(0.0, 0.0, 0.5 * kPi));
  const Eigen::Vector3d p_IS_I = (X_IV * X_VS).translation();
  EXPECT_TRUE(p_IS_I.isApprox(Eigen::Vector3d(10.0, 5.8, 1.3), 1e-12));
  // The quaternion form normalizes.
  const Eigen::Quaterniond q(2.0, 0.0, 0.0, 0.0);
  EXPECT_TRUE(
      make_pose(Eigen::Vector3d::Zero(), q).linear().isApprox(Eigen::Matrix3d::Identity(), 1e-15));
}

}  // namespace
}  // namespace dozer::geometry
