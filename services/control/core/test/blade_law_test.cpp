#include "dozer/control/blade_law.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>

namespace dozer::control {
namespace {

TEST(Eq9, AlphaHandNumbers) {
  // c_L0 = 0.5, c_L1 = 0.3, Δp = 2 m.
  EXPECT_DOUBLE_EQ(eq9_alpha(0.5, 0.1, 0.5, 0.3, 2.0), 0.25);  // ramp 0.5/2, ĉ below c_L1 → 1
  EXPECT_DOUBLE_EQ(eq9_alpha(3.0, 0.1, 0.5, 0.3, 2.0), 1.0);   // past the ramp
  EXPECT_NEAR(eq9_alpha(3.0, 0.4, 0.5, 0.3, 2.0), 0.5, 1e-12); // (0.5 − 0.4) / (0.5 − 0.3)
  EXPECT_NEAR(eq9_alpha(1.0, 0.45, 0.5, 0.3, 2.0), 0.125, 1e-12);  // 0.5 · 0.25
  EXPECT_DOUBLE_EQ(eq9_alpha(3.0, 0.6, 0.5, 0.3, 2.0), 0.0);   // above c_L0: no digging
}

TEST(Eq11, FEpsHandNumbers) {
  // u = 0.1, ε+ = 0.05: 0.01 / 0.15 = 0.066667; u = −0.1, ε− = 0.2: −0.01 / 0.3 = −0.033333.
  EXPECT_NEAR(eq11_f_eps(0.1, 0.05, 0.2), 0.0666667, 1e-7);
  EXPECT_NEAR(eq11_f_eps(-0.1, 0.05, 0.2), -0.0333333, 1e-7);
  EXPECT_DOUBLE_EQ(eq11_f_eps(0.0, 0.05, 0.2), 0.0);
  // Large |u|: f → u − ε (slope 1).
  EXPECT_NEAR(eq11_f_eps(10.0, 0.05, 0.2), 100.0 / 10.05, 1e-12);
}

TEST(Eq10, SlipTermOnlyAboveThresholdAndRising) {
  BladeLawParams p;
  p.k_f = 0.3;
  p.k_s = 0.5;
  p.s0 = 0.15;
  p.eps_plus = 0.05;
  p.eps_minus = 0.15;
  // Load term alone: 0.3 · f(0.1) = 0.3 · 0.01/0.15 = 0.02.
  EXPECT_NEAR(eq10_carry(0.65, 0.55, 0.10, 1.0, p), 0.02, 1e-12);
  // Slip 0.25 > s0 and rising: + 0.5 · (0.25 − 0.15) = 0.05.
  EXPECT_NEAR(eq10_carry(0.65, 0.55, 0.25, 0.1, p), 0.07, 1e-12);
  // Slip high but falling: no slip term.
  EXPECT_NEAR(eq10_carry(0.65, 0.55, 0.25, -0.1, p), 0.02, 1e-12);
}

class BladeLawTest : public ::testing::Test {
 protected:
  BladeLawInput input(double x) const {
    BladeLawInput in;
    in.p_IE_I = Eigen::Vector3d(x, 0.0, 0.0);
    in.v_IE_I = Eigen::Vector3d(0.4, 0.0, 0.0);
    in.v_track = 0.5;
    in.c_Ld = 0.5;
    in.path.curve = &curve;
    in.path.heading = 0.0;
    in.path.usable = true;
    return in;
  }
  void SetUp() override {
    const spline::Segment seg{0.0, 0.0, 0.1, 0.0, 0.0};  // z_G = 0.1 s: a 10 % rise
    ASSERT_TRUE(curve.assign(&seg, 1, 100.0));
  }
  spline::PiecewiseCubic curve;
};

TEST_F(BladeLawTest, Eq7FeedforwardPlusLoadingTerm) {
  BladeLawParams p;
  p.dig_slope = -0.05;
  p.ramp_distance = 1.0;
  BladeLaw law(p);
  law.engage(Eigen::Vector3d(0.0, 0.0, 0.0));
  // At 0.5 m past the start: α_Δp = 0.5, ĉ = 0 → α_ct = 1, α_L = 0.5, ż_LOAD = −0.025 m/m;
  // ż_d = v_e ∂z_G/∂s + v_t ż_i = 0.4 · 0.1 + 0.5 · (−0.025) = 0.0275 m/s.
  const BladeLawOutput& o = law.step(input(0.5), 0.01);
  EXPECT_EQ(o.subtask, Subtask::kLoading);
  EXPECT_NEAR(o.alpha_L, 0.5, 1e-12);
  EXPECT_NEAR(o.zdot_d, 0.0275, 1e-12);
  EXPECT_NEAR(o.z_d, 0.000275, 1e-12);
  EXPECT_NEAR(o.z_G, 0.05, 1e-12);
  EXPECT_TRUE(o.feedforward_active);
}

TEST_F(BladeLawTest, FeedforwardOffIsReactiveOnly) {
  BladeLaw law;
  law.engage(Eigen::Vector3d::Zero());
  BladeLawInput in = input(2.0);
  in.feedforward = false;
  const BladeLawOutput& o = law.step(in, 0.01);
  EXPECT_FALSE(o.feedforward_active);
  EXPECT_DOUBLE_EQ(o.dzG_ds, 0.0);
  EXPECT_NEAR(o.zdot_d, 0.5 * -0.05, 1e-12);  // v_t Δz, full α
  // A stale path has the same effect.
  BladeLaw law2;
  law2.engage(Eigen::Vector3d::Zero());
  in.feedforward = true;
  in.path.usable = false;
  EXPECT_NEAR(law2.step(in, 0.01).zdot_d, -0.025, 1e-12);
}

TEST_F(BladeLawTest, TransitionOnLoadOrSlip) {
  BladeLaw law;
  law.engage(Eigen::Vector3d::Zero());
  BladeLawInput in = input(3.0);
  in.c_L_hat = 0.49;
  EXPECT_EQ(law.step(in, 0.005).subtask, Subtask::kLoading);
  in.c_L_hat = 0.5;
  const BladeLawOutput& o = law.step(in, 0.005);
  EXPECT_EQ(o.subtask, Subtask::kCarrying);
  EXPECT_TRUE(o.transitioned);

  BladeLaw law2;
  law2.engage(Eigen::Vector3d::Zero());
  in.c_L_hat = 0.2;
  in.slip_right = 0.16;  // > s0 = 0.15
  EXPECT_EQ(law2.step(in, 0.005).subtask, Subtask::kCarrying);
}

TEST_F(BladeLawTest, CarryingRaisesWhenOverloaded) {
  BladeLawParams p;
  BladeLaw law(p);
  law.engage(Eigen::Vector3d::Zero());
  BladeLawInput in = input(3.0);
  in.c_L_hat = 0.6;  // ≥ c_Ld 0.5 → carrying
  law.step(in, 0.005);
  in.path.usable = false;
  const BladeLawOutput& o = law.step(in, 0.005);
  // ż_i = 0.3 · 0.01 / 0.15 = 0.02 m/m, ż_d = 0.5 · 0.02 = 0.01 m/s (up).
  EXPECT_NEAR(o.zdot_i, 0.02, 1e-12);
  EXPECT_NEAR(o.zdot_d, 0.01, 1e-12);
}

}  // namespace
}  // namespace dozer::control

namespace dozer::control {
namespace {

TEST(BladeLawSlope, WindowTakesTheSecantOverTheEdgeInsteadOfThePointSlope) {
  spline::PiecewiseCubic cubic;
  const spline::Segment seg{0.0, 0.0, 0.0, 0.0, 1.0};  // z_G = s³
  ASSERT_TRUE(cubic.assign(&seg, 1, 10.0));
  BladeLawInput in;
  in.p_IE_I = Eigen::Vector3d(1.0, 0.0, 0.0);
  in.v_IE_I = Eigen::Vector3d(0.4, 0.0, 0.0);
  in.v_track = 0.5;
  in.c_Ld = 0.5;
  in.path.curve = &cubic;
  in.path.usable = true;
  BladeLawParams point;
  point.slope_window = 0.0;
  BladeLaw a(point);
  a.engage(Eigen::Vector3d::Zero());
  EXPECT_NEAR(a.step(in, 0.01).dzG_ds, 3.0, 1e-12) << "d(s³)/ds at 1";
  BladeLawParams secant;
  secant.slope_window = 2.0;
  BladeLaw b(secant);
  b.engage(Eigen::Vector3d::Zero());
  EXPECT_NEAR(b.step(in, 0.01).dzG_ds, (8.0 - 0.0) / 2.0, 1e-12) << "(z(2) − z(0)) / 2";
  EXPECT_DOUBLE_EQ(BladeLawParams{}.slope_window, 2.0) << "the shipped default";
}


// A new path every second: the step between the new path's slope and the last one fades
// linearly over slope_handover_length of travel; then the new path's own slope, without lag.
// ∂z_G/∂s after `after` metres on `second`, handed over (a new fit time) after 0.5 m on `first`
// (edge at 0.5 m/s, 10 ms steps); `first_slope`, when finite, is checked on the first path.
double slope_after_handover(const BladeLawParams& p, const spline::PiecewiseCubic& first,
                            const spline::PiecewiseCubic& second, double after,
                            double first_slope = std::numeric_limits<double>::quiet_NaN()) {
  BladeLaw law(p);
  law.engage(Eigen::Vector3d::Zero());
  BladeLawInput in;
  in.v_IE_I = Eigen::Vector3d(0.5, 0.0, 0.0);
  in.v_track = 0.5;
  in.c_Ld = 0.5;
  in.path.usable = true;
  in.path.curve = &first;
  const double dt = 0.01;
  double x = 0.0;
  for (int k = 0; k < 100; ++k, x += 0.5 * dt) {  // 0.5 m on the first path
    in.p_IE_I = Eigen::Vector3d(x, 0.0, 0.0);
    const double slope = law.step(in, dt).dzG_ds;
    if (std::isfinite(first_slope)) {
      EXPECT_NEAR(slope, first_slope, 1e-9);
    }
  }
  in.path.curve = &second;
  in.path.start_I = Eigen::Vector2d(x, 0.0);
  in.path.t_fit = 1.0;  // a new fit
  in.p_IE_I = Eigen::Vector3d(x, 0.0, 0.0);
  double slope = law.step(in, dt).dzG_ds;  // the handover step itself
  const int steps = static_cast<int>(std::lround(after / (0.5 * dt)));
  for (int k = 0; k < steps; ++k) {
    x += 0.5 * dt;
    in.p_IE_I = Eigen::Vector3d(x, 0.0, 0.0);
    slope = law.step(in, dt).dzG_ds;
  }
  return slope;
}

// Handover rise: a level path at z = 0, then one whose level at the edge is z1 (a natural start
// on a ledge's top).
double slope_after_level_handover(double z1, double after, double rise_length) {
  spline::PiecewiseCubic first, second;
  const spline::Segment a{0.0, 0.0, 0.0, 0.0, 0.0};
  const spline::Segment b{0.0, z1, 0.0, 0.0, 0.0};
  EXPECT_TRUE(first.assign(&a, 1, 100.0));
  EXPECT_TRUE(second.assign(&b, 1, 100.0));
  BladeLawParams p;
  p.slope_handover_rise_length = rise_length;
  return slope_after_handover(p, first, second, after);
}

TEST(BladeLawSlope, AHandoverThatRaisesTheGroundAtTheEdgeFeedsTheRiseOverTheRiseLength) {
  // 0.18 m higher at the edge, fed over 0.3 m of travel: 0.6 while it lasts, then the path's 0.
  EXPECT_NEAR(slope_after_level_handover(0.18, 0.0, 0.3), 0.6, 1e-9);
  EXPECT_NEAR(slope_after_level_handover(0.18, 0.2, 0.3), 0.6, 1e-9);
  EXPECT_NEAR(slope_after_level_handover(0.18, 0.35, 0.3), 0.0, 1e-9);
  // Integrated over the travel: the edge's reference climbs the whole 0.18 m.
  double z = 0.0;
  for (int k = 0; k < 80; ++k) z += slope_after_level_handover(0.18, k * 0.005, 0.3) * 0.005;
  EXPECT_NEAR(z, 0.18, 0.01);
  EXPECT_NEAR(slope_after_level_handover(-0.18, 0.0, 0.3), 0.0, 1e-9) << "a fall is not fed";
  EXPECT_NEAR(slope_after_level_handover(0.02, 0.0, 0.3), 0.0, 1e-9) << "below slope_handover_rise_min";
  EXPECT_NEAR(slope_after_level_handover(0.18, 0.0, 0.0), 0.0, 1e-9) << "0: off, the level step is lost";
}

TEST(BladeLawSlope, APathHandoverStepFadesOverTheHandoverLength) {
  spline::PiecewiseCubic first, second;
  const spline::Segment a{0.0, 0.0, 0.10, 0.0, 0.0};
  const spline::Segment b{0.0, 0.0, 0.20, 0.0, 0.0};
  ASSERT_TRUE(first.assign(&a, 1, 100.0));
  ASSERT_TRUE(second.assign(&b, 1, 100.0));
  auto run = [&](double length, double after, double max_up = 0.0, double max_down = 0.0) {  // 0: no limit
    BladeLawParams p;
    p.slope_handover_length = length;
    p.slope_handover_max_up = max_up;
    p.slope_handover_max_down = max_down;
    return slope_after_handover(p, first, second, after, 0.10);
  };
  EXPECT_NEAR(run(0.0, 0.0), 0.20, 1e-9) << "no handover: the step at once";
  EXPECT_NEAR(run(2.0, 0.0), 0.10, 1e-9) << "continuous at the handover";
  EXPECT_NEAR(run(2.0, 1.0), 0.15, 1e-9) << "half way";
  EXPECT_NEAR(run(2.0, 2.5), 0.20, 1e-9) << "the new path's own slope once faded";
  // A rising step larger than slope_handover_max_up is terrain coming into view: only that much
  // of it fades, the rest is taken at once.
  EXPECT_NEAR(run(2.0, 0.0, 0.03), 0.17, 1e-9) << "0.1 step up: 0.07 at once, 0.03 fades";
  EXPECT_NEAR(run(2.0, 1.0, 0.03), 0.185, 1e-9) << "half of the 0.03 faded";
  EXPECT_NEAR(run(2.0, 0.0, 0.5), 0.10, 1e-9) << "a step within the limit fades whole";
  EXPECT_NEAR(run(2.0, 0.0, 0.0, 0.03), 0.10, 1e-9) << "the down limit leaves a rise alone";
  EXPECT_DOUBLE_EQ(BladeLawParams{}.slope_handover_max_up, 0.01) << "the shipped default";
  EXPECT_DOUBLE_EQ(BladeLawParams{}.slope_handover_max_down, 0.01) << "the shipped default";
  EXPECT_DOUBLE_EQ(BladeLawParams{}.slope_handover_length, 2.0) << "the shipped default";
}


// Grade prediction: the edge cuts a crest at travel 5 m (level, then 10 % down). The tracks,
// 3.65 m behind the edge and 2.5 m long, reach it later; the law sees the grade they will be on
// 1.5 m ahead and digs before the load falls (the load is on target throughout, so without the
// prediction the carrying term is 0).
double crest(double d) { return d < 5.0 ? 0.0 : -0.1 * (d - 5.0); }

struct CrestRun {
  BladeLawOutput at_8_4, at_10, at_4;  // outputs when the edge had travelled 8.4, 10 and 4 m
};

CrestRun drive_over_crest(double grade_gain) {
  BladeLawParams p;
  p.grade_gain = grade_gain;
  p.grade_lookahead = 1.5;
  BladeLaw law(p);
  law.engage(Eigen::Vector3d::Zero());
  CrestRun r;
  const double v = 0.5, dt = 0.005;
  for (int k = 1; k <= 4800; ++k) {  // 2.5 mm per cycle: to 12 m
    const double d = v * dt * k;
    BladeLawInput in;
    in.p_IE_I = Eigen::Vector3d(d, 0.0, crest(d));
    in.v_IE_I = Eigen::Vector3d(v, 0.0, 0.0);
    in.v_track = v;
    in.c_L_hat = 0.5;
    in.c_Ld = 0.5;  // on target: the reactive term alone is 0
    in.feedforward = false;
    in.track_behind_edge = 3.65;
    in.track_length = 2.5;
    const BladeLawOutput& o = law.step(in, dt);
    if (k == 1600) r.at_4 = o;
    if (k == 3360) r.at_8_4 = o;
    if (k == 4000) r.at_10 = o;
  }
  return r;
}

TEST(GradePrediction, SeesTheCrestTheEdgeCutBeforeTheTracksReachIt) {
  const CrestRun r = drive_over_crest(1.0);
  // At 4 m of travel the record does not yet reach back to the tracks' rear: no prediction.
  EXPECT_FALSE(r.at_4.grade_known);
  EXPECT_DOUBLE_EQ(r.at_4.zdot_i, 0.0);
  // At 8.4 m: tracks' middle at 4.75 m. Now [3.5, 6.0] m: grade −0.1/2.5 = −0.04; 1.5 m ahead
  // [5.0, 7.5] m: −0.1. Change −0.06: the load will fall by that much, so dig now.
  ASSERT_TRUE(r.at_8_4.grade_known);
  EXPECT_NEAR(r.at_8_4.grade_now, -0.04, 1e-3);
  EXPECT_NEAR(r.at_8_4.grade_change, -0.06, 1e-3);
  EXPECT_EQ(r.at_8_4.subtask, Subtask::kCarrying);
  // eq. 10 on the predicted load: 0.3 · f_ε(−0.06) = 0.3 · −0.0036 / (0.06 + 0.15).
  EXPECT_NEAR(r.at_8_4.zdot_i, 0.3 * -0.0036 / 0.21, 2e-4);
  // At 10 m the tracks are on the 10 % down grade and stay on it: no change ahead, no action.
  ASSERT_TRUE(r.at_10.grade_known);
  EXPECT_NEAR(r.at_10.grade_now, -0.1, 1e-3);
  EXPECT_NEAR(r.at_10.grade_change, 0.0, 1e-3);
  EXPECT_NEAR(r.at_10.zdot_i, 0.0, 1e-6);
}

TEST(GradePrediction, OffIsThePapersLaw) {
  const CrestRun r = drive_over_crest(0.0);
  EXPECT_FALSE(r.at_8_4.grade_known);
  EXPECT_DOUBLE_EQ(r.at_8_4.zdot_i, 0.0);
  EXPECT_DOUBLE_EQ(BladeLawParams{}.grade_gain, 1.0) << "the shipped default (docs/control.md)";
}

TEST(GradePrediction, AGapInTravelLongerThanTheRecordRestartsIt) {
  BladeLawParams p;
  p.grade_gain = 1.0;
  BladeLaw law(p);
  law.engage(Eigen::Vector3d::Zero());
  BladeLawInput in;
  in.c_L_hat = in.c_Ld = 0.5;
  in.track_behind_edge = 3.65;
  in.track_length = 2.5;
  in.v_IE_I = Eigen::Vector3d(1.0e6, 0.0, 0.0);  // one cycle covers a kilometre: bounded work
  law.step(in, 0.005);
  EXPECT_TRUE(std::isfinite(law.output().travel));
  in.v_IE_I = Eigen::Vector3d(1.0, 0.0, 0.0);
  const BladeLawOutput& o = law.step(in, 0.005);
  EXPECT_TRUE(o.grade_known) << "the record restarted at the end of the gap, level";
  EXPECT_DOUBLE_EQ(o.grade_change, 0.0);
}

// A 0.25 m drop (sign −1) or rise (+1) over a straight face `face` [m] wide from s = 5, level
// on both sides, on s in [0, 30].
spline::PiecewiseCubic ledge_path(double sign, double face) {
  const double h = 0.25 * sign;
  const spline::Segment seg[3] = {
      {0.0, 0.0, 0.0, 0.0, 0.0}, {5.0, 0.0, h / face, 0.0, 0.0}, {5.0 + face, h, 0.0, 0.0, 0.0}};
  spline::PiecewiseCubic c;
  EXPECT_TRUE(c.assign(seg, 3, 30.0));
  return c;
}

// A 0.25 m step over 0.15 m at s = 5.
spline::PiecewiseCubic step_path(double sign) { return ledge_path(sign, 0.15); }

double slope_at(const BladeLawParams& p, const spline::PiecewiseCubic& curve, double s) {
  BladeLaw law(p);  // not engaged: step() still computes the path slope of eq. 7
  BladeLawInput in;
  in.p_IE_I = Eigen::Vector3d(s, 0.0, 0.0);
  in.v_IE_I = Eigen::Vector3d(0.4, 0.0, 0.0);
  in.path.curve = &curve;
  in.path.usable = true;
  return law.step(in, 0.005).dzG_ds;
}

TEST(BladeLawSlope, LagDownTakesADropWhenTheLaggedWindowReachesItAndARiseAsBefore) {
  BladeLawParams centred;  // slope_lag_down 0: the centred 2 m secant
  BladeLawParams lagged;
  lagged.slope_lag_down = 0.7;
  const spline::PiecewiseCubic down = step_path(-1.0), up = step_path(1.0);
  // Edge 0.5 m before the lip: the centred window [3.5, 5.5] already falls, (−0.25 − 0)/2.
  EXPECT_NEAR(slope_at(centred, down, 4.5), -0.125, 1e-12);
  // The lagged window [2.8, 4.8] is level and its average is the higher: no drop yet.
  EXPECT_NEAR(slope_at(lagged, down, 4.5), 0.0, 1e-12);
  // 0.3 m past the lip both windows hold the whole step: the full secant.
  EXPECT_NEAR(slope_at(lagged, down, 5.3), -0.125, 1e-12);
  // A rise is anticipated as before: the centred average is the higher one.
  EXPECT_NEAR(slope_at(lagged, up, 4.5), 0.125, 1e-12);
  EXPECT_NEAR(slope_at(lagged, up, 4.5), slope_at(centred, up, 4.5), 1e-12);
  // Over the whole drop the lagged slope integrates to the same step (no drift, only timing).
  double z_centred = 0.0, z_lagged = 0.0;
  const double ds = 0.01;
  for (double s = 2.0; s < 9.0; s += ds) {
    z_centred += slope_at(centred, down, s) * ds;
    z_lagged += slope_at(lagged, down, s) * ds;
  }
  EXPECT_NEAR(z_centred, -0.25, 2e-3);
  EXPECT_NEAR(z_lagged, -0.25, 2e-3);
  EXPECT_DOUBLE_EQ(BladeLawParams{}.slope_lag_down, 0.0) << "the shipped default";
}

// Step lag (slope_step_grade): the ledge over a 0.2 m face at s = 5.0–5.2 (face slope 1.25,
// aligned with the 0.1 m cells).
spline::PiecewiseCubic face_path(double sign) { return ledge_path(sign, 0.2); }

// z(s) on [0, 30] as Hermite cubics between knots 0.15 m apart (200 segments).
template <class Z, class Dz>
spline::PiecewiseCubic hermite_path(Z z, Dz dz) {
  constexpr int kN = 200;
  constexpr double kH = 0.15;
  std::array<spline::Segment, kN> seg{};
  for (int k = 0; k < kN; ++k) {
    const double s0 = k * kH, s1 = s0 + kH;
    const double z0 = z(s0), z1 = z(s1), d0 = dz(s0), d1 = dz(s1);
    const double m = (z1 - z0) / kH;
    seg[k] = {s0, z0, d0, (3.0 * m - 2.0 * d0 - d1) / kH, (d0 + d1 - 2.0 * m) / (kH * kH)};
  }
  spline::PiecewiseCubic c;
  EXPECT_TRUE(c.assign(seg.data(), kN, kN * kH));
  return c;
}

BladeLawParams step_lag_params() {
  BladeLawParams p;
  p.slope_step_grade = 0.4;  // ground falling faster than 40 % is a step
  p.slope_step_lag = 1.0;    // w/2: the step part's secant ends at the edge
  return p;
}

TEST(BladeLawSlope, StepLagDetectsALedgeAndFollowsItFromTheLip) {
  const BladeLawParams centred, stepped = step_lag_params();
  const spline::PiecewiseCubic down = face_path(-1.0);
  // The face falls 0.125 per 0.1 m cell; beyond 0.4 · 0.1 = 0.04 of it, 0.085 per cell, is the
  // step part: 0.17 of the 0.25 m, the other 0.08 is ground at the 40 % a smooth window explains.
  // Edge 0.5 m before the lip: the centred window [3.5, 5.5] holds the whole face, −0.25 / 2;
  // the lagged window [2.5, 4.5] none of the step: only the smooth part, (−0.25 + 0.17) / 2.
  EXPECT_NEAR(slope_at(centred, down, 4.5), -0.125, 1e-12);
  EXPECT_NEAR(slope_at(stepped, down, 4.5), -0.04, 1e-12);
  // Edge 0.1 m past the lip: the lagged window [3.1, 5.1] holds half the step part.
  EXPECT_NEAR(slope_at(stepped, down, 5.1), (-0.25 + 0.17 - 0.085) / 2.0, 1e-12);
  // 1.5 m past it the centred window [5.7, 7.7] is level, the lagged [4.7, 6.7] holds the step.
  EXPECT_NEAR(slope_at(centred, down, 6.7), 0.0, 1e-12);
  EXPECT_NEAR(slope_at(stepped, down, 6.7), -0.085, 1e-12);
  EXPECT_NEAR(slope_at(stepped, down, 7.5), 0.0, 1e-12) << "both windows past the face";
  // Integrated along the pass (eq. 7 with ż_i = 0): the same 0.25 m in the end, but at the lip
  // the centred reference is already 0.11 m down (the edge cuts that much deeper there), the
  // step-lagged one only by the smooth part's share, 0.04 · 0.8 m.
  double z_centred = 0.0, z_stepped = 0.0, z_centred_lip = 0.0, z_stepped_lip = 0.0;
  const double ds = 0.01;
  for (int k = 0; k < 700; ++k) {
    const double s = 2.0 + (k + 0.5) * ds;
    z_centred += slope_at(centred, down, s) * ds;
    z_stepped += slope_at(stepped, down, s) * ds;
    if (s < 5.0) {
      z_centred_lip = z_centred;
      z_stepped_lip = z_stepped;
    }
  }
  EXPECT_NEAR(z_centred, -0.25, 1e-3);
  EXPECT_NEAR(z_stepped, -0.25, 1e-3);
  EXPECT_NEAR(z_centred_lip, -0.1125, 2e-3);  // −0.0625 · 0.2 / 2 + −0.125 · 0.8
  EXPECT_NEAR(z_stepped_lip, -0.036, 2e-3);   // −0.04 · 0.2 / 2 + −0.04 · 0.8
  // A rise keeps the centred secant: it is anticipated as before.
  const spline::PiecewiseCubic up = face_path(1.0);
  for (double s : {3.5, 4.5, 5.1, 6.0, 6.7})
    EXPECT_NEAR(slope_at(stepped, up, s), slope_at(centred, up, s), 1e-12) << "s " << s;
  EXPECT_DOUBLE_EQ(BladeLawParams{}.slope_step_grade, 0.0) << "the shipped default";
}

TEST(BladeLawSlope, StepNotFollowedFeedsForwardOnlyTheSmoothPartOfALedge) {
  BladeLawParams unfollowed = step_lag_params();
  unfollowed.slope_step_follow = false;
  const spline::PiecewiseCubic down = face_path(-1.0);
  EXPECT_NEAR(slope_at(unfollowed, down, 4.5), -0.04, 1e-12) << "as the step lag before the lip";
  EXPECT_NEAR(slope_at(unfollowed, down, 5.1), -0.04, 1e-12);
  EXPECT_NEAR(slope_at(unfollowed, down, 6.7), 0.0, 1e-12) << "the step part never comes";
  double z = 0.0;
  const double ds = 0.01;
  for (int k = 0; k < 700; ++k) z += slope_at(unfollowed, down, 2.0 + (k + 0.5) * ds) * ds;
  EXPECT_NEAR(z, -0.08, 1e-3) << "the smooth part's 0.08 m; eq. 10 finds the remaining 0.17 m";
}

// z_d over face_path(−1)'s ledge as the closed loop sees it: every cycle a new path that starts
// at the edge (no data behind it), the edge driven at 0.5 m/s, only eq. 7's feedforward
// (v_t = 0). Returns z_d at the lip (x = 5) and at x = 9.
std::pair<double, double> drive_over_ledge(const BladeLawParams& p) {
  BladeLawParams q = p;
  q.slope_handover_length = 0.0;  // each cycle's path is exact: nothing to fade
  BladeLaw law(q);
  law.engage(Eigen::Vector3d::Zero());
  BladeLawInput in;
  in.v_IE_I = Eigen::Vector3d(0.5, 0.0, 0.0);
  in.path.usable = true;
  spline::PiecewiseCubic curve;
  double z_lip = 0.0;
  const double dt = 0.01;
  for (int k = 0; k < 1800; ++k) {
    const double x = k * 0.5 * dt;
    // Ground x < 5: 0; 5–5.2: the face; beyond: −0.25; as a path from the edge on.
    std::array<spline::Segment, 3> seg{};
    std::size_t n = 0;
    if (x < 5.0) seg[n++] = {0.0, 0.0, 0.0, 0.0, 0.0};
    if (x < 5.2) seg[n++] = {std::max(0.0, 5.0 - x), -1.25 * std::max(0.0, x - 5.0), -1.25, 0.0, 0.0};
    seg[n++] = {std::max(0.0, 5.2 - x), -0.25, 0.0, 0.0, 0.0};
    EXPECT_TRUE(curve.assign(seg.data(), n, 10.0));
    in.p_IE_I = Eigen::Vector3d(x, 0.0, law.output().z_d);
    in.path.curve = &curve;
    in.path.start_I = Eigen::Vector2d(x, 0.0);
    in.path.t_fit = k * dt;
    const BladeLawOutput& o = law.step(in, dt);
    if (x < 5.0) z_lip = o.z_d;
  }
  return {z_lip, law.output().z_d};
}

TEST(BladeLawSlope, StepLagBehindTheEdgeReadsTheRecordedPath) {
  // The path starts at the edge: once the lip is behind it, only the record still has the drop.
  const BladeLawParams centred, stepped = step_lag_params();
  BladeLawParams unfollowed = step_lag_params();
  unfollowed.slope_step_follow = false;
  const double lip_c = drive_over_ledge(centred).first;
  const auto [lip_s, end_s] = drive_over_ledge(stepped);
  const auto [lip_u, end_u] = drive_over_ledge(unfollowed);
  // Centred: 0.11 m down at the lip, as in the unengaged test (behind the lip it reads the
  // path's extension from the edge: not asserted here).
  EXPECT_NEAR(lip_c, -0.1125, 5e-3);
  // Step lag: the smooth part ahead of the lip, and the whole ledge in the end.
  EXPECT_NEAR(lip_s, -0.036, 5e-3);
  EXPECT_NEAR(end_s, -0.25, 5e-3);
  // Not followed: the smooth part only, 0.08 m (eq. 10 would find the rest).
  EXPECT_NEAR(lip_u, -0.036, 5e-3);
  EXPECT_NEAR(end_u, -0.08, 5e-3);
}

TEST(BladeLawSlope, StepLagKeepsTheCentredSecantOnA3mWaveOf012m) {
  // periodic_3m: z = 0.12 sin(2π s / 3), slopes up to 0.12 · 2π/3 = 0.25 < 0.4: never a step,
  // although the wave falls 0.24 crest to trough, as much as a ledge (the lag's kinks on waves,
  // docs/control.md "Drop lag", must not come back).
  const double k = 2.0 * std::numbers::pi / 3.0;
  const spline::PiecewiseCubic wave = hermite_path([&](double s) { return 0.12 * std::sin(k * s); },
                                                   [&](double s) { return 0.12 * k * std::cos(k * s); });
  const BladeLawParams centred, stepped = step_lag_params();
  double largest = 0.0;
  for (double s = 4.0; s < 26.0; s += 0.037) {
    const double c = slope_at(centred, wave, s);
    EXPECT_NEAR(slope_at(stepped, wave, s), c, 1e-12) << "s " << s;
    largest = std::max(largest, std::abs(c));
  }
  // The centred secant over 2 m of the wave: 0.12 · 2 sin(k) / 2 = 0.104 at most.
  EXPECT_NEAR(largest, 0.12 * std::sin(k), 2e-3) << "the test sees the wave";
}

TEST(BladeLawSlope, StepLagBelowTheWavesSlopeMovesTheirSteepestFallWithoutAKink) {
  // With the bound below the wave's 0.25 (0.15, as swept), the part of each falling flank beyond
  // it, 0.058 m of the 0.24 m, is taken 1 m later. Unlike the drop lag's envelope (a slope jump
  // of 2 B k sin(k L / 2), 0.14 at L = 0.7, twice per wave) the slope stays continuous: min() of
  // the path's slope is continuous and the windows integrate it. Over a whole wave it ends
  // where the centred reference does (timing, no drift).
  const double k = 2.0 * std::numbers::pi / 3.0;
  const spline::PiecewiseCubic wave = hermite_path([&](double s) { return 0.12 * std::sin(k * s); },
                                                   [&](double s) { return 0.12 * k * std::cos(k * s); });
  BladeLawParams stepped = step_lag_params(), lag_down;
  stepped.slope_step_grade = 0.15;
  lag_down.slope_lag_down = 0.7;
  double jump_stepped = 0.0, jump_lag = 0.0, moved = 0.0, z_stepped = 0.0, z_centred = 0.0;
  const double ds = 0.01;
  double prev_stepped = slope_at(stepped, wave, 6.0), prev_lag = slope_at(lag_down, wave, 6.0);
  for (int i = 1; i <= 300; ++i) {  // one wavelength, 6–9 m
    const double s = 6.0 + i * ds;
    const double a = slope_at(stepped, wave, s), b = slope_at(lag_down, wave, s);
    const double c = slope_at(BladeLawParams{}, wave, s);
    jump_stepped = std::max(jump_stepped, std::abs(a - prev_stepped));
    jump_lag = std::max(jump_lag, std::abs(b - prev_lag));
    moved = std::max(moved, std::abs(a - c));
    z_stepped += a * ds;
    z_centred += c * ds;
    prev_stepped = a;
    prev_lag = b;
  }
  EXPECT_GT(moved, 0.01) << "the flank's steepest part is lagged";
  EXPECT_LT(jump_stepped, 0.005) << "per cm of travel: no kink";
  EXPECT_GT(jump_lag, 0.05) << "the drop lag's kink, for comparison";
  EXPECT_NEAR(z_stepped, z_centred, 1e-3);
}

TEST(BladeLawSlope, StepLagKeepsTheCentredSecantOnGrades) {
  const BladeLawParams centred, stepped = step_lag_params();
  for (double grade : {-0.08, -0.3, 0.08}) {
    const spline::PiecewiseCubic ramp =
        hermite_path([&](double s) { return grade * s; }, [&](double) { return grade; });
    for (double s : {3.0, 8.3, 15.0, 22.7})
      EXPECT_NEAR(slope_at(stepped, ramp, s), grade, 1e-12) << "grade " << grade << " s " << s;
    EXPECT_NEAR(slope_at(centred, ramp, 8.3), grade, 1e-12);
  }
  // Steeper than the bound, a long fall is a step throughout: past the first window it is
  // followed with the lag, at the same slope (uniform ground: timing only, no drift).
  const spline::PiecewiseCubic steep =
      hermite_path([](double s) { return -0.5 * s; }, [](double) { return -0.5; });
  EXPECT_NEAR(slope_at(stepped, steep, 15.0), -0.5, 1e-12);
}

}  // namespace
}  // namespace dozer::control
