// Component models against hand-derived numbers (values worked out in the comments).
#include "dozer/sim/models.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace dozer::sim {
namespace {

TEST(JanosiHanamoto, ForceAtHandDerivedSlips) {
  // F_max = 10 kN, L = 2.5 m, K = 0.1 m: j = s·L.
  // s = 0.04 -> j = 0.1 = K -> F = 10000·(1 − e^-1) = 6321.2 N
  EXPECT_NEAR(janosi_hanamoto_force(0.04, 10000.0, 2.5, 0.1), 6321.2, 0.1);
  // s = 0.10 -> j = 0.25 -> F = 10000·(1 − e^-2.5) = 9179.2 N
  EXPECT_NEAR(janosi_hanamoto_force(0.10, 10000.0, 2.5, 0.1), 9179.2, 0.1);
  // Odd in slip (braking track).
  EXPECT_NEAR(janosi_hanamoto_force(-0.04, 10000.0, 2.5, 0.1), -6321.2, 0.1);
  EXPECT_DOUBLE_EQ(janosi_hanamoto_force(0.0, 10000.0, 2.5, 0.1), 0.0);
}

TEST(JanosiHanamoto, InverseGivesTheSlipThatBalancesTheForce) {
  // F = F_max / 2 -> s = −(K/L)·ln(1/2) = 0.04·0.6931 = 0.027726
  EXPECT_NEAR(janosi_hanamoto_slip(5000.0, 10000.0, 2.5, 0.1), 0.027726, 1e-6);
  for (double s : {0.005, 0.02, 0.1, 0.3}) {
    const double f = janosi_hanamoto_force(s, 10000.0, 2.5, 0.1);
    EXPECT_NEAR(janosi_hanamoto_slip(f, 10000.0, 2.5, 0.1), s, 1e-9) << s;
  }
  // Demand beyond what the soil gives: full slip.
  EXPECT_EQ(janosi_hanamoto_slip(10000.0, 10000.0, 2.5, 0.1), 1.0);
  EXPECT_EQ(janosi_hanamoto_slip(12000.0, 10000.0, 2.5, 0.1), 1.0);
}

TEST(MohrCoulomb, TractionLimit) {
  // A = 1.5 m², c = 3 kPa, N = 66 217.5 N, phi = 0.55 rad (tan = 0.61310):
  // 4500 + 40 598.3 = 45 098.3 N (one DH13K track on the default soil)
  EXPECT_NEAR(traction_limit(1.5, 3000.0, 66217.5, 0.55), 45098.3, 0.1);
}

TEST(SlipRatio, Eq15BothBranches) {
  EXPECT_NEAR(slip_ratio(0.36, 0.40), 0.1, 1e-15);    // 1 − 0.36/0.40
  EXPECT_NEAR(slip_ratio(0.50, 0.40), -0.2, 1e-15);   // −1 + 0.40/0.50
  EXPECT_DOUBLE_EQ(slip_ratio(0.0, 0.40), 1.0);     // tracks turn, machine stands
  EXPECT_DOUBLE_EQ(slip_ratio(0.0, 0.0), 0.0);
}

TEST(Eq12, GainAndInverse) {
  HstParams h;  // i_G 40, eps 1, V_g 110 cm³, eta 0.92, r_w 0.33 m
  // k = 40·1·110e-6·0.92 / (0.66·pi) = 1.95230e-3 m²
  EXPECT_NEAR(eq12_gain(h, 0.33), 1.95230e-3, 1e-8);
  // 20 MPa across the motor -> 39 046 N at the track
  EXPECT_NEAR(eq12_force(20e6, h, 0.33), 39046.0, 1.0);
  EXPECT_NEAR(eq12_pressure(eq12_force(17.3e6, h, 0.33), h, 0.33), 17.3e6, 1e-3);
}

TEST(Valve, FirstOrderLag) {
  ValveParams v;  // lag 0.08 s
  // After one time constant a step reaches 1 − e^-1 = 0.632 of the way.
  double spool = 0.0;
  for (int i = 0; i < 80; ++i) spool = ValveModel::step_spool(spool, 1.0, 1e-3, v);
  EXPECT_NEAR(spool, 0.6321, 1e-4);
  // Commands are clamped to [-1, 1].
  EXPECT_NEAR(ValveModel::step_spool(0.0, 5.0, 10.0, v), 1.0, 1e-12);
}

TEST(Valve, DeadbandAndSaturation) {
  // deadband 0.1, rated 2.1667e-3 m³/s (≈ 130 L/min), pump 1.6667e-3 m³/s (≈ 100 L/min),
  // 2 × (6.36e-3, 4.40e-3) m² (config/machine/dh13k.yaml)
  ValveParams v;
  EXPECT_EQ(ValveModel::flow(0.08, v), 0.0);
  EXPECT_EQ(ValveModel::flow(-0.1, v), 0.0);
  // spool 0.55 -> opening (0.55 − 0.1)/0.9 = 0.5 -> 0.5 · 2.1667e-3 = 1.08335e-3 m³/s
  EXPECT_NEAR(ValveModel::flow(0.55, v), 1.08335e-3, 1e-12);
  // spool 0.9 -> 115.6 L/min, above the pump: saturates at 100 L/min, as does full spool.
  EXPECT_NEAR(ValveModel::flow(0.9, v), 1.6667e-3, 1e-12);
  EXPECT_NEAR(ValveModel::flow(1.0, v), 1.6667e-3, 1e-12);
  // Raising retracts through the annulus: 1.6667e-3 / (2·4.40e-3) = 0.18939 m/s.
  EXPECT_NEAR(ValveModel::cylinder_speed(100.0 / 60000.0, v), -0.18939, 1e-5);
  // Lowering extends through the piston side: 1.6667e-3 / (2·6.36e-3) = 0.13103 m/s.
  EXPECT_NEAR(ValveModel::cylinder_speed(-100.0 / 60000.0, v), 0.13103, 1e-5);
}

TEST(LiftLinkage, DerivativesMatchFiniteDifferences) {
  LinkageParams l;
  for (double beta : {-0.15, 0.0, 0.2, 0.35}) {
    const double h = 1e-6;
    const Eigen::Vector2d fd =
        (LiftLinkage::edge_V(beta + h, l) - LiftLinkage::edge_V(beta - h, l)) / (2 * h);
    EXPECT_NEAR((fd - LiftLinkage::edge_V_dbeta(beta, l)).norm(), 0.0, 1e-6);
    const double fl = (LiftLinkage::cylinder_length(beta + h, l) -
                       LiftLinkage::cylinder_length(beta - h, l)) / (2 * h);
    EXPECT_NEAR(fl, LiftLinkage::cylinder_length_dbeta(beta, l), 1e-6);
    // Raising (beta up) shortens the cylinder and lifts the edge.
    EXPECT_LT(LiftLinkage::cylinder_length_dbeta(beta, l), 0.0);
    EXPECT_GT(LiftLinkage::edge_V_dbeta(beta, l).y(), 0.0);
  }
  // beta = 0: edge at p_VP + r_PE = (3.35, −1.8), on the ground plane of V.
  EXPECT_NEAR((LiftLinkage::edge_V(0.0, l) - Eigen::Vector2d(3.35, -1.8)).norm(), 0.0, 1e-12);
}

}  // namespace
}  // namespace dozer::sim
