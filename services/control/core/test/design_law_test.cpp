// The design floor across the blade (both ends, with roll), its rate, and finishing with the
// load and slip guard — hand-derived numbers in the comments.
#include "dozer/control/design_law.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>

namespace dozer::control {
namespace {

// z = z0 + gx x over [−50, 50]².
design::DesignGrid plane(double z0, double gx = 0.0) {
  design::Tin t;
  t.name = "plane";
  auto z = [&](double x) { return z0 + gx * x; };
  t.p_I = {{-50, -50, z(-50)}, {50, -50, z(50)}, {50, 50, z(50)}, {-50, 50, z(-50)}};
  t.faces = {{0, 1, 2}, {0, 2, 3}};
  design::DesignGrid g;
  g.build(t, {0.25, 1u << 20}, 1);
  return g;
}

DesignLawInput at_rest(const design::DesignGrid& g, double z_d) {
  DesignLawInput in;
  in.grid = &g;
  in.t = 1.0;
  in.t_confirmed = 0.5;
  in.auto_active = true;
  in.p_IE_I = Eigen::Vector3d(0.0, 0.0, z_d);
  in.z_d = z_d;
  return in;
}

TEST(DesignLaw, ReferenceBelowTheDesignIsRaisedToIt) {
  const design::DesignGrid g = plane(10.0);
  DesignLaw law;
  const DesignLawOutput& o = law.step(at_rest(g, 9.9), 0.005);
  EXPECT_EQ(o.state, DesignState::kClamped);
  EXPECT_NEAR(o.z_d, 10.0, 1e-5);
  EXPECT_NEAR(o.z_design, 10.0, 1e-5);
  EXPECT_NEAR(o.clearance, -0.1, 1e-5);  // the edge itself is 0.1 m below
  const DesignLawOutput& o2 = law.step(at_rest(g, 10.2), 0.005);
  EXPECT_EQ(o2.state, DesignState::kGuarding);
  EXPECT_DOUBLE_EQ(o2.z_d, 10.2);  // above the design: the law's own reference
}

TEST(DesignLaw, RollPutsTheLowBladeEndOnTheDesign) {
  // Roll φ = 0.05 rad: the edge runs along (0, cos φ, sin φ); the end at o = −1.6 m sits
  // 1.6 sin φ = 0.07997 m below the centre, so the centre must be at least that above z_D = 0.
  const design::DesignGrid g = plane(0.0);
  DesignLaw law;  // blade_width 3.2 m
  DesignLawInput in = at_rest(g, 0.0);
  in.R_IV = Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const DesignLawOutput& o = law.step(in, 0.005);
  EXPECT_EQ(o.state, DesignState::kClamped);
  EXPECT_NEAR(o.z_floor, 1.6 * std::sin(0.05), 1e-5);
  EXPECT_NEAR(o.clearance, -1.6 * std::sin(0.05), 1e-5);
  // Two edge points (the ends only) give the same floor on a plane.
  DesignLawParams p;
  p.edge_points = 2;
  DesignLaw ends(p);
  EXPECT_NEAR(ends.step(in, 0.005).z_floor, 1.6 * std::sin(0.05), 1e-5);
}

TEST(DesignLaw, ClearanceTargetLiftsTheFloorAndLeavesTheMeasuredClearanceAgainstTheDesign) {
  // clearance_target 2 cm: every edge point at least 2 cm above the design; with roll the low
  // end decides as before. The clearance reported stays the height above the design itself.
  const design::DesignGrid g = plane(0.0);
  DesignLawParams p;
  p.clearance_target = 0.02;
  DesignLaw law(p);
  DesignLawInput in = at_rest(g, 0.0);
  in.R_IV = Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const DesignLawOutput& o = law.step(in, 0.005);
  EXPECT_EQ(o.state, DesignState::kClamped);
  EXPECT_NEAR(o.z_floor, 0.02 + 1.6 * std::sin(0.05), 1e-5);
  EXPECT_NEAR(o.z_d, o.z_floor, 1e-12);
  EXPECT_NEAR(o.clearance, -1.6 * std::sin(0.05), 1e-5);  // the edge at z = 0, its low end below
}

TEST(DesignLaw, OnlyTheEdgePointsInsideTheDesignConstrain) {
  // A design covering x ≥ 0 only, the blade across x = 0 turned 90° (its y axis along −x): the
  // ends at x = ±1.6 — one is inside. Outside altogether: no floor.
  design::Tin t;
  t.name = "half";
  t.p_I = {{0, -10, 5}, {10, -10, 5}, {10, 10, 5}, {0, 10, 5}};
  t.faces = {{0, 1, 2}, {0, 2, 3}};
  design::DesignGrid g;
  g.build(t, {0.25, 1u << 20}, 1);
  DesignLaw law;
  DesignLawInput in = at_rest(g, 4.0);
  in.R_IV = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_NEAR(law.step(in, 0.005).z_floor, 5.0, 1e-5);
  in.p_IE_I.x() = -5.0;
  EXPECT_TRUE(std::isnan(law.step(in, 0.005).z_floor));
  EXPECT_EQ(law.output().state, DesignState::kNone);
  EXPECT_DOUBLE_EQ(law.output().z_d, 4.0);
}

TEST(DesignLaw, FloorRateFollowsTheGradientAlongTheMotion) {
  // z_D = 0.05 x; the edge moves at 0.4 m/s east: ż_floor = 0.02 m/s.
  const design::DesignGrid g = plane(0.0, 0.05);
  DesignLaw law;
  DesignLawInput in = at_rest(g, -1.0);
  in.v_IE_I = Eigen::Vector3d(0.4, 0.0, 0.0);
  in.zdot_d = -0.01;
  const DesignLawOutput& o = law.step(in, 0.005);
  EXPECT_NEAR(o.zdot_floor, 0.02, 1e-6);
  EXPECT_NEAR(o.zdot_d, 0.02, 1e-6);
}

TEST(DesignLaw, StaleDesignIsStillFollowedAndReported) {
  const design::DesignGrid g = plane(10.0);
  DesignLaw law;  // max_age 30 s
  DesignLawInput in = at_rest(g, 9.0);
  in.t = 40.0;
  const DesignLawOutput& o = law.step(in, 0.005);
  EXPECT_TRUE(o.stale);
  EXPECT_NEAR(o.z_d, 10.0, 1e-5);
  DesignLawParams off;
  off.enabled = false;
  DesignLaw disabled(off);
  EXPECT_FALSE(disabled.step(in, 0.005).present);
  EXPECT_DOUBLE_EQ(disabled.output().z_d, 9.0);
}

// Finishing: terrain (the nominal path) 2 cm above a design at 10 m → near grade.
struct Finish {
  spline::PiecewiseCubic curve;
  design::DesignGrid g = plane(10.0);
  explicit Finish(double terrain_above) { set(terrain_above); }
  void set(double above) {
    const spline::Segment s{0.0, 10.0 + above, 0.0, 0.0, 0.0};
    curve.assign(&s, 1, 100.0);
  }
  DesignLawInput input(double z_d, double c_L_hat, double slip = 0.0) {
    DesignLawInput in = at_rest(g, z_d);
    in.path.curve = &curve;
    in.path.start_I = Eigen::Vector2d(-10.0, 0.0);
    in.path.heading = 0.0;
    in.path.usable = true;
    in.v_track = 0.4;
    in.v_IE_I = Eigen::Vector3d(0.4, 0.0, 0.0);
    in.c_L_hat = c_L_hat;
    in.c_Ld = 0.55;
    in.slip_max = slip;
    in.slip_rate_max = slip > 0.0 ? 0.1 : 0.0;
    return in;
  }
};

TEST(DesignLaw, FinishingSettlesOnGradeWhenUnderloaded) {
  Finish f(0.02);
  DesignLaw law;
  // Entered with the reference 5 cm above the design: h starts at 0.05 (no jump down), then
  // ḣ = v_t k_f f_ε(0.2 − 0.55) = 0.4 · 0.3 · (−0.35² / 0.5) = −0.0294 m/s: on grade in 1.7 s.
  const DesignLawOutput& o = law.step(f.input(10.05, 0.2), 0.005);
  EXPECT_EQ(o.state, DesignState::kFinishing);
  EXPECT_NEAR(o.lift, 0.05 - 0.0294 * 0.005, 1e-5);
  EXPECT_NEAR(o.zdot_d, -0.0294, 1e-4);
  for (int k = 0; k < 400; ++k) law.step(f.input(10.05, 0.2), 0.005);
  EXPECT_DOUBLE_EQ(law.output().lift, 0.0);
  EXPECT_NEAR(law.output().z_d, 10.0, 1e-5);
}

TEST(DesignLaw, FinishingStillLiftsOnOverloadAndSlip) {
  Finish f(0.0);
  DesignLaw law;
  law.step(f.input(10.0, 0.55), 0.005);
  ASSERT_EQ(law.output().state, DesignState::kFinishing);
  // ĉ_L = 0.80: ḣ = 0.4 · 0.3 · 0.25² / (0.25 + 0.05) = 0.025 m/s → 0.05 m after 2 s.
  for (int k = 0; k < 400; ++k) law.step(f.input(10.0, 0.80), 0.005);
  EXPECT_NEAR(law.output().lift, 0.05, 1e-3);
  EXPECT_NEAR(law.output().z_d, 10.05, 1e-3);
  // Slip 0.35 at target load: ḣ = 0.4 · 0.5 · (0.35 − 0.15) = 0.04 m/s, capped at finish_max_lift.
  for (int k = 0; k < 4000; ++k) law.step(f.input(10.0, 0.55, 0.35), 0.005);
  EXPECT_NEAR(law.output().lift, DesignLawParams{}.finish_max_lift, 1e-9);
}

TEST(DesignLaw, FinishingIsLeftWhenMaterialShowsAboveGrade) {
  Finish f(0.02);
  DesignLaw law;
  law.step(f.input(10.1, 0.3), 0.005);
  ASSERT_EQ(law.output().state, DesignState::kFinishing);
  f.set(0.06);  // within finish_exit (0.08): stays
  law.step(f.input(10.1, 0.3), 0.005);
  EXPECT_EQ(law.output().state, DesignState::kFinishing);
  f.set(0.20);
  law.step(f.input(10.1, 0.3), 0.005);
  EXPECT_EQ(law.output().state, DesignState::kGuarding);
  EXPECT_DOUBLE_EQ(law.output().z_d, 10.1);
  // Without a usable path (terrain unknown) it is never entered.
  f.set(0.0);
  DesignLaw fresh;
  DesignLawInput in = f.input(10.1, 0.3);
  in.path.usable = false;
  EXPECT_EQ(fresh.step(in, 0.005).state, DesignState::kGuarding);
}

}  // namespace
}  // namespace dozer::control
