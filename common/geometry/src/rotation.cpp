#include "dozer/geometry/rotation.hpp"

#include <cmath>
#include <numbers>

namespace dozer::geometry {

Eigen::Matrix3d R_from_rpy(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Matrix3d R_from_rpy(const Eigen::Vector3d& rpy) {
  return R_from_rpy(rpy.x(), rpy.y(), rpy.z());
}

Eigen::Quaterniond q_from_rpy(double roll, double pitch, double yaw) {
  return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX());
}

Eigen::Vector3d rpy_of(const Eigen::Matrix3d& R) {
  // R(2, 0) = −sin p, R(0, 0) = cos p cos y, R(1, 0) = cos p sin y, R(2, 1) = cos p sin r,
  // R(2, 2) = cos p cos r. atan2 keeps pitch accurate near ±π/2, where asin is ill-conditioned.
  const double c = std::hypot(R(0, 0), R(1, 0));
  const double pitch = std::atan2(-R(2, 0), c);
  if (c < 1e-10) {
    // Gimbal lock: only yaw − roll (p = +π/2) or yaw + roll (p = −π/2) is defined; roll := 0,
    // and then R(0, 1) = −sin yaw, R(1, 1) = cos yaw in both cases.
    return {0.0, pitch, std::atan2(-R(0, 1), R(1, 1))};
  }
  return {std::atan2(R(2, 1), R(2, 2)), pitch, std::atan2(R(1, 0), R(0, 0))};
}

double yaw_of(const Eigen::Matrix3d& R) {
  return std::atan2(R(1, 0), R(0, 0));
}

double yaw_of(const Eigen::Quaterniond& q) {
  return yaw_of(q.toRotationMatrix());
}

double yaw_from_true_heading(double heading) {
  double yaw = std::remainder(0.5 * std::numbers::pi - heading, 2.0 * std::numbers::pi);
  if (yaw <= -std::numbers::pi) yaw += 2.0 * std::numbers::pi;
  return yaw;
}

double true_heading_from_yaw(double yaw) {
  double h = std::fmod(0.5 * std::numbers::pi - yaw, 2.0 * std::numbers::pi);
  if (h < 0.0) h += 2.0 * std::numbers::pi;
  return h;
}

Eigen::Isometry3d make_pose(const Eigen::Vector3d& p_AB_A, const Eigen::Matrix3d& R_AB) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R_AB;
  X.translation() = p_AB_A;
  return X;
}

Eigen::Isometry3d make_pose(const Eigen::Vector3d& p_AB_A, const Eigen::Quaterniond& q_AB) {
  return make_pose(p_AB_A, q_AB.normalized().toRotationMatrix());
}

Eigen::Isometry3d pose_from_xyz_rpy(const Eigen::Vector3d& p_AB_A, const Eigen::Vector3d& rpy_AB) {
  return make_pose(p_AB_A, R_from_rpy(rpy_AB));
}

}  // namespace dozer::geometry
