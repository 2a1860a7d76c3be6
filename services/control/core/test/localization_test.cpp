#include "dozer/control/localization.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <iostream>
#include <numbers>
#include <random>

#include "dozer/geometry/rotation.hpp"
#include "synthetic.hpp"

namespace dozer::control {
namespace {

using State = Localization::State;
using Err = Localization::ErrorVector;
constexpr int kN = Localization::kN;

State random_state(unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  State x;
  x.q_IV = Eigen::Quaterniond(Eigen::Vector4d(n(rng), n(rng), n(rng), n(rng)).normalized());
  x.b_g = Eigen::Vector3d(n(rng), n(rng), n(rng)) * 0.01;
  x.p_IV_I = Eigen::Vector3d(n(rng), n(rng), n(rng)) * 10.0;
  x.v_IV_I = Eigen::Vector3d(n(rng), n(rng), n(rng));
  x.b_a = Eigen::Vector3d(n(rng), n(rng), n(rng)) * 0.1;
  return x;
}

TEST(Localization, BeforeAnyGnssUpdateTheTimeSinceOneIsOlderThanAnyTimeout) {
  const Localization loc(LocalizationParams{});
  EXPECT_GT(loc.time_since_gnss(), LocalizationParams{}.gnss_timeout);
  EXPECT_TRUE(std::isinf(loc.time_since_gnss()));  // not a large number a long run could reach
  EXPECT_EQ(loc.status(), LocStatus::kUninitialized);
}

TEST(LocalizationJacobian, TransitionMatchesFiniteDifferences) {
  const State x = random_state(1);
  ImuInput imu;
  imu.w_V = Eigen::Vector3d(0.3, -0.5, 0.8);
  imu.f_V = Eigen::Vector3d(1.0, -0.5, 9.7);
  const double dt = 0.005;
  const auto F = Localization::transition(x, imu, dt);
  const State y0 = Localization::propagate(x, imu, dt, 9.81);
  constexpr double h = 1e-6;
  for (int j = 0; j < kN; ++j) {
    Err d = Err::Zero();
    d[j] = h;
    const Err plus = Localization::boxminus(Localization::propagate(Localization::boxplus(x, d), imu, dt, 9.81), y0);
    d[j] = -h;
    const Err minus = Localization::boxminus(Localization::propagate(Localization::boxplus(x, d), imu, dt, 9.81), y0);
    const Err col = (plus - minus) / (2 * h);
    for (int i = 0; i < kN; ++i) {
      EXPECT_NEAR(F(i, j), col[i], 1e-6) << "F(" << i << "," << j << ")";
    }
  }
}

template <int M, class Model>
void check_measurement_jacobian(const State& x, Model model) {
  Eigen::Matrix<double, M, kN> H;
  model(x, &H);
  constexpr double h = 1e-6;
  for (int j = 0; j < kN; ++j) {
    Err d = Err::Zero();
    d[j] = h;
    const Eigen::Matrix<double, M, 1> plus = model(Localization::boxplus(x, d), nullptr);
    d[j] = -h;
    const Eigen::Matrix<double, M, 1> minus = model(Localization::boxplus(x, d), nullptr);
    const Eigen::Matrix<double, M, 1> col = (plus - minus) / (2 * h);
    for (int i = 0; i < M; ++i) EXPECT_NEAR(H(i, j), col[i], 1e-6) << "H(" << i << "," << j << ")";
  }
}

TEST(LocalizationJacobian, MeasurementModelsMatchFiniteDifferences) {
  for (unsigned seed : {2u, 3u, 4u}) {
    const State x = random_state(seed);
    const Eigen::Vector3d r_VA(-1.0, 0.5, 2.2), b(1.0, 0.0, 0.0), w(0.1, -0.2, 0.3), r_VN(-0.3, 0.0, -1.8);
    check_measurement_jacobian<3>(x, [&](const State& s, Eigen::Matrix<double, 3, kN>* H) {
      return Localization::gnss_model(s, r_VA, H);
    });
    check_measurement_jacobian<1>(x, [&](const State& s, Eigen::Matrix<double, 1, kN>* H) {
      return Eigen::Matrix<double, 1, 1>(Localization::heading_model(s, b, H));
    });
    check_measurement_jacobian<2>(x, [&](const State& s, Eigen::Matrix<double, 2, kN>* H) {
      return Localization::nhc_model(s, w, r_VN, H);
    });
  }
}

// A filter a few seconds into a synthetic run: P dense and correlated, as in the loop.
Localization settled_filter(test::Synthetic& sim, const LocalizationParams& lp) {
  Localization loc(lp);
  loc.initialize(sim.truth(), true);
  for (int k = 1; k <= 600; ++k) {
    loc.predict(sim.step(0.005), 0.005);
    if (k % 10 == 0) loc.update_nonholonomic();
    if (k % 20 == 0) {
      loc.update_gnss(sim.gnss(lp.r_VA_V, 0.015));
      loc.update_heading(sim.heading(0.003));
    }
  }
  return loc;
}

double max_abs(const Localization::Covariance& A) { return A.cwiseAbs().maxCoeff(); }

// predict() propagates P through F's blocks; it must equal the textbook dense F P Fᵀ + Q (the
// discrete noise of the header's densities), to rounding, and stay exactly symmetric.
TEST(LocalizationCovariance, PredictIsDenseFPFtPlusQ) {
  const LocalizationParams lp;
  test::Synthetic sim({}, 7);
  Localization loc = settled_filter(sim, lp);
  for (int k = 0; k < 20; ++k) {
    const Localization::Covariance P0 = loc.covariance();
    const State x0 = loc.state();
    ImuInput imu = sim.step(0.005);
    imu.f_V += Eigen::Vector3d(0.8, -0.4, 0.6);  // external acceleration: eq. 3 adapts
    const double dt = 0.005;
    loc.predict(imu, dt);
    const auto F = Localization::transition(x0, imu, dt);
    Localization::Covariance Q = Localization::Covariance::Zero();
    const double qa = lp.accel_noise * lp.accel_noise * loc.accel_adaptation();
    for (int i = 0; i < 3; ++i) {
      Q(i, i) = lp.gyro_noise * lp.gyro_noise * dt;
      Q(3 + i, 3 + i) = lp.gyro_bias_walk * lp.gyro_bias_walk * dt;
      Q(6 + i, 6 + i) = qa * dt * dt * dt / 3.0;
      Q(6 + i, 9 + i) = Q(9 + i, 6 + i) = qa * dt * dt / 2.0;
      Q(9 + i, 9 + i) = qa * dt;
      Q(12 + i, 12 + i) = lp.accel_bias_walk * lp.accel_bias_walk * dt;
    }
    const Localization::Covariance expected = F * P0 * F.transpose() + Q;
    EXPECT_LE(max_abs(loc.covariance() - expected), 1e-14 * max_abs(expected)) << "predict " << k;
    EXPECT_TRUE(loc.covariance() == loc.covariance().transpose()) << "predict " << k;
  }
}

// The updates: S = H P Hᵀ + R, K = P Hᵀ S⁻¹, P' = (I − K H) P (I − K H)ᵀ + K R Kᵀ, x' = x ⊞ K y,
// formed densely here; Localization forms them without 15×15 products.
template <int M>
void expect_joseph(const Localization& loc, const State& x0, const Localization::Covariance& P0,
                   const Eigen::Matrix<double, M, kN>& H, const Eigen::Matrix<double, M, M>& R,
                   const Eigen::Matrix<double, M, 1>& y) {
  const Eigen::Matrix<double, M, M> S = H * P0 * H.transpose() + R;
  const Eigen::Matrix<double, kN, M> K = P0 * H.transpose() * S.inverse();
  const Localization::Covariance IKH = Localization::Covariance::Identity() - K * H;
  const Localization::Covariance P = IKH * P0 * IKH.transpose() + K * R * K.transpose();
  EXPECT_LE(max_abs(loc.covariance() - P), 1e-12 * max_abs(P));
  EXPECT_TRUE(loc.covariance() == loc.covariance().transpose());
  // The correction, read back through ⊟ on a state ~100 m from the origin: rounding ~1e-14.
  const Err dx = Localization::boxminus(loc.state(), x0);
  EXPECT_LE((dx - K * y).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_GT((K * y).cwiseAbs().maxCoeff(), 1e-9);  // there was a correction to compare
}

TEST(LocalizationCovariance, UpdatesAreTheJosephForm) {
  const LocalizationParams lp;
  test::Synthetic sim({}, 8);
  Localization loc = settled_filter(sim, lp);
  const ImuInput imu = sim.step(0.005);
  loc.predict(imu, 0.005);
  {  // GNSS (3 dof)
    const State x0 = loc.state();
    const Localization::Covariance P0 = loc.covariance();
    const GnssFix f = sim.gnss(lp.r_VA_V, 0.02);
    ASSERT_EQ(loc.update_gnss(f), UpdateResult::kAccepted);
    Eigen::Matrix<double, 3, kN> H;
    const Eigen::Vector3d y = f.p_IA_I - Localization::gnss_model(x0, lp.r_VA_V, &H);
    const Eigen::Matrix3d R = Eigen::Vector3d::Constant(0.02 * 0.02).asDiagonal();
    expect_joseph<3>(loc, x0, P0, H, R, y);
  }
  {  // heading (1 dof)
    const State x0 = loc.state();
    const Localization::Covariance P0 = loc.covariance();
    const HeadingFix f = sim.heading(0.004);
    ASSERT_EQ(loc.update_heading(f), UpdateResult::kAccepted);
    Eigen::Matrix<double, 1, kN> H;
    Eigen::Matrix<double, 1, 1> y, R;
    y(0) = std::remainder(f.yaw_I - Localization::heading_model(x0, lp.baseline_V, &H), 2.0 * std::numbers::pi);
    R(0) = 0.004 * 0.004;
    expect_joseph<1>(loc, x0, P0, H, R, y);
  }
  {  // nonholonomic (2 dof), at the last gyro sample
    const State x0 = loc.state();
    const Localization::Covariance P0 = loc.covariance();
    ASSERT_EQ(loc.update_nonholonomic(), UpdateResult::kAccepted);
    Eigen::Matrix<double, 2, kN> H;
    const Eigen::Vector2d y = -Localization::nhc_model(x0, imu.w_V, lp.r_VN_V, &H);
    const Eigen::Matrix2d R = Eigen::Vector2d(lp.nhc_sigma_lateral * lp.nhc_sigma_lateral,
                                              lp.nhc_sigma_vertical * lp.nhc_sigma_vertical).asDiagonal();
    expect_joseph<2>(loc, x0, P0, H, R, y);
  }
}

TEST(LocalizationAdaptation, Eq3And4HandNumbers) {
  LocalizationParams p;
  p.adapt_window = 4;
  p.k_adapt = 20.0;
  p.a0 = 0.05;
  Localization loc(p);
  // ‖f‖ = 9.81, 10.01, 9.61, 9.81 → |Δa| = 0, 0.2, 0.2, 0 → â_ext = 0.4 / 4 = 0.1 (eq. 4);
  // a_ij = 1 + 20 (0.1 − 0.05) = 2.0 (eq. 3).
  for (double norm : {9.81, 10.01, 9.61, 9.81}) loc.predict({Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, norm)}, 0.005);
  EXPECT_NEAR(loc.a_ext(), 0.1, 1e-12);
  EXPECT_NEAR(loc.accel_adaptation(), 2.0, 1e-12);
  // Window slides: 10.01, 9.61, 9.81, 10.81 → (0.2 + 0.2 + 0 + 1.0) / 4 = 0.35 → 1 + 20·0.30 = 7.
  loc.predict({Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 10.81)}, 0.005);
  EXPECT_NEAR(loc.a_ext(), 0.35, 1e-12);
  EXPECT_NEAR(loc.accel_adaptation(), 7.0, 1e-12);
  // Below the threshold: exactly 1.
  EXPECT_DOUBLE_EQ(Localization::adaptation(0.04, 20.0, 0.05), 1.0);
}

// A run of the filter on the synthetic trajectory: 200 Hz IMU, 10 Hz GNSS and heading, 20 Hz NHC.
struct Run {
  LocalizationParams lp;
  test::SyntheticParams sp;
  double gnss_sigma = 0.015;
  double heading_sigma = 0.003;
};

LocalizationParams nees_params() {
  LocalizationParams lp;
  lp.accel_noise = 0.01;
  lp.k_adapt = 0.0;  // the synthetic IMU has no external acceleration to adapt to
  return lp;
}

// Wilson–Hilferty approximation of the chi-square quantile.
double chi2_quantile(double k, double z) {
  const double a = 2.0 / (9.0 * k);
  return k * std::pow(1.0 - a + z * std::sqrt(a), 3.0);
}

TEST(LocalizationConsistency, NeesWithin95PercentBounds) {
  constexpr int kRuns = 20;
  constexpr double kDt = 0.005, kT = 60.0;
  constexpr int kSteps = static_cast<int>(kT / kDt);
  constexpr int kEvery = 200;  // evaluate once a second
  constexpr int kEpochs = kSteps / kEvery;
  std::array<double, kEpochs> nees{};
  for (int r = 0; r < kRuns; ++r) {
    const LocalizationParams lp = nees_params();
    test::Synthetic sim({}, 100u + static_cast<unsigned>(r));
    Localization loc(lp);
    // Start at the truth plus an error drawn from the initial covariance.
    loc.initialize(sim.truth(), true);
    const Eigen::LLT<Localization::Covariance> llt(loc.covariance());
    Err e0;
    for (int i = 0; i < kN; ++i) e0[i] = sim.normal();
    State start = Localization::boxplus(sim.truth(), llt.matrixL() * e0);
    start.b_g = sim.truth().b_g + (llt.matrixL() * e0).segment<3>(3);
    loc.initialize(start, true);
    for (int k = 1; k <= kSteps; ++k) {
      loc.predict(sim.step(kDt), kDt);
      if (k % 10 == 0) loc.update_nonholonomic();
      if (k % 20 == 0) {
        loc.update_gnss(sim.gnss(lp.r_VA_V, 0.015));
        loc.update_heading(sim.heading(0.003));
      }
      if (k % kEvery == 0) {
        const Err e = Localization::boxminus(sim.truth(), loc.state());
        Eigen::Matrix<double, 9, 1> e9;
        e9 << e.segment<3>(0), e.segment<3>(6), e.segment<3>(9);
        Eigen::Matrix<double, 9, 9> P9;
        const int idx[9] = {0, 1, 2, 6, 7, 8, 9, 10, 11};
        for (int i = 0; i < 9; ++i)
          for (int j = 0; j < 9; ++j) P9(i, j) = loc.covariance()(idx[i], idx[j]);
        nees[static_cast<std::size_t>(k / kEvery - 1)] += e9.dot(P9.ldlt().solve(e9)) / kRuns;
      }
    }
  }
  // Averaged over kRuns runs, 9-dof NEES: 95 % two-sided bounds of chi²(9 R) / R.
  const double lo = chi2_quantile(9.0 * kRuns, -1.96) / kRuns;
  const double hi = chi2_quantile(9.0 * kRuns, 1.96) / kRuns;
  int inside = 0;
  double mean = 0.0;
  for (double v : nees) {
    inside += (v >= lo && v <= hi) ? 1 : 0;
    mean += v / kEpochs;
  }
  const double fraction = static_cast<double>(inside) / kEpochs;
  EXPECT_GE(fraction, 0.85) << "ANEES " << mean << " bounds [" << lo << ", " << hi << "]";
  EXPECT_GT(mean, lo);
  EXPECT_LT(mean, hi);
}

double yaw_of(const State& x) { return geometry::yaw_of(x.q_IV); }

TEST(LocalizationConvergence, HeadingConvergesFrom30DegreesError) {
  const LocalizationParams lp;
  test::Synthetic sim({}, 7);
  Localization loc(lp);
  // Levelled from gravity, yaw from a wrong source (30° off), position from the antenna.
  const State& t = sim.truth();
  const Eigen::Vector3d f_V = t.q_IV.conjugate() * Eigen::Vector3d(0.0, 0.0, 9.81);
  loc.initialize_from(f_V, yaw_of(t) + 30.0 * std::numbers::pi / 180.0,
                      t.p_IV_I + t.q_IV * lp.r_VA_V, false, t.v_IV_I);
  constexpr double kDt = 0.005;
  for (int k = 1; k <= 6000; ++k) {  // 30 s
    loc.predict(sim.step(kDt), kDt);
    if (k % 10 == 0) loc.update_nonholonomic();
    if (k % 20 == 0) {
      loc.update_gnss(sim.gnss(lp.r_VA_V, 0.015));
      loc.update_heading(sim.heading(0.003));
    }
    if (k == 200) {
      EXPECT_LT(std::abs(std::remainder(yaw_of(loc.state()) - yaw_of(sim.truth()), 2 * std::numbers::pi)), 0.02)
          << "within 1 s of heading updates the yaw error is below ~1°";
    }
  }
  EXPECT_EQ(loc.counters().heading_gated, 0u) << "a 30° error is inside the initial yaw gate";
  EXPECT_LT(std::abs(std::remainder(yaw_of(loc.state()) - yaw_of(sim.truth()), 2 * std::numbers::pi)), 0.005);
  EXPECT_LT((loc.state().p_IV_I - sim.truth().p_IV_I).norm(), 0.03);
  EXPECT_EQ(loc.status(), LocStatus::kOk);
}

// Documented bound (docs/control.md): after 60 s of RTK-fixed convergence with the default tuning,
// a 10 s outage of GNSS position and heading at 0.3–0.5 m/s keeps the IMU position error below
// 1.0 m in total, 0.2 m lateral (nonholonomic constraint) and 0.1 m vertical. The along-track
// error is the IMU's double integral: nothing else observes forward speed (track rpm is not fused
// because slip is measured against it).
TEST(LocalizationOutage, TenSecondGnssOutageStaysWithinBound) {
  const LocalizationParams lp;
  test::Synthetic sim({}, 11);
  Localization loc(lp);
  loc.initialize(sim.truth(), true);
  constexpr double kDt = 0.005;
  double worst = 0.0, worst_lateral = 0.0, worst_vertical = 0.0;
  bool saw_dead_reckoning = false;
  for (int k = 1; k <= 14000; ++k) {  // 60 s GNSS, 10 s outage
    loc.predict(sim.step(kDt), kDt);
    if (k % 10 == 0) loc.update_nonholonomic();
    const bool outage = k > 12000;
    if (!outage && k % 20 == 0) {
      loc.update_gnss(sim.gnss(lp.r_VA_V, 0.015));
      loc.update_heading(sim.heading(0.003));
    }
    if (outage) {
      const Eigen::Vector3d e_V = sim.truth().q_IV.conjugate() * (loc.state().p_IV_I - sim.truth().p_IV_I);
      worst = std::max(worst, e_V.norm());
      worst_lateral = std::max(worst_lateral, std::abs(e_V.y()));
      worst_vertical = std::max(worst_vertical, std::abs(e_V.z()));
      saw_dead_reckoning = saw_dead_reckoning || loc.status() == LocStatus::kDeadReckoning;
    }
  }
  RecordProperty("outage_position_error_m", std::to_string(worst));
  EXPECT_LT(worst, 1.0);
  EXPECT_LT(worst_lateral, 0.2);
  EXPECT_LT(worst_vertical, 0.1);
  EXPECT_TRUE(saw_dead_reckoning);
  // The covariance grew honestly: 3σ covers the error.
  EXPECT_LT((loc.state().p_IV_I - sim.truth().p_IV_I).norm(),
            3.0 * std::sqrt(loc.covariance().block<3, 3>(6, 6).trace()));
}

// Fixes that arrive `latency` after their epoch (the receiver's output latency, 50 ms in
// dozer-sim): as current they pull the estimate behind the machine by about speed × latency;
// with gnss_latency set, each is compared with where the filter had the antenna then.
struct LagRms {
  double position = 0.0;  // [m] RMS of |p_IV − truth| over the last 20 s
  double yaw = 0.0;       // [rad] RMS of the yaw error over the last 20 s
  std::uint64_t gated = 0;
};

// 40 s of driving; each 10 Hz epoch (GGA position and HDT heading, as a receiver delivers them)
// reaches the filter `delay_steps` 5 ms steps after it was measured.
LagRms lag_rms(double latency_param, int delay_steps, double yaw_rate = 0.05) {
  test::SyntheticParams sp;
  sp.speed = 0.8;  // [m/s] a carrying pass
  sp.speed_wave = 0.0;
  sp.yaw_rate = yaw_rate;
  test::Synthetic sim(sp, 21);
  LocalizationParams lp;
  lp.gnss_latency = latency_param;
  Localization loc(lp);
  loc.initialize(sim.truth(), true);
  constexpr double kDt = 0.005;
  constexpr int kMaxDelay = 10;  // steps: 50 ms
  const int delay = std::min(delay_steps, kMaxDelay);
  std::array<GnssFix, kMaxDelay + 1> pending{};  // the fix of each of the last kMaxDelay + 1 steps
  std::array<HeadingFix, kMaxDelay + 1> pending_heading{};
  double sum = 0.0, sum_yaw = 0.0;
  int n = 0;
  for (int k = 1; k <= 8000; ++k) {  // 40 s
    loc.predict(sim.step(kDt), kDt);
    if (k % 10 == 0) loc.update_nonholonomic();
    const auto slot = static_cast<std::size_t>(k % (kMaxDelay + 1));
    pending[slot] = sim.gnss(lp.r_VA_V, 0.01);
    pending_heading[slot] = sim.heading(0.003);
    if (k % 20 == 0 && k > delay) {  // 10 Hz epochs, each delivered `delay` steps late
      const auto late = static_cast<std::size_t>((k - delay) % (kMaxDelay + 1));
      loc.update_gnss(pending[late]);
      loc.update_heading(pending_heading[late]);
    }
    if (k > 4000) {  // the last 20 s
      const Eigen::Vector3d e = loc.state().p_IV_I - sim.truth().p_IV_I;
      sum += e.squaredNorm();
      const double ey = std::remainder(yaw_of(loc.state()) - yaw_of(sim.truth()), 2.0 * std::numbers::pi);
      sum_yaw += ey * ey;
      ++n;
    }
  }
  return {std::sqrt(sum / n), std::sqrt(sum_yaw / n), loc.counters().gnss_gated};
}

TEST(LocalizationLatency, AFixComparedWhereTheAntennaWasTakesOutTheLagOfALateFix) {
  const LagRms as_current = lag_rms(0.0, 10);
  const LagRms compensated = lag_rms(0.05, 10);
  const LagRms on_time = lag_rms(0.0, 0);  // a receiver without latency
  RecordProperty("lag_rms_as_current_m", std::to_string(as_current.position));
  RecordProperty("lag_rms_compensated_m", std::to_string(compensated.position));
  std::cout << "position RMS error, fixes 50 ms late at 0.8 m/s: as current " << as_current.position
            << " m, compensated " << compensated.position << " m; fixes on time " << on_time.position << " m\n";
  EXPECT_GT(as_current.position, 0.02);  // the lag is there: most of 0.8 m/s × 50 ms = 4 cm
  EXPECT_LT(compensated.position, 0.25 * as_current.position);
  EXPECT_LT(compensated.position, on_time.position + 0.003);  // close to a receiver without latency
  EXPECT_LE(compensated.gated, as_current.gated);
}

// The HDT of a late epoch is as late as its GGA: turning at up to 0.3 rad/s (a steering-heavy
// pass), a heading 50 ms old is up to 15 mrad behind; compared with the heading that long ago
// it is nearly as good as one on time.
TEST(LocalizationLatency, AHeadingComparedWhereTheBaselineWasTakesOutTheLagOfALateHdt) {
  const LagRms as_current = lag_rms(0.0, 10, 0.3);
  const LagRms compensated = lag_rms(0.05, 10, 0.3);
  const LagRms on_time = lag_rms(0.0, 0, 0.3);
  RecordProperty("yaw_rms_as_current_rad", std::to_string(as_current.yaw));
  RecordProperty("yaw_rms_compensated_rad", std::to_string(compensated.yaw));
  std::cout << "yaw RMS error, HDT 50 ms late, turning at up to 0.3 rad/s: as current " << as_current.yaw
            << " rad, compensated " << compensated.yaw << " rad; on time " << on_time.yaw << " rad\n";
  EXPECT_GT(as_current.yaw, 1.5 * on_time.yaw);  // the lag is there
  EXPECT_LT(compensated.yaw, 0.1 * as_current.yaw);  // measured: 0.54 against 11.3 mrad
  // A late heading carries older information than one on time (0.42 mrad), so somewhat more.
  EXPECT_LT(compensated.yaw, 1.5 * on_time.yaw);
}

TEST(LocalizationLatency, TheAntennaMotionIsThePropagationsNotTheCorrections) {
  test::SyntheticParams sp;
  sp.speed = 1.0;
  sp.speed_wave = 0.0;
  sp.roll_rate = sp.pitch_rate = sp.yaw_rate = 0.0;
  test::Synthetic sim(sp, 3);
  LocalizationParams lp;
  lp.gnss_latency = 0.05;  // the history is kept only when the compensation is on
  Localization loc(lp);
  EXPECT_EQ(loc.antenna_motion_since(0.05), Eigen::Vector3d::Zero());  // no prediction yet
  loc.initialize(sim.truth(), true);
  for (int k = 0; k < 200; ++k) loc.predict(sim.step(0.005, true), 0.005);
  const Eigen::Vector3d forward = sim.truth().q_IV * Eigen::Vector3d::UnitX();
  // 1 m/s straight: 5 cm in 50 ms, and half a step interpolates.
  EXPECT_NEAR(loc.antenna_motion_since(0.05).dot(forward), 0.05, 1e-6);
  EXPECT_NEAR(loc.antenna_motion_since(0.0525).dot(forward), 0.0525, 1e-6);
  // A fix 30 cm off moves the estimate, not the motion history.
  GnssFix f = sim.gnss(lp.r_VA_V, 0.0);
  f.p_IA_I += Eigen::Vector3d(0.3, 0.0, 0.0);
  f.sigma_enu.setConstant(0.3);
  ASSERT_EQ(loc.update_gnss(f), UpdateResult::kAccepted);
  EXPECT_NEAR(loc.antenna_motion_since(0.05).dot(forward), 0.05, 1e-6);
  // Older than the history: back to the oldest step kept (128 entries: 127 steps, 0.635 s).
  EXPECT_NEAR(loc.antenna_motion_since(5.0).dot(forward), 0.635, 1e-6);
  // A restart forgets it.
  loc.initialize(sim.truth(), true);
  EXPECT_EQ(loc.antenna_motion_since(0.05), Eigen::Vector3d::Zero());
}

// The blade's cutting edge in V, roughly where dh13k's linkage puts it (ahead of and below the IMU).
const Eigen::Vector3d kEdge_V(3.6, 0.0, -1.7);

double height_of(const State& x, const Eigen::Vector3d& r_V) { return (x.p_IV_I + x.q_IV * r_V).z(); }

TEST(LocalizationHeightVariance, IsJPJtWithTheFiniteDifferenceJacobian) {
  const LocalizationParams lp;
  test::Synthetic sim({}, 21);
  Localization loc(lp);
  // initialize_from correlates position and attitude through the lever arm; 20 s of driving
  // with GNSS and the constraint mixes the rest.
  const State& t = sim.truth();
  loc.initialize_from(t.q_IV.conjugate() * Eigen::Vector3d(0.0, 0.0, 9.81), yaw_of(t),
                      t.p_IV_I + t.q_IV * lp.r_VA_V, true, t.v_IV_I);
  for (int k = 1; k <= 4000; ++k) {
    loc.predict(sim.step(0.005), 0.005);
    if (k % 10 == 0) loc.update_nonholonomic();
    if (k % 20 == 0 && k < 3000) loc.update_gnss(sim.gnss(lp.r_VA_V, 0.015));
  }
  const Localization::Covariance& P = loc.covariance();
  ASSERT_GT(std::abs(P(Localization::kTheta + 1, Localization::kP + 2)), 0.0) << "the test needs P_θp ≠ 0";
  for (const Eigen::Vector3d& r : {Eigen::Vector3d::Zero().eval(), kEdge_V, Eigen::Vector3d(-1.0, 0.5, 2.2)}) {
    Eigen::Matrix<double, 1, kN> J;
    constexpr double h = 1e-6;
    for (int i = 0; i < kN; ++i) {
      Err d = Err::Zero();
      d[i] = h;
      J(i) = (height_of(Localization::boxplus(loc.state(), d), r) -
              height_of(Localization::boxplus(loc.state(), -d), r)) / (2.0 * h);
    }
    const double expected = (J * P * J.transpose())(0, 0);
    EXPECT_NEAR(loc.height_variance(r), expected, 1e-6 * expected) << "r_V " << r.transpose();
  }
  EXPECT_DOUBLE_EQ(loc.height_variance(Eigen::Vector3d::Zero()), P(Localization::kP + 2, Localization::kP + 2));
}

// The bound dozer-control puts on the edge during RTK float (docs/control.md "RTK float"): the
// edge height's σ grows while the filter dead-reckons, covers the actual error (not
// over-confident, over 20 seeds), and the first fixes after the outage bring it back.
TEST(LocalizationHeightVariance, EdgeSigmaGrowsInDeadReckoningCoversTheErrorAndAFixResetsIt) {
  constexpr int kRuns = 20;
  constexpr double kDt = 0.005;
  double nees_end = 0.0;  // mean of (edge height error / σ)² at the end of the outage
  for (int r = 0; r < kRuns; ++r) {
    const LocalizationParams lp = nees_params();
    test::Synthetic sim({}, 300u + static_cast<unsigned>(r));
    Localization loc(lp);
    loc.initialize(sim.truth(), true);
    double sigma_fixed = 0.0, sigma_prev = 0.0;
    for (int k = 1; k <= 15000; ++k) {  // 60 s fixed, 10 s dead reckoning, 5 s fixed
      loc.predict(sim.step(kDt), kDt);
      if (k % 10 == 0) loc.update_nonholonomic();
      const bool outage = k > 12000 && k <= 14000;
      if (!outage && k % 20 == 0) {
        loc.update_gnss(sim.gnss(lp.r_VA_V, 0.015));
        loc.update_heading(sim.heading(0.003));
      }
      const double sigma = std::sqrt(loc.height_variance(kEdge_V));
      if (k == 12000) sigma_fixed = sigma;
      if (outage && k % 200 == 0) {
        EXPECT_GT(sigma, sigma_prev) << "seed " << r << " t " << k * kDt << ": σ grows every second";
        sigma_prev = sigma;
      }
      if (k == 14000) {
        EXPECT_GT(sigma, 2.0 * sigma_fixed) << "seed " << r;
        const double e = height_of(loc.state(), kEdge_V) - height_of(sim.truth(), kEdge_V);
        nees_end += e * e / (sigma * sigma) / kRuns;
      }
      if (k == 14400) {
        EXPECT_LT(sigma, 1.5 * sigma_fixed) << "seed " << r << ": 2 s of fixes reset it";
      }
    }
  }
  // Not over-confident: the mean of 20 squared 1-dof normalized errors below the 97.5 % χ²(20)/20.
  EXPECT_LT(nees_end, chi2_quantile(kRuns, 1.96) / kRuns);
}

TEST(LocalizationGating, GnssJumpIsGatedAndCounted) {
  const LocalizationParams lp;
  test::Synthetic sim({}, 13);
  Localization loc(lp);
  loc.initialize(sim.truth(), true);
  constexpr double kDt = 0.005;
  for (int k = 1; k <= 6000; ++k) {
    loc.predict(sim.step(kDt), kDt);
    if (k % 10 == 0) loc.update_nonholonomic();
    if (k % 20 == 0) {
      GnssFix f = sim.gnss(lp.r_VA_V, 0.015);
      if (k == 4000) {
        f.p_IA_I.x() += 2.0;  // a 2 m multipath jump that the receiver still calls fixed
        EXPECT_EQ(loc.update_gnss(f), UpdateResult::kGated);
      } else {
        loc.update_gnss(f);
      }
      loc.update_heading(sim.heading(0.003));
    }
  }
  EXPECT_EQ(loc.counters().gnss_gated, 1u);
  EXPECT_EQ(loc.counters().gnss_reanchored, 0u);
  EXPECT_LT((loc.state().p_IV_I - sim.truth().p_IV_I).norm(), 0.03);
}

TEST(LocalizationGating, PersistentOffsetReanchorsAfterLimit) {
  LocalizationParams lp;
  lp.gate_max_rejects = 5;
  test::Synthetic sim({}, 17);
  Localization loc(lp);
  loc.initialize(sim.truth(), true);
  constexpr double kDt = 0.005;
  int k = 0;
  for (; k < 2000; ++k) {
    loc.predict(sim.step(kDt), kDt);
    if (k % 20 == 0) loc.update_gnss(sim.gnss(lp.r_VA_V, 0.015));
  }
  // The receiver's solution moves 5 m for good (a re-initialized base station): after 5 gated
  // epochs the filter follows it.
  int reanchored_at = -1;
  for (int e = 0; e < 10; ++e) {
    for (int i = 0; i < 20; ++i) loc.predict(sim.step(kDt), kDt);
    GnssFix f = sim.gnss(lp.r_VA_V, 0.015);
    f.p_IA_I.y() += 5.0;
    if (loc.update_gnss(f) == UpdateResult::kReanchored && reanchored_at < 0) reanchored_at = e;
  }
  EXPECT_EQ(reanchored_at, 4);
  EXPECT_NEAR(loc.state().p_IV_I.y() - sim.truth().p_IV_I.y(), 5.0, 0.1);
}

TEST(LocalizationQuality, NoFixAndFloatAreSkippedByDefaultAndFloatWeighsLessWhenUsed) {
  LocalizationParams lp;
  Localization loc(lp);
  State x;
  loc.initialize(x, true);
  GnssFix none;
  EXPECT_EQ(loc.update_gnss(none), UpdateResult::kSkipped);
  GnssFix f;
  f.p_IA_I = lp.r_VA_V + Eigen::Vector3d(0.05, 0.0, 0.0);
  f.sigma_enu.setConstant(0.005);
  // RTK float wanders by decimetres: by default it is not fused (the filter dead-reckons).
  f.quality = FixQuality::kRtkFloat;
  EXPECT_EQ(loc.update_gnss(f), UpdateResult::kSkipped);
  EXPECT_EQ(loc.state().p_IV_I.x(), 0.0);
  // With use_float, the same 5 cm offset: an RTK-fixed epoch pulls harder than a float one
  // (floors 1 cm / 15 cm).
  lp.use_float = true;
  Localization a(lp), b(lp);
  a.initialize(x, true);
  b.initialize(x, true);
  f.quality = FixQuality::kRtkFixed;
  EXPECT_EQ(a.update_gnss(f), UpdateResult::kAccepted);
  f.quality = FixQuality::kRtkFloat;
  EXPECT_EQ(b.update_gnss(f), UpdateResult::kAccepted);
  EXPECT_GT(a.state().p_IV_I.x(), 2.0 * b.state().p_IV_I.x());
  // Single-point fixes are not used by default.
  f.quality = FixQuality::kSingle;
  EXPECT_EQ(b.update_gnss(f), UpdateResult::kSkipped);
}

TEST(LocalizationInit, LevelsFromGravityAndUsesLeverArm) {
  const LocalizationParams lp;
  Localization loc(lp);
  // Pitched 0.1 rad nose-up: f_V = R_IVᵀ (0, 0, g) = (−g sin 0.1, 0, g cos 0.1).
  const double g = 9.81;
  loc.initialize_from({-g * std::sin(0.1), 0.0, g * std::cos(0.1)}, 0.5, {1.0, 2.0, 3.0}, true);
  // Not OK before a GNSS epoch has been accepted, however small the initial covariance.
  const Eigen::Matrix3d R = loc.state().q_IV.toRotationMatrix();
  EXPECT_NEAR(geometry::rpy_of(R).y(), 0.1, 1e-12);  // pitch
  EXPECT_NEAR(geometry::yaw_of(R), 0.5, 1e-12);
  EXPECT_TRUE((loc.state().p_IV_I + R * lp.r_VA_V).isApprox(Eigen::Vector3d(1.0, 2.0, 3.0), 1e-12));
  EXPECT_EQ(loc.status(), LocStatus::kConverging);
}

}  // namespace
}  // namespace dozer::control
