// Synthetic ground truth and sensors for the control-core tests (fixed seeds). The trajectory is
// generated with the same discrete kinematics the EKF uses, so a noise-free IMU reproduces it
// exactly, and it obeys the nonholonomic constraint at the track contact centre r_VN_V.
#pragma once

#include <Eigen/Geometry>

#include <cmath>
#include <random>

#include "dozer/control/localization.hpp"

namespace dozer::control::test {

struct SyntheticParams {
  double speed = 0.4;        // [m/s] mean forward speed of the contact centre
  double speed_wave = 0.1;   // [m/s] amplitude of its variation
  double roll_rate = 0.03;   // [rad/s] amplitudes of the body rates
  double pitch_rate = 0.04;
  double yaw_rate = 0.05;
  double gyro_noise = 5e-4;  // [rad/s/√Hz] as the filter assumes
  double accel_noise = 0.01; // [m/s²/√Hz]
  double gyro_bias_walk = 2e-5;
  double accel_bias_walk = 2e-4;
  Eigen::Vector3d b_g{1e-3, -2e-3, 1.5e-3};  // [rad/s] initial true gyro bias
  Eigen::Vector3d b_a{0.03, -0.02, 0.04};    // [m/s²] initial true accelerometer bias
  Eigen::Vector3d r_VN_V{-0.3, 0.0, -1.8};
  double gravity = 9.81;
};

class Synthetic {
 public:
  using State = Localization::State;

  Synthetic(const SyntheticParams& p, unsigned seed) : p_(p), rng_(seed) {
    x_.q_IV = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) *
              Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitY());
    x_.p_IV_I = Eigen::Vector3d(10.0, -5.0, 101.8);
    x_.b_g = p.b_g;
    x_.b_a = p.b_a;
    x_.v_IV_I = velocity(x_.q_IV, 0.0);
  }

  Eigen::Vector3d omega(double t) const {
    return {p_.roll_rate * std::sin(0.7 * t), p_.pitch_rate * std::sin(0.5 * t + 1.0),
            p_.yaw_rate * std::sin(0.2 * t)};
  }
  double speed(double t) const { return p_.speed + p_.speed_wave * std::sin(0.3 * t); }
  Eigen::Vector3d velocity(const Eigen::Quaterniond& q, double t) const {
    return q * (Eigen::Vector3d(speed(t), 0.0, 0.0) - omega(t).cross(p_.r_VN_V));
  }

  // Advances the truth by dt and returns the IMU sample of that step (noisy unless `clean`).
  ImuInput step(double dt, bool clean = false) {
    const Eigen::Vector3d w = omega(t_);
    Eigen::Quaterniond q1 = x_.q_IV * Eigen::Quaterniond(Eigen::AngleAxisd(w.norm() * dt,
                                                           w.norm() > 0 ? Eigen::Vector3d(w.normalized()) : Eigen::Vector3d::UnitX()));
    q1.normalize();
    const Eigen::Vector3d v1 = velocity(q1, t_ + dt);
    const Eigen::Vector3d a = (v1 - x_.v_IV_I) / dt;
    ImuInput imu;
    imu.w_V = w + x_.b_g;
    imu.f_V = x_.q_IV.conjugate() * (a + Eigen::Vector3d(0.0, 0.0, p_.gravity)) + x_.b_a;
    if (!clean) {
      for (int i = 0; i < 3; ++i) {
        imu.w_V[i] += n_(rng_) * p_.gyro_noise / std::sqrt(dt);
        imu.f_V[i] += n_(rng_) * p_.accel_noise / std::sqrt(dt);
      }
      for (int i = 0; i < 3; ++i) {
        x_.b_g[i] += n_(rng_) * p_.gyro_bias_walk * std::sqrt(dt);
        x_.b_a[i] += n_(rng_) * p_.accel_bias_walk * std::sqrt(dt);
      }
    }
    x_.p_IV_I += x_.v_IV_I * dt + 0.5 * a * dt * dt;
    x_.v_IV_I = v1;
    x_.q_IV = q1;
    t_ += dt;
    return imu;
  }

  GnssFix gnss(const Eigen::Vector3d& r_VA_V, double sigma) {
    GnssFix f;
    f.p_IA_I = x_.p_IV_I + x_.q_IV * r_VA_V;
    for (int i = 0; i < 3; ++i) f.p_IA_I[i] += n_(rng_) * sigma;
    f.sigma_enu.setConstant(sigma);
    f.quality = FixQuality::kRtkFixed;
    return f;
  }
  HeadingFix heading(double sigma) {
    const Eigen::Vector3d u = x_.q_IV * Eigen::Vector3d::UnitX();
    return {std::atan2(u.y(), u.x()) + n_(rng_) * sigma, sigma};
  }
  double normal() { return n_(rng_); }

  const State& truth() const { return x_; }
  double t() const { return t_; }

 private:
  SyntheticParams p_;
  std::mt19937 rng_;
  std::normal_distribution<double> n_{0.0, 1.0};
  State x_;
  double t_ = 0.0;
};

}  // namespace dozer::control::test
