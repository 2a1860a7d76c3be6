#include "dozer/mapping/pose_history.hpp"

#include <cmath>

namespace dozer::mapping {

Eigen::Isometry3d VehicleSample::X_IV() const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = q_IV.toRotationMatrix();
  X.translation() = p_IV_I;
  return X;
}

Eigen::Isometry3d VehicleSample::X_IE() const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = q_IE.toRotationMatrix();
  X.translation() = p_IE_I;
  return X;
}

bool finite(const VehicleSample& s) {
  return std::isfinite(s.t) && s.p_IV_I.allFinite() && s.q_IV.coeffs().allFinite() && s.pose_covariance.allFinite() &&
         s.p_IE_I.allFinite() && s.q_IE.coeffs().allFinite();
}

bool PoseHistory::push(const VehicleSample& s) {
  if (!finite(s)) return false;
  if (size_ > 0 && !(s.t > get(size_ - 1).t)) return false;
  if (size_ < kCapacity) {
    buf_[(head_ + size_) % kCapacity] = s;
    ++size_;
  } else {
    buf_[head_] = s;
    head_ = (head_ + 1) % kCapacity;
  }
  return true;
}

std::optional<double> PoseHistory::oldest_t() const {
  if (size_ == 0) return std::nullopt;
  return get(0).t;
}
std::optional<double> PoseHistory::newest_t() const {
  if (size_ == 0) return std::nullopt;
  return get(size_ - 1).t;
}

std::optional<VehicleSample> PoseHistory::at(double t, double max_extrapolation) const {
  if (size_ == 0 || t < get(0).t) return std::nullopt;
  const VehicleSample& newest = get(size_ - 1);
  if (t >= newest.t) {
    if (t - newest.t > max_extrapolation) return std::nullopt;
    VehicleSample s = newest;
    s.t = t;
    return s;
  }
  // Binary search for the last sample with t_i <= t.
  std::size_t lo = 0;
  std::size_t hi = size_ - 1;
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    if (get(mid).t <= t) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  const VehicleSample& a = get(lo);
  const VehicleSample& b = get(lo + 1);
  if (b.t - a.t > max_gap_) return std::nullopt;
  const double f = (t - a.t) / (b.t - a.t);
  VehicleSample s;
  s.t = t;
  s.p_IV_I = a.p_IV_I + f * (b.p_IV_I - a.p_IV_I);
  s.q_IV = a.q_IV.slerp(f, b.q_IV);
  s.pose_covariance = a.pose_covariance + f * (b.pose_covariance - a.pose_covariance);
  s.p_IE_I = a.p_IE_I + f * (b.p_IE_I - a.p_IE_I);
  s.q_IE = a.q_IE.slerp(f, b.q_IE);
  return s;
}

}  // namespace dozer::mapping
