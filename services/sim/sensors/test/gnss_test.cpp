#include "dozer/sim/sensors/gnss.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "dozer/geometry/rotation.hpp"

namespace dozer::sim::sensors {
namespace {

const MachineParams kMachine;  // antenna p_VA_V (−1, 0.5, 2.2) m, heading baseline x_V

Eigen::Isometry3d pose(double x, double y, double z, double yaw) {
  return geometry::make_pose(Eigen::Vector3d(x, y, z), geometry::R_from_rpy(0.0, 0.0, yaw));
}

// Runs the receiver for `seconds` at a step of `dt` with the machine parked at X_IV.
std::vector<GnssSample> run(Gnss& gnss, double seconds, const Eigen::Isometry3d& X_IV, double dt = 1e-3) {
  std::vector<GnssSample> out;
  for (long k = 0; k <= std::lround(seconds / dt); ++k) {
    const double t = static_cast<double>(k) * dt;
    gnss.step(t, X_IV);
    while (auto s = gnss.pop_delivered(t)) out.push_back(*s);
  }
  return out;
}

TEST(Gnss, ConvertsAtTheMachineOrigin) {
  // The receiver's WGS84 ↔ I is the machine description's origin (the one dozer-control uses).
  MachineParams m;
  m.origin = {60.0, 25.0, 50.0};
  const Gnss gnss(GnssParams{}, m, make_rng(1, 1));
  EXPECT_EQ(gnss.frame().origin(), m.origin);
  // 100 m north is 100/111'400 ≈ 0.0009° of latitude (meridian arc ≈ 111.4 km/° at 60°N).
  const Eigen::Vector3d north = gnss.frame().to_geodetic(Eigen::Vector3d(0.0, 100.0, 0.0));
  EXPECT_NEAR((north.x() - 60.0) * 111'400.0, 100.0, 0.5);
  EXPECT_NEAR(north.y(), 25.0, 1e-9);
  EXPECT_NEAR(gnss.frame().to_geodetic(Eigen::Vector3d::Zero()).z(), 50.0, 1e-6);
}

TEST(Gnss, FixedNoiseMatchesConfigAndLeverArm) {
  GnssParams p;
  p.latency = 0.0;
  p.sigma_heading_fixed = 0.002;
  Gnss gnss(p, kMachine, make_rng(3, 2));
  const Eigen::Isometry3d X_IV = pose(10.0, 20.0, 1.0, 0.3);
  const Eigen::Vector3d p_IA_I = X_IV * kMachine.mounts.gnss.p_VA_V;
  const std::vector<GnssSample> s = run(gnss, 300.0, X_IV);
  ASSERT_EQ(s.size(), 3001U);  // 10 Hz over 300 s, both ends included
  double se = 0, sn = 0, su = 0, me = 0, sh = 0;
  for (const GnssSample& g : s) {
    ASSERT_EQ(g.quality, FixQuality::kFixed);
    const Eigen::Vector3d e = gnss.frame().to_I(g.lat_deg, g.lon_deg, g.h) - p_IA_I;
    me += e.x();
    se += e.x() * e.x();
    sn += e.y() * e.y();
    su += e.z() * e.z();
    const double dh = std::remainder(g.heading - geometry::true_heading_from_yaw(0.3), 2 * std::numbers::pi);
    sh += dh * dh;
    EXPECT_DOUBLE_EQ(g.sigma_east, p.sigma_fixed_h);
    EXPECT_DOUBLE_EQ(g.sigma_up, p.sigma_fixed_v);
  }
  const double n = static_cast<double>(s.size());
  EXPECT_NEAR(me / n, 0.0, 0.001);
  EXPECT_NEAR(std::sqrt(se / n), p.sigma_fixed_h, 0.001);
  EXPECT_NEAR(std::sqrt(sn / n), p.sigma_fixed_h, 0.001);
  EXPECT_NEAR(std::sqrt(su / n), p.sigma_fixed_v, 0.0015);
  EXPECT_NEAR(std::sqrt(sh / n), 0.002, 0.0001);
}

TEST(Gnss, ScriptedEpisodesAreFollowed) {
  GnssParams p;
  p.latency = 0.05;
  p.episodes = {{0.0, FixQuality::kFixed}, {2.0, FixQuality::kFloat}, {4.0, FixQuality::kLost},
                {5.0, FixQuality::kFixed}};
  Gnss gnss(p, kMachine, make_rng(3, 3));
  const std::vector<GnssSample> s = run(gnss, 6.0, pose(0, 0, 0, 0));
  ASSERT_EQ(s.size(), 60U);  // measured at 0.0 … 5.9 s, delivered 50 ms later; 6.0 not yet
  for (const GnssSample& g : s) {
    EXPECT_NEAR(g.t_delivered - g.t, 0.05, 1e-12);
    const FixQuality want = g.t < 1.99 ? FixQuality::kFixed
                            : g.t < 3.99 ? FixQuality::kFloat
                            : g.t < 4.99 ? FixQuality::kLost
                                         : FixQuality::kFixed;
    EXPECT_EQ(g.quality, want) << "t = " << g.t;
    EXPECT_EQ(g.has_position, want != FixQuality::kLost);
    EXPECT_EQ(g.has_heading, want != FixQuality::kLost);
  }
}

TEST(Gnss, FloatWandersFarBeyondFixedNoiseAndReportsIt) {
  GnssParams p;
  p.latency = 0.0;
  p.initial = FixQuality::kFloat;
  p.tau_float = 5.0;  // short, so a 2000 s run sees ~400 independent wanders
  Gnss gnss(p, kMachine, make_rng(9, 9));
  const std::vector<GnssSample> s = run(gnss, 2000.0, pose(0, 0, 0, 0), 0.1);
  const Eigen::Vector3d p_IA_I = pose(0, 0, 0, 0) * kMachine.mounts.gnss.p_VA_V;
  double se = 0;
  for (const GnssSample& g : s) {
    ASSERT_EQ(g.quality, FixQuality::kFloat);
    const double e = g.p_IA_I.x() - p_IA_I.x();
    se += e * e;
  }
  const double rms = std::sqrt(se / static_cast<double>(s.size()));
  const double reported = std::hypot(p.sigma_fixed_h, p.sigma_float_h);
  EXPECT_DOUBLE_EQ(s.back().sigma_east, reported);
  // 400 independent wanders: the RMS is within ~4 % (1/√(2·400)) of the reported sigma.
  EXPECT_NEAR(rms, reported, 0.15 * reported);
}

TEST(Gnss, MarkovChainVisitsAllStatesWithConfiguredDwell) {
  GnssParams p;
  p.latency = 0.0;
  p.markov = true;
  p.markov_params = {.mean_fixed = 20.0, .mean_float = 5.0, .mean_lost = 2.0,
                     .p_fixed_to_lost = 0.5, .p_float_to_lost = 0.0, .p_lost_to_fixed = 0.0};
  Gnss gnss(p, kMachine, make_rng(4, 4));
  const std::vector<GnssSample> s = run(gnss, 20000.0, pose(0, 0, 0, 0), 0.1);
  double fixed = 0, flt = 0, lost = 0;
  for (const GnssSample& g : s) {
    (g.quality == FixQuality::kFixed ? fixed : g.quality == FixQuality::kFloat ? flt : lost) += 1.0;
  }
  // Cycle: fixed (20 s) → half via lost (2 s) then float, half straight to float (5 s) → fixed.
  // Expected time shares 20 : 5 : 1 over 26 s per cycle.
  const double n = static_cast<double>(s.size());
  EXPECT_NEAR(fixed / n, 20.0 / 26.0, 0.06);
  EXPECT_NEAR(flt / n, 5.0 / 26.0, 0.04);
  EXPECT_NEAR(lost / n, 1.0 / 26.0, 0.02);
}

TEST(Gnss, OutageDeliversNothing) {
  GnssParams p;
  p.latency = 0.0;
  p.outages = {{1.0, 2.0}};
  Gnss gnss(p, kMachine, make_rng(1, 5));
  const std::vector<GnssSample> s = run(gnss, 3.0, pose(0, 0, 0, 0));
  EXPECT_EQ(s.size(), 21U);  // 0.0 … 0.9 and 2.0 … 3.0
  for (const GnssSample& g : s) EXPECT_FALSE(g.t >= 1.0 && g.t < 2.0);
}

}  // namespace
}  // namespace dozer::sim::sensors

namespace dozer::sim::sensors {
namespace {

TEST(Gnss, HeadingIsTheBaselineOfTheMachine) {
  // A baseline across the machine (secondary antenna to the left): facing east, HDT reports
  // the baseline's heading, north (0).
  MachineParams m;
  m.mounts.gnss.baseline_V = Eigen::Vector3d(0.0, 1.0, 0.0);
  GnssParams p;
  p.latency = 0.0;
  p.sigma_heading_fixed = 0.0;
  Gnss gnss(p, m, make_rng(2, 2));
  const std::vector<GnssSample> s = run(gnss, 0.2, pose(0, 0, 0, 0.0));
  ASSERT_FALSE(s.empty());
  EXPECT_NEAR(std::remainder(s.back().heading, 2 * std::numbers::pi), 0.0, 1e-12);
}

}  // namespace
}  // namespace dozer::sim::sensors
