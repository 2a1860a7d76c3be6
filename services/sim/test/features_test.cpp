// Scenario terrain features (waves, ledges), soil hardness zones and the track support model:
// shapes against their formulas, continuity by finite differences, validation messages, and the
// plant driving over a ledge. Fixed seeds; hand-derived values in the comments.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "dozer/sim/dig_driver.hpp"
#include "dozer/sim/models.hpp"
#include "dozer/sim/plant.hpp"
#include "dozer/sim/scenario.hpp"

namespace dozer::sim {
namespace {

constexpr double kPi = std::numbers::pi;

// Slope by a central difference [-].
double slope(const TerrainSpec& t, double x, double h = 1e-5) {
  return (profile_height(t, x + h) - profile_height(t, x - h)) / (2.0 * h);
}

TEST(Waves, SinusoidInsideTaperedToZeroAtBothEnds) {
  TerrainSpec t;
  t.waves = {{2.0, 14.0, 4.0, 0.1, 0.0}};  // λ = 4 m: tapers over [2, 3] and [13, 14]
  EXPECT_EQ(profile_height(t, 1.0), 0.0);
  EXPECT_EQ(profile_height(t, 15.0), 0.0);
  // Full amplitude between the tapers: a crest at x = 2 + λ/4 + λ = 7, a trough at 9.
  EXPECT_NEAR(profile_height(t, 7.0), 0.1, 1e-12);
  EXPECT_NEAR(profile_height(t, 9.0), -0.1, 1e-12);
  EXPECT_NEAR(profile_height(t, 8.0), 0.0, 1e-12);
  // In the taper: at x = 2.5 the envelope is ½(1 − cos(π/2)) = ½ and sin(π/4) = √½.
  EXPECT_NEAR(profile_height(t, 2.5), 0.1 * 0.5 * std::sqrt(0.5), 1e-12);
  // No kink: the slope is continuous at the ends and where the tapers join the full wave.
  for (double x : {2.0, 3.0, 13.0, 14.0}) {
    EXPECT_NEAR(slope(t, x - 1e-3), slope(t, x + 1e-3), 1e-3) << x;
  }
  EXPECT_NEAR(slope(t, 2.0), 0.0, 1e-6);
  EXPECT_NEAR(slope(t, 14.0), 0.0, 1e-6);
  // Steepest slope of the full wave: 2π·A/λ = 0.15708 at the zero crossing x = 8.
  EXPECT_NEAR(slope(t, 8.0), -2.0 * kPi * 0.1 / 4.0, 1e-6);
}

TEST(Waves, AddToTheGradientsAndThePhaseShifts) {
  TerrainSpec t;
  t.profile_start = 0.0;
  t.segments = {{100.0, 0.05}};
  t.waves = {{0.0, 40.0, 8.0, 0.05, kPi / 2.0}};  // a cosine from x_start
  // x = 16: gradient part 0.8, wave cos(2π·16/8) = 1 at full envelope.
  EXPECT_NEAR(profile_height(t, 16.0), 0.8 + 0.05, 1e-12);
}

TEST(Ledges, HalfCosineStepThatStaysAtTheNewLevel) {
  TerrainSpec t;
  t.ledges = {{10.0, -0.25, 0.2}, {20.0, 0.3, 0.15}};
  EXPECT_EQ(profile_height(t, 9.9), 0.0);
  EXPECT_NEAR(profile_height(t, 10.0), -0.125, 1e-12);
  EXPECT_NEAR(profile_height(t, 10.1), -0.25, 1e-12);
  EXPECT_NEAR(profile_height(t, 15.0), -0.25, 1e-12);
  EXPECT_NEAR(profile_height(t, 30.0), 0.05, 1e-12);
  // Steepest at the centre: π·h/(2·w) = π·0.25/0.4 = 1.9635 (down), level at both ends.
  EXPECT_NEAR(slope(t, 10.0), -kPi * 0.25 / 0.4, 1e-6);
  // 0.1 mm inside either end: π·h/(2w)·sin(π·1e-4/w) = 0.0031, and 0 just outside.
  EXPECT_NEAR(slope(t, 9.9 + 1e-4), -0.0031, 1e-4);
  EXPECT_NEAR(slope(t, 10.1 - 1e-4), -0.0031, 1e-4);
  EXPECT_EQ(slope(t, 9.9 - 1e-4), 0.0);
  EXPECT_EQ(slope(t, 10.1 + 1e-4), 0.0);
}

TEST(SoilZones, PiecewiseLinearConstantBeyondTheEnds) {
  EXPECT_EQ(soil_hardness_at({}, 5.0), 1.0);
  const std::vector<SoilZone> z = {{10.0, 1.0}, {14.0, 2.0}, {20.0, 1.5}};
  EXPECT_EQ(soil_hardness_at(z, 0.0), 1.0);
  EXPECT_NEAR(soil_hardness_at(z, 11.0), 1.25, 1e-12);
  EXPECT_NEAR(soil_hardness_at(z, 17.0), 1.75, 1e-12);
  EXPECT_EQ(soil_hardness_at(z, 30.0), 1.5);
}

std::string error_of(const Scenario& s) {
  try {
    validate(s);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(FeatureValidation, BadValuesNameTheKeyWithItsIndex) {
  Scenario s;
  EXPECT_EQ(error_of(s), "");
  s.terrain.waves = {{0.0, 20.0, 4.0, 0.1, 0.0}, {5.0, 6.0, 4.0, 0.1, 0.0}};
  EXPECT_NE(error_of(s).find("terrain.waves[1].x_end"), std::string::npos) << error_of(s);
  s.terrain.waves = {{0.0, 20.0, 0.5, 0.1, 0.0}};  // 2π·0.1/0.5 = 1.26: steeper than 45°
  EXPECT_NE(error_of(s).find("terrain.waves[0].amplitude"), std::string::npos) << error_of(s);
  s.terrain.waves = {{0.0, 20.0, 4.0, -0.1, 0.0}};
  EXPECT_NE(error_of(s).find("terrain.waves[0].amplitude"), std::string::npos) << error_of(s);
  s.terrain.waves = {};
  s.terrain.ledges = {{10.0, 0.25, 0.02}};  // narrower than a 0.05 m cell
  EXPECT_NE(error_of(s).find("terrain.ledges[0].width"), std::string::npos) << error_of(s);
  s.terrain.ledges = {{10.0, 1.5, 0.15}};
  EXPECT_NE(error_of(s).find("terrain.ledges[0].height"), std::string::npos) << error_of(s);
  s.terrain.ledges = {};
  s.soil_zones = {{10.0, 1.0}, {10.0, 2.0}};
  EXPECT_NE(error_of(s).find("soil_zones[1].x"), std::string::npos) << error_of(s);
  s.soil_zones = {{10.0, 0.0}};
  EXPECT_NE(error_of(s).find("soil_zones[0].hardness"), std::string::npos) << error_of(s);
  s.soil_zones = {};
  s.terrain.frozen_depth = {{5.0, 0.3}, {2.0, 0.1}};
  EXPECT_NE(error_of(s).find("terrain.frozen_depth[1].x"), std::string::npos) << error_of(s);
  s.terrain.frozen_depth = {};
  s.terrain.track_samples = 1;
  EXPECT_NE(error_of(s).find("terrain.track_samples"), std::string::npos) << error_of(s);
  s.terrain.track_samples = 0;
  s.soil.track_sinkage_max = 0.03;  // below the static sinkage 0.04
  EXPECT_NE(error_of(s).find("soil.track_sinkage_max"), std::string::npos) << error_of(s);
}

// 26 samples over a 2.5 m track, centred on 0.
struct Samples {
  std::array<double, 26> x{};
  std::array<double, 26> z{};
  template <class F>
  explicit Samples(F ground) {
    for (int k = 0; k < 26; ++k) {
      x[k] = (k / 25.0 - 0.5) * 2.5;
      z[k] = ground(x[k]);
    }
  }
  TrackSupport support() const { return track_support(x.data(), z.data(), 26, 0.04, 0.10); }
};

TEST(TrackSupport, LeastSquaresWhileEverySampleIsInContact) {
  // Ramp + ±2 cm wiggle: every residual is inside the 4 cm static sinkage, so the line is the
  // least-squares line: slope 0.1 + the wiggle's own fit, height its mean.
  const Samples s([](double x) { return 0.3 + 0.1 * x + 0.02 * std::sin(5.0 * x); });
  double sz = 0, sxz = 0, sxx = 0;
  for (int k = 0; k < 26; ++k) {
    sz += s.z[k];
    sxz += s.x[k] * s.z[k];
    sxx += s.x[k] * s.x[k];
  }
  const TrackSupport t = s.support();
  EXPECT_NEAR(t.height, sz / 26.0, 1e-12);
  EXPECT_NEAR(t.slope, sxz / sxx, 1e-12);
  EXPECT_EQ(t.contacts, 26);
}

TEST(TrackSupport, TipsAsTheWeightNearsTheLipAndFullyOncePast) {
  // A drop of 0.25 m at x = lip (ground 0 behind, −0.25 ahead), the weight at x = 0. With the
  // lip well ahead the track rests level on the upper ground. As the lip nears x = 0 the
  // pressure under the track must keep its centroid at x = 0 on a shorter support, so the front
  // of it sinks (Winkler soil, 4 cm under an even load) and the track tilts a little; once the
  // lip is behind x = 0 the track tips onto the lower ground ahead.
  auto support_at = [](double lip) {
    return Samples([&](double x) { return x < lip ? 0.0 : -0.25; }).support();
  };
  EXPECT_GT(support_at(1.0).slope, -0.02);
  EXPECT_GT(support_at(0.3).slope, -0.1);
  EXPECT_LT(support_at(0.3).slope, -0.05);
  // Past the lip: resting on it (sunk about sinkage_max = 0.1 m, the 4 cm included) and on the
  // lower ground at the front (x = 1.25): −(0.25 − 0.06)/1.45 ≈ −0.13, or steeper.
  EXPECT_LT(support_at(-0.2).slope, -0.13);
  // Least squares would have tilted 1.6× as far with the lip still 0.3 m ahead (−0.137).
  const Samples ahead([](double x) { return x < 0.3 ? 0.0 : -0.25; });
  double sxz = 0, sxx = 0;
  for (int k = 0; k < 26; ++k) {
    sxz += ahead.x[k] * ahead.z[k];
    sxx += ahead.x[k] * ahead.x[k];
  }
  EXPECT_LT(sxz / sxx, support_at(0.3).slope - 0.04);
}

TEST(TrackSupport, NeverSinksIntoALipByMuchMoreThanTheLimit) {
  // A 0.25 m step up at every position under the track: the line stays above the ground minus
  // the limit (0.10 m, plus the little the stiff part gives: at most 26·0.04/100 = 0.0104 m).
  for (double lip = -1.3; lip <= 1.3; lip += 0.05) {
    const Samples s([&](double x) { return x < lip ? 0.0 : 0.25; });
    const TrackSupport t = s.support();
    for (int k = 0; k < 26; ++k) {
      const double penetration = s.z[k] - (t.height + t.slope * s.x[k]);
      ASSERT_LT(penetration, 0.10 - 0.04 + 0.0105) << "lip " << lip << " sample " << k;
    }
    EXPECT_GE(t.contacts, 2) << lip;
  }
}

Scenario ledge_scenario(double height) {
  Scenario s;
  s.name = "test-ledge";
  s.terrain.x_min = -8.0;
  s.terrain.x_max = 30.0;
  s.terrain.y_min = -4.0;
  s.terrain.y_max = 4.0;
  s.terrain.frozen_depth = {{0.0, 0.5}};
  s.terrain.ledges = {{10.0, height, 0.15}};
  s.terrain.track_samples = 26;  // every 0.1 m, as the class scenarios
  s.driver.speed = 0.45;
  s.driver.start_delay = 0.5;
  s.driver.initial_beta = 0.3;  // blade well up: the body alone meets the ledge
  s.duration = 200.0;
  s.pass_length = 20.0;
  return s;
}

TEST(PlantOnALedge, DownTipsWhenTheContactCentrePassesTheLipAndEndsLevelBelow) {
  const MachineParams m;
  Plant p(m, ledge_scenario(-0.25), 1);
  const double z0 = p.state().p_IV_I.z();
  double pitch_before = 0.0, pitch_max = 0.0;
  double contact_x = 0.0;
  while (!p.finished()) {
    p.step(0.01);
    const PlantState& s = p.state();
    // The contact centre C is 0.3 m behind V (contact_centre_x_V) along the heading.
    contact_x = s.p_IV_I.x() + m.track.contact_centre_x_V;
    if (contact_x < 8.9) pitch_before = std::max(pitch_before, std::abs(s.pitch));
    pitch_max = std::max(pitch_max, s.pitch);
  }
  // The lip (x = 9.925) still 1 m ahead of the contact centre: nearly level (0.015 at rest).
  EXPECT_LT(pitch_before, 0.03) << "level on the upper ground while the weight is behind the lip";
  EXPECT_GT(pitch_max, 0.12) << "nose down once the weight passes the lip";
  EXPECT_NEAR(p.state().pitch, 0.0, 1e-3);
  EXPECT_NEAR(p.state().p_IV_I.z(), z0 - 0.25, 2e-3);
}

TEST(PlantOnALedge, UpClimbsNoseUpWithoutSinkingIntoTheFace) {
  const MachineParams m;
  Plant p(m, ledge_scenario(0.25), 1);
  const double z0 = p.state().p_IV_I.z();
  double pitch_min = 0.0;
  double worst_penetration = -1.0;
  while (!p.finished()) {
    p.step(0.01);
    const PlantState& s = p.state();
    pitch_min = std::min(pitch_min, s.pitch);
    // The body's underside along the track: the contact plane through C (1.8 m below V).
    const Eigen::Matrix3d R = s.q_IV.toRotationMatrix();
    for (double xl = -1.25; xl <= 1.25; xl += 0.05) {
      const Eigen::Vector3d c =
          s.p_IV_I + R * Eigen::Vector3d(m.track.contact_centre_x_V + xl, 0.0, m.track.ground_z_V);
      worst_penetration =
          std::max(worst_penetration, p.terrain().surface_height(c.x(), c.y()) - c.z());
    }
  }
  EXPECT_LT(pitch_min, -0.1) << "nose up while climbing";
  // The suspension lags its target a little; the sinkage limit is 0.10 m.
  EXPECT_LT(worst_penetration, 0.13);
  EXPECT_NEAR(p.state().pitch, 0.0, 1e-3);
  EXPECT_NEAR(p.state().p_IV_I.z(), z0 + 0.25, 2e-3);
  EXPECT_GT(p.state().distance, 19.9) << "drives onto the upper level";
}

// Tipping over a lip is driven by gravity: a body of contact length L tipping about an edge
// gains at most g·√3 / L of angular acceleration (6.8 rad/s² for L = 2.5 m), which puts the
// cabin IMU's specific force within about 2 g. The suspension's 2.5 Hz spring alone, pulled
// to the tipped attitude in one step, gave 35 rad/s² and 63 m/s² forward at the IMU (the
// ledge_up class, seed 13: control read it as an implausible accelerometer, FAULT).
TEST(PlantOnALedge, TippingOverTheLipIsNoFasterThanGravityCanTipTheBody) {
  const MachineParams m;
  const double alpha_max = 9.81 * std::sqrt(3.0) / m.track.length_on_ground;
  // Ledges up and down, and a ridge 0.2 m high and 0.2 m long (far shorter than the tracks:
  // the body see-saws over it, the attitude the tracks rest in flipping from nose up to nose
  // down within a few millimetres of travel as the weight passes its crest, as over the ridge
  // of spoil the blade left in ledge_up seed 13).
  for (double height : {0.25, -0.25, 0.3, -0.3, 0.0}) {
    SCOPED_TRACE(height);
    Scenario sc = ledge_scenario(height);
    if (height == 0.0) sc.terrain.ledges = {{10.0, 0.2, 0.1}, {10.1, -0.2, 0.1}};
    Plant p(m, sc, 1);
    double f_max = 0.0, w_prev = 0.0, alpha = 0.0, pitch_rate_max = 0.0;
    constexpr double dt = 0.005;
    while (!p.finished()) {
      p.step(dt);
      const PlantState& s = p.state();
      f_max = std::max(f_max, s.f_IV_V.cwiseAbs().maxCoeff());
      alpha = std::max(alpha, std::abs(s.w_IV_V.y() - w_prev) / dt);
      pitch_rate_max = std::max(pitch_rate_max, std::abs(s.w_IV_V.y()));
      w_prev = s.w_IV_V.y();
    }
    EXPECT_LT(alpha, alpha_max * 1.05) << "pitch acceleration [rad/s²]";
    EXPECT_LT(f_max, 25.0) << "largest specific force component at the IMU [m/s²]";
    EXPECT_GT(pitch_rate_max, 0.2) << "the body still tips (rate in rad/s)";
    EXPECT_NEAR(p.state().pitch, 0.0, 1e-3) << "and ends level";
  }
}

TEST(PlantOnALedge, AFixedDigCutsThroughTheFaceAndFillsTheDropConservingSoil) {
  // A fixed dig 6 cm below the higher of the initial surface at the edge and 0.5 m ahead of it
  // (DigDriver's law with a look-ahead for a step up: held at the ground under the edge it would
  // push into the 0.29 m face and stall the machine for good — which the plant does, as a dozer
  // would; looking ahead down, it would dig into the upper level). Up, the edge still lags the
  // step through the valve and cuts into the face, deeper for a moment; down, it follows the
  // lower ground and the pile leaks into the drop. No soil is created or lost, and the pass goes
  // on past the ledge.
  const MachineParams m;
  for (double height : {0.25, -0.25}) {
    SCOPED_TRACE(height);
    Scenario sc = ledge_scenario(height);
    sc.driver.initial_beta = 0.0;
    sc.pass_length = 16.0;
    Plant p(m, sc, 2);
    const double v0 = p.total_bank_volume();
    double depth_max = 0.0;
    double force_max = 0.0;
    while (!p.finished()) {
      const PlantState& s = p.state();
      const Terrain& t0 = p.initial_terrain();
      const double z_ref = std::max(t0.surface_height(s.p_IE_I.x(), s.p_IE_I.y()),
                                    t0.surface_height(s.p_IE_I.x() + 0.5, s.p_IE_I.y())) -
                           0.06;
      p.set_valve_command(std::clamp(3.0 * (z_ref - s.p_IE_I.z()), -1.0, 1.0), s.t);
      p.step(0.005);
      depth_max = std::max(depth_max, p.state().cut_depth);
      force_max = std::max(force_max, p.state().force_cut);
      ASSERT_TRUE(std::isfinite(p.state().pitch) && std::isfinite(p.state().force_cut));
    }
    EXPECT_GE(p.state().distance, 16.0) << "past the ledge within the duration";
    EXPECT_GT(p.state().p_IE_I.x(), 10.5);
    EXPECT_NEAR(p.total_bank_volume(), v0, 1e-6 * v0);
    if (height > 0.0) {
      EXPECT_GT(depth_max, 0.08) << "the edge met the face";
    } else {
      EXPECT_GT(p.state().leaked_loose_volume, 0.1) << "the pile fell into the drop";
    }
    EXPECT_GT(force_max, 0.0);
  }
}

TEST(SoilHardness, ScalesTheCuttingResistanceAndTheTrackCohesion) {
  // The same fixed 6 cm dig on level ground, soil of hardness 1 and 2.
  MachineParams m;
  Scenario sc;
  sc.name = "test-hard";
  sc.terrain.x_min = -8.0;
  sc.terrain.x_max = 40.0;
  sc.terrain.y_min = -4.0;
  sc.terrain.y_max = 4.0;
  sc.terrain.frozen_depth = {{0.0, 0.5}};
  sc.driver.initial_beta = 0.0;
  sc.duration = 40.0;
  Scenario hard = sc;
  hard.soil_zones = {{0.0, 2.0}};
  Plant soft_p(m, sc, 1), hard_p(m, hard, 1);
  const DigDriver dig{0.06, 100.0, 0.3, 3.0};
  for (Plant* p : {&soft_p, &hard_p}) {
    while (p->state().t < 12.0) {
      dig.apply(*p);
      p->step(0.005);
    }
  }
  const double w = m.blade.width;
  for (const Plant* p : {&soft_p, &hard_p}) {
    const PlantState& s = p->state();
    const double k_c = sc.soil.cutting_resistance * s.soil_hardness;
    const double d = s.cut_depth;
    EXPECT_GT(d, 0.02);
    EXPECT_NEAR(s.force_cut, w * (k_c * d + sc.soil.bank_density * 9.81 * sc.soil.n_gamma * d * d),
                1e-6 * s.force_cut);
  }
  EXPECT_EQ(soft_p.state().soil_hardness, 1.0);
  EXPECT_EQ(hard_p.state().soil_hardness, 2.0);
  // Traction: A·c·2 more per track; A = 0.6 m × 2.5 m, c = 3 kPa: 2·4500 N = 9 000 N in all.
  EXPECT_NEAR(hard_p.state().traction_limit - soft_p.state().traction_limit, 9000.0, 200.0);
}

}  // namespace
}  // namespace dozer::sim
