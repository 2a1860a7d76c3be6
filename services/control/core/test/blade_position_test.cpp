#include "dozer/control/blade_position.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace dozer::control {
namespace {

TEST(Linkage, ForwardKinematicsHandNumbers) {
  const LinkageModel l;
  // β = 0: E = p_VP + r_PE = (0.4 + 2.95, −1.4 − 0.4) = (3.35, −1.8).
  EXPECT_TRUE(l.edge_V(0.0).isApprox(Eigen::Vector3d(3.35, 0.0, -1.8), 1e-12));
  // β = 0.1: r_PE rotated: (2.95 cos − (−0.4) sin, 2.95 sin + (−0.4) cos) = (2.97521, −0.10306).
  const Eigen::Vector3d e = l.edge_V(0.1);
  EXPECT_NEAR(e.x(), 0.4 + 2.95 * std::cos(0.1) + 0.4 * std::sin(0.1), 1e-12);
  EXPECT_NEAR(e.z(), -1.4 + 2.95 * std::sin(0.1) - 0.4 * std::cos(0.1), 1e-12);
  // Cylinder at β = 0: D − C = (0.4 + 2.7 − 1.4, −1.4 + 0.6 + 0.3) = (1.7, −0.5), l = 1.77200.
  EXPECT_NEAR(l.cylinder_length(0.0), std::hypot(1.7, 0.5), 1e-12);
}

TEST(Linkage, JacobiansMatchFiniteDifferences) {
  const LinkageModel l;
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(-0.08, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(0.03, Eigen::Vector3d::UnitX()));
  const Eigen::Vector3d p(3.0, 4.0, 100.0);
  constexpr double h = 1e-6;
  for (double b : {-0.15, 0.0, 0.2, 0.35}) {
    const Eigen::Vector3d fd = (l.edge_V(b + h) - l.edge_V(b - h)) / (2 * h);
    EXPECT_TRUE(l.edge_V_dbeta(b).isApprox(fd, 1e-8));
    EXPECT_NEAR(l.dz_dbeta(b, q), (l.edge_I(b + h, q, p).z() - l.edge_I(b - h, q, p).z()) / (2 * h), 1e-8);
    EXPECT_NEAR(l.cylinder_length_dbeta(b), (l.cylinder_length(b + h) - l.cylinder_length(b - h)) / (2 * h), 1e-8);
    EXPECT_LT(l.cylinder_length_dbeta(b), 0.0) << "raising retracts the cylinders";
  }
}

TEST(Linkage, InverseKinematicsRoundTrips) {
  const LinkageModel l;
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY()));
  const Eigen::Vector3d p(0.0, 0.0, 1.8);
  for (double b : {-0.12, 0.0, 0.1, 0.3}) {
    const double z = l.edge_I(b, q, p).z();
    EXPECT_NEAR(l.beta_for_edge_z(z, q, p, 0.0), b, 1e-10);
    EXPECT_NEAR(l.beta_for_cylinder_length(l.cylinder_length(b), 0.0), b, 1e-10);
  }
  // Unreachable: clamped to the limit.
  EXPECT_DOUBLE_EQ(l.beta_for_edge_z(100.0, q, p), l.beta_max);
}

TEST(Valve, DeadbandCompensationHandNumbers) {
  // deadband 0.1: u = 0.1 + 0.9 |o| outside the 0.02 zone.
  EXPECT_NEAR(deadband_compensate(0.5, 0.1, 0.02), 0.55, 1e-12);
  EXPECT_NEAR(deadband_compensate(-0.5, 0.1, 0.02), -0.55, 1e-12);
  // Inside the zone: a line through 0 to (0.02, 0.118): o = 0.01 → 0.059.
  EXPECT_NEAR(deadband_compensate(0.01, 0.1, 0.02), 0.059, 1e-12);
  EXPECT_DOUBLE_EQ(deadband_compensate(0.0, 0.1, 0.02), 0.0);
  EXPECT_DOUBLE_EQ(deadband_compensate(2.0, 0.1, 0.02), 1.0);
}

TEST(PositionController, PitchRateIsCancelled) {
  BladePositionController c;
  PositionControlInput in;
  in.beta = 0.05;
  in.q_IV = Eigen::Quaterniond(Eigen::AngleAxisd(0.03, Eigen::Vector3d::UnitY()));
  in.p_IV_I = Eigen::Vector3d(0, 0, 1.8);
  in.w_IV_V = Eigen::Vector3d(0.0, 0.05, 0.0);  // nose going down at 0.05 rad/s
  in.v_IV_I = Eigen::Vector3d(0.4, 0.0, -0.01);
  in.z_d = c.linkage().edge_I(in.beta, in.q_IV, in.p_IV_I).z();
  in.zdot_d = 0.0;
  const PositionControlOutput& o = c.step(in, 0.005);
  // The edge's vertical speed from body motion plus the commanded joint motion is zero.
  const Eigen::Vector3d e = c.linkage().edge_V(in.beta);
  const double zdot_body = in.v_IV_I.z() + (in.q_IV * in.w_IV_V.cross(e)).z();
  EXPECT_NEAR(zdot_body + c.linkage().dz_dbeta(in.beta, in.q_IV) * o.beta_rate_cmd, 0.0, 1e-12);
  EXPECT_GT(o.beta_rate_cmd, 0.0) << "pitching nose-down lowers the edge: the joint must raise";
  EXPECT_GT(o.u, 0.0);
}

TEST(PositionController, SaturatesWithoutWindup) {
  PositionControlParams pp;
  pp.k_i = 2.0;
  pp.integral_limit = 1.0;
  BladePositionController c({}, {}, pp);
  PositionControlInput in;
  in.p_IV_I = Eigen::Vector3d(0, 0, 1.8);
  const double z0 = c.linkage().edge_I(0.0, in.q_IV, in.p_IV_I).z();
  in.z_d = z0 + 1.0;  // far above: saturated
  for (int i = 0; i < 400; ++i) {
    const PositionControlOutput& o = c.step(in, 0.005);
    EXPECT_TRUE(o.saturated);
    EXPECT_LE(o.u, 1.0);
  }
  // Reference now slightly below: with no wound-up integral the command reverses at once.
  in.z_d = z0 - 0.05;
  const PositionControlOutput& o = c.step(in, 0.005);
  EXPECT_LT(o.u, 0.0);
}

TEST(PositionController, JointLimitHoldsNeutral) {
  BladePositionController c;
  PositionControlInput in;
  in.beta = c.linkage().beta_max;
  in.p_IV_I = Eigen::Vector3d(0, 0, 1.8);
  in.z_d = 10.0;
  const PositionControlOutput& o = c.step(in, 0.005);
  EXPECT_TRUE(o.at_limit);
  EXPECT_DOUBLE_EQ(o.u, 0.0);
}

// Closed loop against a plant with the simulator's valve model (deadband, spool lag, flow
// limit, cylinder areas): a constant z_d on flat ground is tracked with RMSE < 3 cm.
TEST(PositionController, ClosedLoopTracksConstantReference) {
  const LinkageModel l;
  const ValveModel v;
  BladePositionController c(l, v, {});
  double beta = 0.15, spool = 0.0;
  const double lag = 0.08, dt = 0.005;
  PositionControlInput in;
  in.p_IV_I = Eigen::Vector3d(0.0, 0.0, 1.8);  // V 1.8 m above level ground
  in.v_IV_I = Eigen::Vector3d(0.4, 0.0, 0.0);
  in.z_d = 0.0;  // edge on the ground surface
  double sum2 = 0.0;
  int n = 0;
  for (int k = 0; k < 4000; ++k) {  // 20 s
    in.beta = beta;
    in.p_IV_I.x() += 0.4 * dt;
    const PositionControlOutput& o = c.step(in, dt);
    spool = o.u + (spool - o.u) * std::exp(-dt / lag);
    const double a = std::abs(spool);
    const double open = a <= v.deadband ? 0.0 : std::copysign(std::min(1.0, (a - v.deadband) / (1 - v.deadband)), spool);
    const double q = std::clamp(v.rated_flow * open, -v.max_flow, v.max_flow);
    const double ldot = q > 0.0 ? -q / (2 * v.annulus_area) : -q / (2 * v.piston_area);
    beta = std::clamp(beta + ldot / l.cylinder_length_dbeta(beta) * dt, l.beta_min, l.beta_max);
    if (k >= 1000) {  // after 5 s
      sum2 += o.error * o.error;
      ++n;
    }
  }
  const double rmse = std::sqrt(sum2 / n);
  RecordProperty("rmse_m", std::to_string(rmse));
  EXPECT_LT(rmse, 0.03);
  EXPECT_LT(std::abs(l.edge_I(beta, in.q_IV, in.p_IV_I).z()), 0.01);
}


// The spool lead: u = u_des + k (u_des − ŝ), ŝ the first-order spool prediction. From rest a
// request is doubled at first (k = 1) and the lead fades as the predicted spool arrives.
TEST(PositionController, SpoolLeadFadesAsThePredictedSpoolArrives) {
  PositionControlParams pp;
  pp.k_i = 0.0;
  pp.spool_lead = 1.0;
  BladePositionController c({}, {}, pp);
  PositionControlParams none = pp;
  none.spool_lead = 0.0;
  BladePositionController plain({}, {}, none);
  PositionControlInput in;
  in.p_IV_I = Eigen::Vector3d(0, 0, 1.8);
  in.beta = 0.05;
  in.z_d = c.linkage().edge_I(in.beta, in.q_IV, in.p_IV_I).z() + 0.01;  // 1 cm up
  const double dt = 0.005, lag = ValveModel{}.lag;
  const PositionControlOutput first = c.step(in, dt);
  const PositionControlOutput ref = plain.step(in, dt);
  EXPECT_GT(first.u_des, 0.1) << "past the deadband";
  EXPECT_DOUBLE_EQ(first.u_des, ref.u);
  EXPECT_NEAR(first.u, 2.0 * first.u_des, 1e-12);
  double s_hat = first.u * (1.0 - std::exp(-dt / lag));
  for (int k = 1; k < 200; ++k) {  // 1 s, the same request
    const PositionControlOutput& o = c.step(in, dt);
    EXPECT_NEAR(o.u, o.u_des + (o.u_des - s_hat), 1e-12) << k;
    s_hat = o.u + (s_hat - o.u) * std::exp(-dt / lag);
  }
  EXPECT_NEAR(c.step(in, dt).u, c.step(in, dt).u_des, 1e-3) << "steady: no lead left";
}

// Against the valve model (deadband behind an 80 ms spool lag) a reversal of the request gets
// through the deadband sooner with the lead: the flow turns round in fewer cycles.
TEST(PositionController, SpoolLeadTurnsTheFlowRoundSooner) {
  auto cycles_to_reverse = [](double lead) {
    PositionControlParams pp;
    pp.k_i = 0.0;
    pp.spool_lead = lead;
    const ValveModel v;
    BladePositionController c({}, v, pp);
    PositionControlInput in;
    in.p_IV_I = Eigen::Vector3d(0, 0, 1.8);
    in.beta = 0.05;
    const double z0 = c.linkage().edge_I(in.beta, in.q_IV, in.p_IV_I).z();
    double spool = 0.0;
    const double dt = 0.005;
    in.z_d = z0 - 0.01;  // lowering, held for 1 s
    for (int k = 0; k < 200; ++k) {
      const double u = c.step(in, dt).u;
      spool = u + (spool - u) * std::exp(-dt / v.lag);
    }
    EXPECT_LT(spool, -v.deadband);
    in.z_d = z0 + 0.01;  // now raising: count the cycles until the valve passes flow upwards
    for (int k = 0; k < 200; ++k) {
      const double u = c.step(in, dt).u;
      spool = u + (spool - u) * std::exp(-dt / v.lag);
      if (spool > v.deadband) return k + 1;
    }
    return 1000;
  };
  const int plain = cycles_to_reverse(0.0);
  const int lead = cycles_to_reverse(1.0);
  RecordProperty("cycles_plain", plain);
  RecordProperty("cycles_lead", lead);
  EXPECT_LT(plain, 1000);
  EXPECT_LT(lead, plain * 0.75) << plain << " vs " << lead;
}

}  // namespace
}  // namespace dozer::control
