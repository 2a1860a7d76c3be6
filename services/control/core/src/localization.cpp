#include "dozer/control/localization.hpp"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "dozer/geometry/rotation.hpp"

namespace dozer::control {
namespace {

using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;

Mat3 skew(const Vec3& v) {
  Mat3 m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

Eigen::Quaterniond exp_q(const Vec3& phi) {
  const double a = phi.norm();
  if (a < 1e-12) return Eigen::Quaterniond(1.0, 0.5 * phi.x(), 0.5 * phi.y(), 0.5 * phi.z()).normalized();
  return Eigen::Quaterniond(Eigen::AngleAxisd(a, phi / a));
}

Vec3 log_q(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in;
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const Vec3 v = q.vec();
  const double s = v.norm();
  if (s < 1e-12) return 2.0 * v;
  return 2.0 * std::atan2(s, q.w()) * v / s;
}

// Right Jacobian of SO(3).
Mat3 right_jacobian(const Vec3& phi) {
  const double a = phi.norm();
  const Mat3 K = skew(phi);
  if (a < 1e-6) return Mat3::Identity() - 0.5 * K;
  const double a2 = a * a;
  return Mat3::Identity() - (1.0 - std::cos(a)) / a2 * K + (a - std::sin(a)) / (a2 * a) * K * K;
}

double wrap_pi(double a) {
  a = std::remainder(a, 2.0 * std::numbers::pi);
  return a;
}

// All entries finite: x − x is 0 for a finite x and NaN for ±inf or NaN, so the sum is 0 exactly
// when every entry is finite (vectorized, no per-entry branch; IEEE arithmetic, no fast-math).
bool finite(const Localization::Covariance& P) { return (P - P).sum() == 0.0; }

// P ← ½ (P + Pᵀ), exactly symmetric afterwards.
void symmetrize(Localization::Covariance& P) {
  for (int j = 0; j < Localization::kN; ++j) {
    for (int i = 0; i < j; ++i) {
      const double m = 0.5 * (P(i, j) + P(j, i));
      P(i, j) = m;
      P(j, i) = m;
    }
  }
}

}  // namespace

Localization::Localization(const LocalizationParams& params) : p_(params) {
  p_.adapt_window = std::clamp(p_.adapt_window, 1, static_cast<int>(adapt_ring_.size()));
  const double n = p_.baseline_V.norm();
  p_.baseline_V = n > 0.0 ? Vec3(p_.baseline_V / n) : Vec3::UnitX();
}

void Localization::initialize(const State& x, bool yaw_known) {
  motion_count_ = 0;  // motion before a (re)start is not this filter's
  motion_head_ = 0;
  x_ = x;
  x_.q_IV.normalize();
  P_.setZero();
  const double sa = p_.init_sigma_attitude;
  const double sy = yaw_known ? p_.init_sigma_attitude : p_.init_sigma_yaw;
  // δθ is in V; the yaw uncertainty is about z_I. Build it in I and rotate into V.
  const Mat3 R = x_.q_IV.toRotationMatrix();
  const Mat3 C_I = Vec3(sa * sa, sa * sa, sy * sy).asDiagonal();
  P_.block<3, 3>(kTheta, kTheta) = R.transpose() * C_I * R;
  P_.block<3, 3>(kBg, kBg).diagonal().setConstant(p_.init_sigma_gyro_bias * p_.init_sigma_gyro_bias);
  P_.block<3, 3>(kP, kP).diagonal().setConstant(p_.init_sigma_position * p_.init_sigma_position);
  P_.block<3, 3>(kV, kV).diagonal().setConstant(p_.init_sigma_velocity * p_.init_sigma_velocity);
  P_.block<3, 3>(kBa, kBa).diagonal().setConstant(p_.init_sigma_accel_bias * p_.init_sigma_accel_bias);
  symmetrize(P_);  // predict and the updates rely on an exactly symmetric P
  initialized_ = true;
  anchored_ = false;
  healthy_ = true;
  since_gnss_ = 0.0;
  dead_reckoning_ = 0.0;
  consecutive_rejects_ = 0;
}

void Localization::initialize_from(const Vec3& f_V_mean, double yaw_I, const Vec3& p_IA_I,
                                   bool yaw_known, const Vec3& v_IV_I) {
  // At rest f_V = R_IVᵀ (0, 0, g): roll = atan2(f_y, f_z), pitch = atan2(−f_x, √(f_y² + f_z²)).
  const double roll = std::atan2(f_V_mean.y(), f_V_mean.z());
  const double pitch = std::atan2(-f_V_mean.x(), std::hypot(f_V_mean.y(), f_V_mean.z()));
  State x;
  x.q_IV = geometry::q_from_rpy(roll, pitch, yaw_I);
  x.p_IV_I = p_IA_I - x.q_IV * p_.r_VA_V;
  x.v_IV_I = v_IV_I;
  initialize(x, yaw_known);
  // p = p_A − R r_VA ⇒ δp = R [r_VA]× δθ: an attitude error moves the IMU position estimate.
  const Mat3 G = x.q_IV.toRotationMatrix() * skew(p_.r_VA_V);
  const Mat3 Ptt = P_.block<3, 3>(kTheta, kTheta);
  P_.block<3, 3>(kP, kP) += G * Ptt * G.transpose();
  P_.block<3, 3>(kP, kTheta) = G * Ptt;
  P_.block<3, 3>(kTheta, kP) = (G * Ptt).transpose();
  symmetrize(P_);
}

double Localization::adaptation(double a_ext, double k_adapt, double a0) {
  return a_ext > a0 ? 1.0 + k_adapt * (a_ext - a0) : 1.0;  // eq. 3
}

void Localization::update_adaptation(const Vec3& f_V) {
  // Eq. 4: running mean of |‖a_k‖ − ‖g‖| over the last L samples (a ring buffer).
  const double d = std::abs(f_V.norm() - p_.gravity);
  const int L = p_.adapt_window;
  if (adapt_count_ == L) {
    adapt_sum_ -= adapt_ring_[static_cast<std::size_t>(adapt_head_)];
  } else {
    ++adapt_count_;
  }
  adapt_ring_[static_cast<std::size_t>(adapt_head_)] = d;
  adapt_sum_ += d;
  adapt_head_ = (adapt_head_ + 1) % L;
  a_ext_ = std::max(0.0, adapt_sum_ / static_cast<double>(adapt_count_));
  adapt_ = adaptation(a_ext_, p_.k_adapt, p_.a0);
}

namespace {
// propagate() with the rotation increment dq = Exp((ω − b_g) dt) given.
Localization::State propagate_with(const Localization::State& x, const ImuInput& imu, double dt,
                                   double gravity, const Eigen::Quaterniond& dq) {
  Localization::State y = x;
  const Vec3 f = imu.f_V - x.b_a;
  const Vec3 a_I = x.q_IV * f + Vec3(0.0, 0.0, -gravity);
  y.q_IV = (x.q_IV * dq).normalized();
  y.p_IV_I = x.p_IV_I + x.v_IV_I * dt + 0.5 * a_I * dt * dt;
  y.v_IV_I = x.v_IV_I + a_I * dt;
  return y;
}
}  // namespace

Localization::State Localization::propagate(const State& x, const ImuInput& imu, double dt,
                                            double gravity) {
  return propagate_with(x, imu, dt, gravity, exp_q((imu.w_V - x.b_g) * dt));
}

namespace {

// The non-identity blocks of F = ∂δx'/∂δx (error-state order θ, b_g, p, v, b_a; every other
// diagonal block is I, every other off-diagonal block 0). The whole F is 15×15 but has 7 such
// 3×3 blocks: predict() propagates P through them instead of two dense 15×15 products.
struct Transition {
  Mat3 Phi;    // θθ: Exp(−(ω − b_g) dt)
  Mat3 Gamma;  // θ b_g: −J_r((ω − b_g) dt) dt
  Mat3 A_p;    // p θ: −½ R [f − b_a]× dt²
  Mat3 B_p;    // p b_a: −½ R dt²
  Mat3 A_v;    // v θ: −R [f − b_a]× dt
  Mat3 B_v;    // v b_a: −R dt
  double dt;   // p v: I dt
};

// dq = Exp((ω − b_g) dt), which propagate() applies too; Exp(−φ) is its conjugate exactly.
Transition transition_blocks(const Localization::State& x, const ImuInput& imu, double dt,
                             const Eigen::Quaterniond& dq) {
  const Vec3 w = imu.w_V - x.b_g;
  const Vec3 f = imu.f_V - x.b_a;
  const Mat3 R = x.q_IV.toRotationMatrix();
  const Mat3 RF = R * skew(f);
  Transition t;
  t.Phi = dq.conjugate().toRotationMatrix();
  t.Gamma = -right_jacobian(w * dt) * dt;
  t.A_p = -0.5 * RF * dt * dt;
  t.B_p = -0.5 * R * dt * dt;
  t.A_v = -RF * dt;
  t.B_v = -R * dt;
  t.dt = dt;
  return t;
}

// P ← F P Fᵀ through F's blocks (Transition), exactly symmetric afterwards. With the block rows
// θ, g, p, v, a of P (each 3 × 15):
//   A = F P:   A_θ = Φ P_θ + Γ P_g,  A_g = P_g,  A_p = P_p + dt P_v + A_p P_θ + B_p P_a,
//              A_v = P_v + A_v P_θ + B_v P_a,  A_a = P_a
//   P' = A Fᵀ: the same on A's block columns, of which only the rows on and above the diagonal
//              block are formed (P' is symmetric); the rest is mirrored.
// About 1 100 multiply-adds instead of 6 750 for the two dense 15×15 products.
void propagate_covariance(const Transition& t, Localization::Covariance& P) {
  using Cov = Localization::Covariance;
  constexpr int kT = Localization::kTheta, kG = Localization::kBg, kP = Localization::kP,
                kV = Localization::kV, kA = Localization::kBa;
  Cov A;
  A.middleRows<3>(kT).noalias() = t.Phi.lazyProduct(P.middleRows<3>(kT));
  A.middleRows<3>(kT).noalias() += t.Gamma.lazyProduct(P.middleRows<3>(kG));
  A.middleRows<3>(kG) = P.middleRows<3>(kG);
  A.middleRows<3>(kP) = P.middleRows<3>(kP) + t.dt * P.middleRows<3>(kV);
  A.middleRows<3>(kP).noalias() += t.A_p.lazyProduct(P.middleRows<3>(kT));
  A.middleRows<3>(kP).noalias() += t.B_p.lazyProduct(P.middleRows<3>(kA));
  A.middleRows<3>(kV) = P.middleRows<3>(kV);
  A.middleRows<3>(kV).noalias() += t.A_v.lazyProduct(P.middleRows<3>(kT));
  A.middleRows<3>(kV).noalias() += t.B_v.lazyProduct(P.middleRows<3>(kA));
  A.middleRows<3>(kA) = P.middleRows<3>(kA);
  // Block columns of P' = A Fᵀ, rows 0 .. end of the column's own block.
  P.block<3, 3>(kT, kT).noalias() = A.block<3, 3>(kT, kT).lazyProduct(t.Phi.transpose());
  P.block<3, 3>(kT, kT).noalias() += A.block<3, 3>(kT, kG).lazyProduct(t.Gamma.transpose());
  P.block<6, 3>(kT, kG) = A.block<6, 3>(kT, kG);
  P.block<9, 3>(kT, kP) = A.block<9, 3>(kT, kP) + t.dt * A.block<9, 3>(kT, kV);
  P.block<9, 3>(kT, kP).noalias() += A.block<9, 3>(kT, kT).lazyProduct(t.A_p.transpose());
  P.block<9, 3>(kT, kP).noalias() += A.block<9, 3>(kT, kA).lazyProduct(t.B_p.transpose());
  P.block<12, 3>(kT, kV) = A.block<12, 3>(kT, kV);
  P.block<12, 3>(kT, kV).noalias() += A.block<12, 3>(kT, kT).lazyProduct(t.A_v.transpose());
  P.block<12, 3>(kT, kV).noalias() += A.block<12, 3>(kT, kA).lazyProduct(t.B_v.transpose());
  P.block<15, 3>(kT, kA) = A.block<15, 3>(kT, kA);
  // Mirror: each diagonal block from its upper triangle, the blocks below from those above.
  for (int j = 0; j < Localization::kN; ++j) {
    for (int i = j + 1; i < Localization::kN && i < (j / 3 + 1) * 3; ++i) P(i, j) = P(j, i);
  }
  for (int b = 0; b < 4; ++b) {
    const int r = 3 * (b + 1);
    P.block(r, 3 * b, Localization::kN - r, 3) = P.block(3 * b, r, 3, Localization::kN - r).transpose();
  }
}

}  // namespace

Localization::Covariance Localization::transition(const State& x, const ImuInput& imu, double dt) {
  const Transition t = transition_blocks(x, imu, dt, exp_q((imu.w_V - x.b_g) * dt));
  Covariance F = Covariance::Identity();
  F.block<3, 3>(kTheta, kTheta) = t.Phi;
  F.block<3, 3>(kTheta, kBg) = t.Gamma;
  F.block<3, 3>(kP, kTheta) = t.A_p;
  F.block<3, 3>(kP, kV) = Mat3::Identity() * dt;
  F.block<3, 3>(kP, kBa) = t.B_p;
  F.block<3, 3>(kV, kTheta) = t.A_v;
  F.block<3, 3>(kV, kBa) = t.B_v;
  return F;
}

Localization::State Localization::boxplus(const State& x, const ErrorVector& dx) {
  State y = x;
  y.q_IV = (x.q_IV * exp_q(dx.segment<3>(kTheta))).normalized();
  y.b_g += dx.segment<3>(kBg);
  y.p_IV_I += dx.segment<3>(kP);
  y.v_IV_I += dx.segment<3>(kV);
  y.b_a += dx.segment<3>(kBa);
  return y;
}

Localization::ErrorVector Localization::boxminus(const State& a, const State& b) {
  ErrorVector d;
  d.segment<3>(kTheta) = log_q(b.q_IV.conjugate() * a.q_IV);
  d.segment<3>(kBg) = a.b_g - b.b_g;
  d.segment<3>(kP) = a.p_IV_I - b.p_IV_I;
  d.segment<3>(kV) = a.v_IV_I - b.v_IV_I;
  d.segment<3>(kBa) = a.b_a - b.b_a;
  return d;
}

void Localization::predict(const ImuInput& imu, double dt) {
  update_adaptation(imu.f_V);
  w_meas_ = imu.w_V;
  w_V_ = imu.w_V - x_.b_g;
  f_V_ = imu.f_V - x_.b_a;
  if (!initialized_ || !(dt > 0.0)) return;
  const Eigen::Quaterniond dq = exp_q((imu.w_V - x_.b_g) * dt);
  const Transition t = transition_blocks(x_, imu, dt, dq);
  const Vec3 antenna_before = x_.p_IV_I + x_.q_IV * p_.r_VA_V;
  const double heading_before = p_.gnss_latency > 0.0 ? heading_model(x_, p_.baseline_V, nullptr) : 0.0;
  x_ = propagate_with(x_, imu, dt, p_.gravity, dq);
  if (p_.gnss_latency > 0.0) {
    record_motion(x_.p_IV_I + x_.q_IV * p_.r_VA_V - antenna_before,
                  wrap_pi(heading_model(x_, p_.baseline_V, nullptr) - heading_before), dt);
  }
  // Discrete process noise from the densities; accelerometer entries scaled by eq. 2–3.
  const double qg = p_.gyro_noise * p_.gyro_noise * dt;
  const double qa = p_.accel_noise * p_.accel_noise * adapt_;
  const double qbg = p_.gyro_bias_walk * p_.gyro_bias_walk * dt;
  const double qba = p_.accel_bias_walk * p_.accel_bias_walk * dt;
  propagate_covariance(t, P_);
  for (int i = 0; i < 3; ++i) {
    P_(kTheta + i, kTheta + i) += qg;
    P_(kBg + i, kBg + i) += qbg;
    P_(kV + i, kV + i) += qa * dt;
    P_(kP + i, kP + i) += qa * dt * dt * dt / 3.0;
    P_(kP + i, kV + i) += qa * dt * dt / 2.0;
    P_(kV + i, kP + i) += qa * dt * dt / 2.0;
    P_(kBa + i, kBa + i) += qba;
  }
  ++counters_.predictions;
  since_gnss_ += dt;
  since_gated_ += dt;
  if (since_gnss_ > p_.gnss_timeout) {
    dead_reckoning_ += dt;
  } else {
    dead_reckoning_ = 0.0;
  }
  if (!x_.p_IV_I.allFinite() || !x_.v_IV_I.allFinite() || !finite(P_)) healthy_ = false;
}

void Localization::inject(const ErrorVector& dx) { x_ = boxplus(x_, dx); }

namespace {
// A Hᵀ for an H (M × 15) that is zero outside the column blocks in kHBlocks (see apply): only
// those blocks' products are formed.
template <unsigned kHBlocks, int M, class Lhs>
Eigen::Matrix<double, Localization::kN, M> times_Ht(const Lhs& A,
                                                    const Eigen::Matrix<double, M, Localization::kN>& H) {
  Eigen::Matrix<double, Localization::kN, M> r = Eigen::Matrix<double, Localization::kN, M>::Zero();
  for (int b = 0; b < Localization::kN / 3; ++b) {
    if ((kHBlocks & (1u << b)) != 0u)
      r.noalias() += A.template middleCols<3>(3 * b).lazyProduct(H.template middleCols<3>(3 * b).transpose());
  }
  return r;
}
constexpr unsigned block_bit(int offset) { return 1u << (offset / 3); }
}  // namespace

template <int M, unsigned kHBlocks>
bool Localization::apply(const Eigen::Matrix<double, M, 1>& y, const Eigen::Matrix<double, M, kN>& H,
                         const Eigen::Matrix<double, M, M>& R, double gate) {
  using MatM = Eigen::Matrix<double, M, M>;
  // U = P Hᵀ and S = H U + R (M ≤ 3). P is symmetric (predict and every update keep it so),
  // so H P = Uᵀ.
  const Eigen::Matrix<double, kN, M> U = times_Ht<kHBlocks>(P_, H);
  MatM S = H.lazyProduct(U) + R;
  S = (0.5 * (S + S.transpose())).eval();
  const Eigen::LLT<MatM> llt(S);
  if (llt.info() != Eigen::Success) return false;  // not positive definite: no update
  const double d2 = y.dot(llt.solve(y));
  if (!(d2 <= gate)) return false;
  // K = U S⁻¹, from Kᵀ = S⁻¹ Uᵀ.
  const Eigen::Matrix<double, kN, M> K = llt.solve(U.transpose()).transpose();
  const ErrorVector dx = K * y;
  // Joseph form P' = (I − K H) P (I − K H)ᵀ + K R Kᵀ (keeps P positive semi-definite), formed
  // without the dense 15×15 products: T = (I − K H) P = P − K Uᵀ, then
  // P' = T − T Hᵀ Kᵀ + K R Kᵀ = T − (T Hᵀ − K R) Kᵀ.
  Covariance T = P_;
  T.noalias() -= K.lazyProduct(U.transpose());
  const Eigen::Matrix<double, kN, M> W = times_Ht<kHBlocks>(T, H) - K * R;
  P_ = T;
  P_.noalias() -= W.lazyProduct(K.transpose());
  symmetrize(P_);
  inject(dx);
  return true;
}

Eigen::Vector3d Localization::gnss_model(const State& x, const Vec3& r_VA_V,
                                         Eigen::Matrix<double, 3, kN>* H) {
  const Mat3 R = x.q_IV.toRotationMatrix();
  if (H != nullptr) {
    H->setZero();
    H->block<3, 3>(0, kTheta) = -R * skew(r_VA_V);
    H->block<3, 3>(0, kP) = Mat3::Identity();
  }
  return x.p_IV_I + R * r_VA_V;
}

double Localization::heading_model(const State& x, const Vec3& baseline_V,
                                   Eigen::Matrix<double, 1, kN>* H) {
  const Mat3 R = x.q_IV.toRotationMatrix();
  const Vec3 u = R * baseline_V;
  if (H != nullptr) {
    H->setZero();
    const double n2 = u.x() * u.x() + u.y() * u.y();
    const Eigen::RowVector3d dh_du(-u.y() / n2, u.x() / n2, 0.0);
    H->block<1, 3>(0, kTheta) = dh_du * (-R * skew(baseline_V));
  }
  return std::atan2(u.y(), u.x());
}

Eigen::Vector2d Localization::nhc_model(const State& x, const Vec3& w_meas_V, const Vec3& r_VN_V,
                                        Eigen::Matrix<double, 2, kN>* H) {
  const Mat3 R = x.q_IV.toRotationMatrix();
  const Vec3 v_V = R.transpose() * x.v_IV_I;
  const Vec3 w = w_meas_V - x.b_g;
  const Vec3 v_N = v_V + w.cross(r_VN_V);
  if (H != nullptr) {
    Eigen::Matrix<double, 3, kN> J = Eigen::Matrix<double, 3, kN>::Zero();
    J.block<3, 3>(0, kTheta) = skew(v_V);
    J.block<3, 3>(0, kBg) = skew(r_VN_V);
    J.block<3, 3>(0, kV) = R.transpose();
    *H = J.block<2, kN>(1, 0);
  }
  return v_N.tail<2>();
}

double Localization::track_speed_model(const State& x, const Vec3& w_meas_V, const Vec3& r_VN_V,
                                       Eigen::Matrix<double, 1, kN>* H) {
  const Mat3 R = x.q_IV.toRotationMatrix();
  const Vec3 v_V = R.transpose() * x.v_IV_I;
  const Vec3 w = w_meas_V - x.b_g;
  if (H != nullptr) {
    Eigen::Matrix<double, 3, kN> J = Eigen::Matrix<double, 3, kN>::Zero();
    J.block<3, 3>(0, kTheta) = skew(v_V);
    J.block<3, 3>(0, kBg) = skew(r_VN_V);
    J.block<3, 3>(0, kV) = R.transpose();
    *H = J.row(0);
  }
  return (v_V + w.cross(r_VN_V)).x();
}

UpdateResult Localization::update_track_speed(double v, double sigma) {
  if (!initialized_ || !std::isfinite(v) || !(sigma > 0.0) || yaw_sigma() > p_.nhc_max_yaw_sigma)
    return UpdateResult::kSkipped;
  Eigen::Matrix<double, 1, kN> H;
  const double h = track_speed_model(x_, w_meas_, p_.r_VN_V, &H);
  const Eigen::Matrix<double, 1, 1> y(v - h);
  const Eigen::Matrix<double, 1, 1> R(sigma * sigma);
  if (!apply<1, block_bit(kTheta) | block_bit(kBg) | block_bit(kV)>(y, H, R, p_.gate_track_speed)) {
    ++counters_.track_speed_gated;
    return UpdateResult::kGated;
  }
  ++counters_.track_speed_accepted;
  return UpdateResult::kAccepted;
}

void Localization::record_motion(const Eigen::Vector3d& d, double d_heading, double dt) {
  motion_sum_.head<3>() += d;
  motion_sum_[3] += d_heading;
  filter_t_ += dt;
  motion_sum_ring_[static_cast<std::size_t>(motion_head_)] = motion_sum_;
  motion_t_ring_[static_cast<std::size_t>(motion_head_)] = filter_t_;
  motion_head_ = (motion_head_ + 1) % kMotionHistory;
  motion_count_ = std::min(motion_count_ + 1, kMotionHistory);
}

Eigen::Vector4d Localization::motion_since(double age) const {
  if (motion_count_ == 0 || !(age > 0.0)) return Eigen::Vector4d::Zero();
  const double target = filter_t_ - age;
  // Walk back to the first entry at or before `target`; the newest (back = 0) is at filter_t_,
  // after target for any age > 0.
  auto at = [this](int back) {
    return static_cast<std::size_t>((motion_head_ - 1 - back + 2 * kMotionHistory) % kMotionHistory);
  };
  for (int back = 1; back < motion_count_; ++back) {
    const std::size_t i = at(back);
    if (motion_t_ring_[i] > target) continue;
    const std::size_t j = at(back - 1);  // the entry after i, newer than target
    const double span = motion_t_ring_[j] - motion_t_ring_[i];
    const double w = span > 0.0 ? (target - motion_t_ring_[i]) / span : 1.0;
    const Eigen::Vector4d then = motion_sum_ring_[i] + w * (motion_sum_ring_[j] - motion_sum_ring_[i]);
    return motion_sum_ - then;
  }
  // Older than the history (or than the filter): the oldest entry kept.
  return motion_sum_ - motion_sum_ring_[at(motion_count_ - 1)];
}

Eigen::Vector3d Localization::antenna_motion_since(double age) const { return motion_since(age).head<3>(); }

double Localization::heading_change_since(double age) const { return motion_since(age)[3]; }

UpdateResult Localization::update_gnss(const GnssFix& fix) {
  last_quality_ = fix.quality;
  double floor = 0.0;
  switch (fix.quality) {
    case FixQuality::kRtkFixed: floor = p_.sigma_floor_rtk_fixed; break;
    case FixQuality::kRtkFloat: floor = p_.use_float ? p_.sigma_floor_rtk_float : 0.0; break;
    case FixQuality::kDgps: floor = p_.use_single ? p_.sigma_floor_dgps : 0.0; break;
    case FixQuality::kSingle: floor = p_.use_single ? p_.sigma_floor_single : 0.0; break;
    case FixQuality::kNone: floor = 0.0; break;
  }
  if (!initialized_ || floor <= 0.0 || !fix.p_IA_I.allFinite() || !fix.sigma_enu.allFinite()) {
    ++counters_.gnss_skipped;
    return UpdateResult::kSkipped;
  }
  Eigen::Matrix<double, 3, kN> H;
  const Vec3 h = gnss_model(x_, p_.r_VA_V, &H);
  // The fix is the antenna `gnss_latency` ago: h then was h now minus the motion since. H is
  // taken now (the error state hardly changes within the latency).
  Vec3 y = fix.p_IA_I - h;
  if (p_.gnss_latency > 0.0) y += antenna_motion_since(p_.gnss_latency);
  Eigen::Matrix3d R = Eigen::Matrix3d::Zero();
  for (int i = 0; i < 3; ++i) {
    const double s = std::max(floor, fix.sigma_enu[i]);
    R(i, i) = s * s;
  }
  constexpr unsigned kGnssBlocks = block_bit(kTheta) | block_bit(kP);  // gnss_model's H
  if (apply<3, kGnssBlocks>(y, H, R, p_.gate_gnss)) {
    ++counters_.gnss_accepted;
    anchored_ = true;
    consecutive_rejects_ = 0;
    since_gnss_ = 0.0;
    return UpdateResult::kAccepted;
  }
  ++counters_.gnss_gated;
  since_gated_ = 0.0;
  if (++consecutive_rejects_ < p_.gate_max_rejects) return UpdateResult::kGated;
  // The receiver has disagreed for too long: the filter, not the receiver, is off. Re-anchor:
  // widen the position uncertainty to the innovation and accept.
  for (int i = 0; i < 3; ++i) P_(kP + i, kP + i) += y[i] * y[i] + R(i, i);
  apply<3, kGnssBlocks>(y, H, R, 1e300);
  ++counters_.gnss_reanchored;
  consecutive_rejects_ = 0;
  since_gnss_ = 0.0;
  return UpdateResult::kReanchored;
}

UpdateResult Localization::update_heading(const HeadingFix& fix) {
  if (!initialized_ || !std::isfinite(fix.yaw_I)) return UpdateResult::kSkipped;
  Eigen::Matrix<double, 1, kN> H;
  const double h = heading_model(x_, p_.baseline_V, &H);
  Eigen::Matrix<double, 1, 1> y;
  // The heading is the baseline's `gnss_latency` ago, as the GNSS position (update_gnss).
  y(0) = wrap_pi(fix.yaw_I - h + (p_.gnss_latency > 0.0 ? heading_change_since(p_.gnss_latency) : 0.0));
  const double s = fix.sigma > 0.0 ? fix.sigma : p_.heading_sigma;
  Eigen::Matrix<double, 1, 1> R;
  R(0) = s * s;
  if (apply<1, block_bit(kTheta)>(y, H, R, p_.gate_heading)) {  // heading_model's H
    ++counters_.heading_accepted;
    return UpdateResult::kAccepted;
  }
  ++counters_.heading_gated;
  return UpdateResult::kGated;
}

double Localization::yaw_sigma() const {
  // (R P_θθ Rᵀ)(2, 2) from R's last row only.
  const Eigen::RowVector3d r = x_.q_IV.toRotationMatrix().row(2);
  return std::sqrt(std::max(0.0, r.dot(P_.block<3, 3>(kTheta, kTheta) * r.transpose())));
}

UpdateResult Localization::update_nonholonomic() {
  if (!initialized_ || yaw_sigma() > p_.nhc_max_yaw_sigma) return UpdateResult::kSkipped;
  Eigen::Matrix<double, 2, kN> H;
  const Eigen::Vector2d h = nhc_model(x_, w_meas_, p_.r_VN_V, &H);
  const Eigen::Vector2d y = -h;
  Eigen::Matrix2d R = Eigen::Matrix2d::Zero();
  R(0, 0) = p_.nhc_sigma_lateral * p_.nhc_sigma_lateral;
  R(1, 1) = p_.nhc_sigma_vertical * p_.nhc_sigma_vertical;
  // A constraint, never gated; nhc_model's H has the θ, b_g and v blocks.
  apply<2, block_bit(kTheta) | block_bit(kBg) | block_bit(kV)>(y, H, R, 1e300);
  ++counters_.nhc_updates;
  return UpdateResult::kAccepted;
}

Eigen::Matrix<double, 6, 6> Localization::pose_covariance_I() const {
  const Mat3 R = x_.q_IV.toRotationMatrix();
  Eigen::Matrix<double, 6, 6> C;
  C.block<3, 3>(0, 0) = P_.block<3, 3>(kP, kP);
  C.block<3, 3>(0, 3) = P_.block<3, 3>(kP, kTheta) * R.transpose();
  C.block<3, 3>(3, 0) = R * P_.block<3, 3>(kTheta, kP);
  C.block<3, 3>(3, 3) = R * P_.block<3, 3>(kTheta, kTheta) * R.transpose();
  return C;
}

double Localization::height_variance(const Vec3& r_VP_V) const {
  // z = p_z + (R Exp(δθ) r)_z ⇒ δz = δp_z − (R [r]× δθ)_z.
  const Eigen::RowVector3d j_theta = -x_.q_IV.toRotationMatrix().row(2) * skew(r_VP_V);
  const double v = P_(kP + 2, kP + 2) + j_theta.dot(P_.block<3, 3>(kTheta, kTheta) * j_theta.transpose()) +
                   2.0 * j_theta.dot(P_.block<3, 1>(kTheta, kP + 2));
  return std::max(0.0, v);
}

double Localization::forward_speed_variance() const {
  const Vec3 x_V = x_.q_IV * Vec3::UnitX();
  return std::max(0.0, x_V.dot(P_.block<3, 3>(kV, kV) * x_V));
}

LocStatus Localization::status() const {
  if (!initialized_) return LocStatus::kUninitialized;
  if (!healthy_ || dead_reckoning_ > p_.dead_reckoning_limit) return LocStatus::kFailed;
  if (since_gnss_ > p_.gnss_timeout) return LocStatus::kDeadReckoning;
  const double var_h = std::max(P_(kP, kP), P_(kP + 1, kP + 1));
  if (anchored_ && var_h < p_.ok_sigma_position * p_.ok_sigma_position && yaw_sigma() < p_.ok_sigma_yaw) {
    return LocStatus::kOk;
  }
  return LocStatus::kConverging;
}

Eigen::Vector3d Localization::a_IV_V() const {
  const Mat3 R = x_.q_IV.toRotationMatrix();
  return f_V_ + R.transpose() * Vec3(0.0, 0.0, -p_.gravity);
}

}  // namespace dozer::control
