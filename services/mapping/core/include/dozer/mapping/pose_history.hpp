// History of vehicle states (dozer_msgs VehicleState, 100 Hz) for the pose at each lidar
// point's own time. Interpolation between the two bracketing samples: positions linear,
// attitudes by slerp, covariance linear. Time [s] on any clock the caller keeps consistent
// (the service uses Unix seconds).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstddef>
#include <limits>
#include <optional>

namespace dozer::mapping {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

struct VehicleSample {
  double t = 0.0;                                             // [s]
  Eigen::Vector3d p_IV_I = Eigen::Vector3d::Zero();           // [m]
  Eigen::Quaterniond q_IV = Eigen::Quaterniond::Identity();   // attitude of V in I
  Matrix6d pose_covariance = Matrix6d::Zero();                // over (x, y, z [m], rx, ry, rz [rad]) in I
  Eigen::Vector3d p_IE_I = Eigen::Vector3d::Zero();           // [m] blade edge centre e
  Eigen::Quaterniond q_IE = Eigen::Quaterniond::Identity();   // attitude of e in I

  Eigen::Isometry3d X_IV() const;
  Eigen::Isometry3d X_IE() const;
};

class PoseHistory {
 public:
  static constexpr std::size_t kCapacity = 512;  // 5 s at 100 Hz

  // Appends a sample; a sample not newer than the newest is ignored (returns false), and so is
  // one with a non-finite time, position, attitude or covariance (it would otherwise become the
  // newest and, NaN comparing false, make every later sample "not newer": a frozen history).
  // A sample stamped in the future is the caller's to refuse (the pose gate, pipeline.hpp): the
  // history cannot know the clock.
  bool push(const VehicleSample& s);
  // [s] at() does not interpolate between two samples farther apart than this (default: no
  // bound), e.g. across a stretch of states the pose gate refused.
  void set_max_gap(double gap) { max_gap_ = gap; }
  void clear() { size_ = 0; }
  std::size_t size() const { return size_; }
  std::optional<double> oldest_t() const;
  std::optional<double> newest_t() const;

  // The state at time t, or nothing when t lies before the oldest sample, more than
  // max_extrapolation [s] after the newest (then the newest is held, not extrapolated) or
  // between two samples more than max_gap apart.
  std::optional<VehicleSample> at(double t, double max_extrapolation = 0.05) const;

 private:
  const VehicleSample& get(std::size_t i) const { return buf_[(head_ + i) % kCapacity]; }
  std::array<VehicleSample, kCapacity> buf_{};
  std::size_t head_ = 0;  // index of the oldest
  std::size_t size_ = 0;
  double max_gap_ = std::numeric_limits<double>::infinity();
};

// Whether every field of the sample is finite (the pose gate and push() refuse others).
bool finite(const VehicleSample& s);

}  // namespace dozer::mapping
