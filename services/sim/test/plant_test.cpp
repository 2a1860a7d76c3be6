// Plant behaviour on hand-built scenarios (no files). Fixed seeds; expected values derived in
// the comments from the default machine (13.5 t: W = 132 435 N) and soil.
#include "dozer/sim/plant.hpp"

#include "dozer/sim/dig_driver.hpp"
#include "dozer/sim/models.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace dozer::sim {
namespace {

Scenario flat_scenario() {
  Scenario s;
  s.name = "test-flat";
  s.terrain.x_min = -8.0;
  s.terrain.x_max = 40.0;
  s.terrain.y_min = -4.0;
  s.terrain.y_max = 4.0;
  s.terrain.frozen_depth = {{0.0, 0.5}};
  s.driver.speed = 0.45;
  s.driver.start_delay = 0.5;
  s.driver.initial_beta = 0.2;  // blade well clear of the ground
  s.duration = 200.0;
  s.pass_length = 30.0;
  return s;
}

void run(Plant& p, double seconds) { p.step(seconds); }

TEST(Plant, LevelOnFlatGround) {
  MachineParams m;
  Plant p(m, flat_scenario(), 1);
  run(p, 20.0);
  const PlantState& s = p.state();
  EXPECT_GT(s.distance, 8.0);
  EXPECT_NEAR(s.pitch, 0.0, 1e-9);
  EXPECT_NEAR(s.roll, 0.0, 1e-9);
  EXPECT_NEAR(s.p_IV_I.z(), 1.8, 1e-9);  // V is 1.8 m above the contact plane
  EXPECT_NEAR(s.f_IV_V.z(), 9.81, 1e-6);
}

TEST(Plant, RampPitchesTheBodyByTheRampAngle) {
  MachineParams m;
  Scenario sc = flat_scenario();
  sc.terrain.profile_start = 6.0;
  sc.terrain.segments = {{30.0, -0.10}};  // a 10 % cut ramp down from x = 6 m
  Plant p(m, sc, 1);
  // The tracks' contact centre is 0.3 m behind V; the whole 2.5 m is on the ramp once
  // x_V − 0.3 − 1.25 > 6, i.e. x_V > 7.55. Drive until x_V ≈ 10 and let the body settle.
  while (p.state().p_IV_I.x() < 10.0) p.step(0.1);
  // pitch > 0 is nose down (rotation about y-left): atan(0.10) = 0.099669 rad.
  EXPECT_NEAR(p.state().pitch, std::atan(0.10), 2e-4);
  EXPECT_NEAR(p.state().roll, 0.0, 1e-9);
  // Grade now helps: the grade force is −W·sin(0.0997) = −13 170 N.
  EXPECT_NEAR(p.state().force_grade, -m.weight() * std::sin(std::atan(0.10)), 50.0);
}

TEST(Plant, SlipFollowsJanosiHanamotoForTheLoad) {
  // Load the tracks through rolling resistance only (blade up): in steady state each track
  // carries c_r·W/2 and the slip is −(K/L)·ln(1 − F/F_max), F_max = 45 098.3 N per track:
  //   c_r = 0.1 -> F =  6 621.8 N -> s = 0.0063518
  //   c_r = 0.3 -> F = 19 865.3 N -> s = 0.0232276
  //   c_r = 0.5 -> F = 33 108.8 N -> s = 0.0529924
  const double cr[] = {0.1, 0.3, 0.5};
  const double expected[] = {0.0063518, 0.0232276, 0.0529924};
  for (int i = 0; i < 3; ++i) {
    MachineParams m;
    Scenario sc = flat_scenario();
    sc.soil.rolling_resistance = cr[i];
    Plant p(m, sc, 1);
    run(p, 15.0);
    EXPECT_NEAR(p.state().slip[0], expected[i], 2e-5) << cr[i];
    EXPECT_NEAR(p.state().slip[1], expected[i], 2e-5) << cr[i];
    EXPECT_NEAR(p.state().traction_limit, 2.0 * 45098.3, 1.0);
  }
}

TEST(Plant, FullSlipWhenDemandExceedsTraction) {
  // Resistance 0.8 W > traction 0.681 W: the machine stops while the tracks turn.
  MachineParams m;
  Scenario sc = flat_scenario();
  sc.soil.rolling_resistance = 0.8;
  Plant p(m, sc, 1);
  run(p, 10.0);
  const double d = p.state().distance;
  run(p, 5.0);
  EXPECT_NEAR(p.state().distance, d, 1e-9);
  EXPECT_DOUBLE_EQ(p.state().slip[0], 1.0);
  EXPECT_DOUBLE_EQ(p.state().slip[1], 1.0);
  EXPECT_NEAR(p.state().track_speed[0], 0.45, 1e-6);
  EXPECT_GT(p.state().wheel_rpm[0], 10.0);  // 0.45 / 0.33 rad/s = 13.02 rev/min
  // The tracks deliver all the soil can give.
  EXPECT_NEAR(p.state().load_force, p.state().traction_limit, 1.0);
}

TEST(Plant, HstPressureIsEq12Inverted) {
  MachineParams m;
  Scenario sc = flat_scenario();
  sc.soil.rolling_resistance = 0.3;
  Plant p(m, sc, 1);
  run(p, 15.0);
  const PlantState& s = p.state();
  // eq. 12 on each motor's pressure gives back the true track forces, and their sum is the
  // external load in steady state: 0.3·W = 39 730.5 N.
  const double f_eq12 = eq12_force(std::abs(s.hst_pressure[0]), m.hst, m.track.wheel_radius) +
                        eq12_force(std::abs(s.hst_pressure[1]), m.hst, m.track.wheel_radius);
  EXPECT_NEAR(f_eq12, s.load_force, 1.0);
  EXPECT_NEAR(f_eq12, 0.3 * m.weight(), 5.0);
  // 19 865 N per track / 1.95230e-3 m² = 10.175 MPa
  EXPECT_NEAR(s.hst_pressure_mean, 10.175e6, 0.01e6);
}

TEST(Plant, SteeringRaisesTheMeasuredLoadUntilItEnds) {
  MachineParams m;
  Scenario sc = flat_scenario();
  sc.driver.steering = {{6.0, 2.0, 0.03}};
  Plant p(m, sc, 1);
  while (p.state().distance < 5.5) p.step(0.01);
  const double before = p.state().hst_pressure_mean;
  double peak = 0.0;
  while (p.state().distance < 8.0) {
    p.step(0.01);
    peak = std::max(peak, p.state().hst_pressure_mean);
  }
  while (p.state().distance < 11.0) p.step(0.01);
  const double after = p.state().hst_pressure_mean;
  // Δv = 0.03 m/s gives w ≈ 0.013 rad/s, M_r = 0.25·mu_t·W·L/4 ≈ 10.6 kN·m, and the outer track
  // pushes M_r/B ≈ 5.6 kN more while the inner one brakes: the mean |Δp| rises by ≈ 40 %.
  EXPECT_GT(peak, 1.3 * before);
  EXPECT_NEAR(after, before, 0.02 * before);
  EXPECT_GT(p.state().yaw, 0.01);  // v_R > v_L turns left
}

TEST(Plant, EdgeNeverEntersTheFrozenLayer) {
  MachineParams m;
  Scenario sc = flat_scenario();
  sc.terrain.frozen_depth = {{0.0, 0.10}};
  sc.terrain.roughness = 0.01;
  sc.driver.initial_beta = 0.0;
  sc.driver.open_loop_valve = {{1.0, -1.0}};  // keep pushing the blade down
  Plant p(m, sc, 7);
  bool contact = false;
  double worst = -1.0;
  for (int k = 0; k < 3000; ++k) {
    p.step(0.005);
    const PlantState& s = p.state();
    const Eigen::Vector3d left = s.q_IE.toRotationMatrix().col(1);
    for (double y : {-1.6, 0.0, 1.6}) {
      const Eigen::Vector3d e = s.p_IE_I + y * left;
      worst = std::max(worst, p.terrain().frozen_height(e.x(), e.y()) - e.z());
    }
    contact = contact || s.frozen_contact;
  }
  EXPECT_LT(worst, 1e-4);
  EXPECT_TRUE(contact);
  // Wedged on frozen ground: resistance jumps and the tracks slip fully (Fig. 6 episode).
  EXPECT_DOUBLE_EQ(p.state().slip[0], 1.0);
  // And no soil was cut below the frozen top anywhere.
  const Terrain& t = p.terrain();
  for (int iy = 0; iy < t.ny(); iy += 3) {
    for (int ix = 0; ix < t.nx(); ix += 3) {
      ASSERT_GE(t.surface_at({ix, iy}), t.frozen_at({ix, iy}) - 1e-12);
    }
  }
}

TEST(Plant, ValveTimeoutReturnsToNeutral) {
  MachineParams m;
  Plant p(m, flat_scenario(), 1);
  p.set_valve_command(1.0, 0.0);  // one command, then silence
  p.step(0.05);
  EXPECT_FALSE(p.state().valve_timed_out);
  EXPECT_GT(p.state().beta_rate, 0.0);
  p.step(0.5);  // timeout 0.1 s, then the spool decays with 0.08 s lag into the deadband
  EXPECT_TRUE(p.state().valve_timed_out);
  EXPECT_EQ(p.state().spool_command, 0.0);
  const double beta = p.state().beta;
  p.step(1.0);
  EXPECT_DOUBLE_EQ(p.state().beta, beta);
}

TEST(Plant, ValveIsTimedOutUntilTheFirstCommand) {
  // No command yet (kNever): the age is +∞, so the valve is neutral from the first step on.
  MachineParams m;
  Plant p(m, flat_scenario(), 1);
  p.step(0.01);
  EXPECT_TRUE(p.state().valve_timed_out);
  EXPECT_EQ(p.state().spool_command, 0.0);
  p.set_valve_command(0.5, p.state().t);
  p.step(0.01);
  EXPECT_FALSE(p.state().valve_timed_out);
  EXPECT_EQ(p.state().spool_command, 0.5);
}

TEST(Plant, ValveDeadbandAndSaturatedSpeed) {
  MachineParams m;
  Plant p(m, flat_scenario(), 1);
  const double beta0 = p.state().beta;
  for (int k = 0; k < 500; ++k) {
    p.set_valve_command(0.08, p.state().t);  // inside the 0.1 deadband
    p.step(0.002);
  }
  EXPECT_DOUBLE_EQ(p.state().beta, beta0);
  for (int k = 0; k < 200; ++k) {
    p.set_valve_command(1.0, p.state().t);
    p.step(0.002);
  }
  // Full raise: pump-limited 100 L/min through 2 annuli -> the rod retracts at 0.18939 m/s.
  EXPECT_NEAR(p.state().cylinder_speed, -0.18939, 1e-4);
}

TEST(Plant, DeterministicForASeed) {
  MachineParams m;
  Scenario sc = flat_scenario();
  sc.terrain.roughness = 0.02;
  sc.driver.initial_beta = 0.0;
  sc.driver.open_loop_valve = {{1.0, -0.4}, {2.0, 0.0}};
  Plant a(m, sc, 11);
  Plant b(m, sc, 11);
  Plant c(m, sc, 12);
  run(a, 12.0);
  run(b, 12.0);
  run(c, 12.0);
  EXPECT_EQ(a.state().p_IV_I, b.state().p_IV_I);
  EXPECT_EQ(a.state().pile_volume, b.state().pile_volume);
  EXPECT_EQ(a.state().hst_pressure[0], b.state().hst_pressure[0]);
  EXPECT_NE(a.terrain().surface_height(5.0, 0.0), c.terrain().surface_height(5.0, 0.0));
}

TEST(Plant, SoilVolumeConservedOverAFullPass) {
  // Dig 6 cm, carry until the pile spills to the sides, then lift so the pile leaks behind.
  MachineParams m;
  Scenario sc = flat_scenario();
  sc.terrain.roughness = 0.01;
  sc.driver.initial_beta = 0.0;
  m.blade.capacity = 1.5;  // a small blade, so that the pile spills within the pass
  Plant p(m, sc, 3);
  const DigDriver dig{0.08, 20.0, 0.3, 3.0};
  const double v0 = p.total_bank_volume();
  while (!p.finished()) {
    dig.apply(p);
    p.step(0.005);
  }
  const PlantState& s = p.state();
  EXPECT_GT(s.cut_bank_volume, 2.0);
  EXPECT_GT(s.spilled_loose_volume, 0.1);
  EXPECT_GT(s.leaked_loose_volume, 0.1);
  EXPECT_NEAR((p.total_bank_volume() - v0) / v0, 0.0, 0.01);
  // And to round-off in fact: the model moves soil, it never creates or destroys it.
  EXPECT_NEAR(p.total_bank_volume(), v0, 1e-6 * v0);
  EXPECT_GT(p.soil_moved_bank(), 1.0);
}

TEST(Plant, RejectsInvalidParameters) {
  MachineParams m;
  m.track.gauge = -1.0;
  EXPECT_THROW(Plant(m, flat_scenario(), 1), std::invalid_argument);
  Scenario sc = flat_scenario();
  sc.soil.swell = 0.5;
  EXPECT_THROW(Plant(MachineParams{}, sc, 1), std::invalid_argument);
}

}  // namespace
}  // namespace dozer::sim
