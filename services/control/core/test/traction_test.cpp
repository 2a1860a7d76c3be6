#include "dozer/control/traction.hpp"

#include <gtest/gtest.h>

#include <limits>

namespace dozer::control {
namespace {

TEST(Eq12, ForceFromPressureHandNumbers) {
  const DriveParams p;  // i_G 40, ε_m 1, V_g,m 110 cm³, η 0.92, r_w 0.33 m (d_t 0.66 m)
  // i_G ε_m V_g,m η / (d_t π) = 40 · 110e-6 · 0.92 / (0.66 π) = 1.95230e-3 m²;
  // at Δp_m = 20 MPa: 39 046 N per motor.
  EXPECT_NEAR(eq12_force(20e6, p), 39046.0, 0.5);
  EXPECT_NEAR(eq12_force(-5e6, p), -9761.5, 0.5);
}

TEST(Eq12, LoadCoefficientSumsBothMotors) {
  TractionEstimator est;
  TractionInput in;
  in.dp_left = in.dp_right = 20e6;
  const TractionOutput& o = est.step(in, 0.005);
  // F_L = 2 · 39 046 = 78 092 N; W_v = 13 500 · 9.81 = 132 435 N → c_L = 0.58966.
  EXPECT_NEAR(o.force, 78092.0, 1.0);
  EXPECT_NEAR(o.c_L, 0.58966, 1e-5);
  EXPECT_NEAR(o.c_L_filtered, o.c_L, 1e-12) << "the first sample seeds the filter";
}

TEST(Eq14, KappaHandNumbers) {
  EXPECT_DOUBLE_EQ(eq14_kappa(0.05, 0.02), 0.4);   // 0.02 / max(0.02, 0.05)
  EXPECT_DOUBLE_EQ(eq14_kappa(-0.04, 0.02), 0.5);  // |u| is used
  EXPECT_DOUBLE_EQ(eq14_kappa(0.01, 0.02), 1.0);   // below the threshold: no reduction
}

TEST(Eq13, AdaptiveWeightAndEwmaStep) {
  LoadFilterParams f;  // α0 0.02; thresholds 0.02 rad/s, 0.2 rad/s², 0.5 rad/s, 0.3 m/s²
  TractionEstimator est({}, f, {});
  TractionInput in;
  const double c = 0.5;
  in.dp_left = in.dp_right = c * DriveParams{}.weight() / (2.0 * eq12_force(1.0, {}));
  est.step(in, 0.005);  // seeds ĉ_L = 0.5
  // Constant pitch rate 0.04 (κ = 0.5; its derivative is 0 → κ_φ̈ = 1), track speed difference
  // 1.0 rad/s (κ = 0.5), â_ext 0.15 (κ = 1): α = 0.5 · 1 · 0.5 · 1 · 0.02 = 0.005.
  in.w_V = Eigen::Vector3d(0.0, 0.04, 0.0);
  in.omega_left = 3.0;
  in.omega_right = 2.0;
  in.a_ext = 0.15;
  est.step(in, 0.005);  // pitch rate steps 0 → 0.04: φ̈ is large this cycle
  est.reset(0.5);
  for (int i = 0; i < 400; ++i) est.step(in, 0.005);  // φ̈ decays (τ 0.05 s)
  est.reset(0.5);
  in.dp_left = in.dp_right = 0.6 * DriveParams{}.weight() / (2.0 * eq12_force(1.0, {}));
  const TractionOutput& o = est.step(in, 0.005);
  EXPECT_NEAR(o.alpha, 0.005, 1e-9);
  // y = (1 − 0.005) · 0.5 + 0.005 · 0.6 = 0.5005.
  EXPECT_NEAR(o.c_L_filtered, 0.5005, 1e-9);
}

TEST(Eq15, SlipHandNumbers) {
  // r_w |ω| = 0.33 · 2 = 0.66 m/s.
  EXPECT_NEAR(eq15_slip(0.594, 2.0, 0.33), 0.1, 1e-12);        // 1 − 0.594 / 0.66
  EXPECT_NEAR(eq15_slip(0.7, 2.0, 0.33), -0.0571429, 1e-6);    // −1 + 0.66 / 0.7 (skid)
  EXPECT_DOUBLE_EQ(eq15_slip(0.0, 2.0, 0.33), 1.0);            // full slip
  EXPECT_DOUBLE_EQ(eq15_slip(0.0, 0.0, 0.33), 0.0);
  EXPECT_NEAR(eq15_slip(-0.594, -2.0, 0.33), 0.1, 1e-12);      // reversing
}

TEST(Eq15, PerTrackSpeedsFromYawRateAndLowPass) {
  SlipParams sp;
  sp.tau = 0.2;
  TractionEstimator est({}, {}, sp);
  TractionInput in;
  // Body 0.6 m/s forward, yaw rate 0.1 rad/s: left track (y = +0.95) 0.6 − 0.1·0.95 = 0.505,
  // right 0.695 m/s. Both sprockets at 0.66 m/s: s_L = 1 − 0.505/0.66 = 0.23485,
  // s_R = −1 + 0.66/0.695 = −0.05036.
  in.v_V = Eigen::Vector3d(0.6, 0.0, 0.0);
  in.w_V = Eigen::Vector3d(0.0, 0.0, 0.1);
  in.omega_left = in.omega_right = 2.0;
  const TractionOutput& first = est.step(in, 0.005);
  EXPECT_NEAR(first.slip_left, 0.234848, 1e-6);
  EXPECT_NEAR(first.slip_right, -0.050360, 1e-6);
  EXPECT_NEAR(first.v_track, 0.66, 1e-12);
  // A step to zero ground speed (full slip) is low-passed: after τ, 1 − e^−1 of the way.
  in.v_V.setZero();
  in.w_V.setZero();
  for (int i = 0; i < 40; ++i) est.step(in, 0.005);  // 0.2 s
  const double expected = 1.0 + (0.234848 - 1.0) * std::exp(-1.0);
  EXPECT_NEAR(est.output().slip_left, expected, 1e-4);
  EXPECT_GT(est.output().slip_rate_left, 0.0);
}

// A ground speed whose 1σ is above max_speed_sigma (dead reckoning) measures no slip: the
// low-passed slips decay to 0 from where they were, and it is reported; observed again, eq. 15
// is evaluated again.
TEST(Eq15, AnUnobservedGroundSpeedMeasuresNoSlip) {
  SlipParams sp;
  sp.tau = 0.2;
  sp.max_speed_sigma = 0.05;
  TractionEstimator est({}, {}, sp);
  TractionInput in;
  in.omega_left = in.omega_right = 2.0;  // 0.66 m/s at the sprockets
  in.v_V = Eigen::Vector3d(0.594, 0.0, 0.0);  // slip 0.1
  in.speed_sigma = 0.02;
  est.step(in, 0.005);
  EXPECT_TRUE(est.output().slip_observed);
  EXPECT_NEAR(est.output().slip_left, 0.1, 1e-9);
  // The dead-reckoned speed drifts to a third of the true one: it would read slip 0.7.
  in.v_V.x() = 0.2;
  in.speed_sigma = 0.06;
  for (int i = 0; i < 40; ++i) est.step(in, 0.005);  // 0.2 s = τ
  EXPECT_FALSE(est.output().slip_observed);
  EXPECT_NEAR(est.output().slip_left, 0.1 * std::exp(-1.0), 1e-4) << "decays to 0, not to 0.7";
  EXPECT_LT(est.output().slip_rate_left, 0.0);
  in.speed_sigma = std::numeric_limits<double>::quiet_NaN();  // no figure at all: not observed
  est.step(in, 0.005);
  EXPECT_FALSE(est.output().slip_observed);
  in.speed_sigma = 0.04;
  est.step(in, 0.005);
  EXPECT_TRUE(est.output().slip_observed);
  EXPECT_GT(est.output().slip_left, 0.1 * std::exp(-1.0)) << "eq. 15 again: towards 0.7";
}

}  // namespace
}  // namespace dozer::control
