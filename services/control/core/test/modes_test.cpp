#include "dozer/control/modes.hpp"

#include <gtest/gtest.h>

#include <limits>

namespace dozer::control {
namespace {

constexpr double kDt = 0.005;

ModeInputs healthy() {
  ModeInputs in;
  in.age_imu = 0.005;
  in.age_can = 0.01;
  in.age_path = 0.3;
  in.path_valid = true;
  in.localization = LocStatus::kOk;
  in.sensors.f_V = Eigen::Vector3d(0, 0, 9.81);
  in.sensors.beta = 0.1;
  in.age_operator = 0.05;  // the HMI's heartbeat: 10 Hz
  return in;
}

// The operator presses engage: the level and a new edge (control_intake::OperatorGate counts them).
void press(ModeInputs& in) {
  in.engage = true;
  ++in.engage_edges;
}

class ModesTest : public ::testing::Test {
 protected:
  const ModeOutputs& step(const ModeInputs& in, int n = 1) {
    for (int i = 0; i < n - 1; ++i) logic.step(in, kDt);
    return logic.step(in, kDt);
  }
  // OFF → STANDBY → AUTO_LOADING.
  void engage() {
    ModeInputs in = healthy();
    ASSERT_EQ(step(in).mode, Mode::kStandby);
    press(in);
    const ModeOutputs& o = step(in);
    ASSERT_EQ(o.mode, Mode::kAutoLoading);
    ASSERT_TRUE(o.engaged_now);
  }
  ModeLogic logic;
};

TEST_F(ModesTest, OffUntilSensorsAliveThenStandbyNeutral) {
  ModeInputs in;  // nothing received yet
  const ModeOutputs& o = step(in, 10);
  EXPECT_EQ(o.mode, Mode::kOff);
  EXPECT_FALSE(o.send_valve) << "OFF sends no valve frames";
  const ModeOutputs& s = step(healthy());
  EXPECT_EQ(s.mode, Mode::kStandby);
  EXPECT_TRUE(s.send_valve);
  EXPECT_FALSE(s.auto_active) << "STANDBY: valve neutral";
}

TEST_F(ModesTest, EngageNeedsGoodLocalization) {
  ModeInputs in = healthy();
  step(in);
  press(in);
  in.localization = LocStatus::kConverging;
  EXPECT_EQ(step(in).mode, Mode::kStandby);
  in.localization = LocStatus::kOk;
  EXPECT_EQ(step(in).mode, Mode::kAutoLoading);
}

TEST_F(ModesTest, LoadingToCarryingOnBladeLaw) {
  engage();
  ModeInputs in = healthy();
  in.engage = true;
  in.carrying = true;
  EXPECT_EQ(step(in).mode, Mode::kAutoCarrying);
}

TEST_F(ModesTest, JoystickDisengagesAtOnceAndDisarms) {
  engage();
  ModeInputs in = healthy();
  in.engage = true;
  in.sensors.joystick = 0.3;
  const ModeOutputs& o = step(in);
  EXPECT_EQ(o.mode, Mode::kStandby);
  EXPECT_TRUE(o.disengaged_now);
  EXPECT_TRUE(o.fault_flags & fault::kOperatorOverride);
  // Joystick released but engage still on: stays in STANDBY until the operator re-engages.
  in.sensors.joystick = 0.0;
  EXPECT_EQ(step(in, 20).mode, Mode::kStandby);
  in.engage = false;
  step(in);
  press(in);
  EXPECT_EQ(step(in).mode, Mode::kAutoLoading);
}

TEST_F(ModesTest, DisengageReturnsToStandby) {
  engage();
  ModeInputs in = healthy();
  in.engage = false;
  EXPECT_EQ(step(in).mode, Mode::kStandby);
}

TEST_F(ModesTest, StaleImuFaults) {
  engage();
  ModeInputs in = healthy();
  in.engage = true;
  in.age_imu = 0.06;
  const ModeOutputs& o = step(in);
  EXPECT_EQ(o.mode, Mode::kFault);
  EXPECT_FALSE(o.auto_active) << "FAULT: valve neutral";
  EXPECT_TRUE(o.send_valve);
  EXPECT_TRUE(o.fault_flags & fault::kStaleLocalization);
}

TEST_F(ModesTest, FailedLocalizationFaults) {
  engage();
  ModeInputs in = healthy();
  in.engage = true;
  in.localization = LocStatus::kFailed;
  EXPECT_EQ(step(in).mode, Mode::kFault);
}

TEST_F(ModesTest, LongDeadReckoningFaults) {
  engage();
  ModeInputs in = healthy();
  in.engage = true;
  in.localization = LocStatus::kDeadReckoning;
  EXPECT_EQ(step(in, 2300).mode, Mode::kAutoLoading) << "11.5 s without GNSS is tolerated";
  EXPECT_EQ(step(in, 200).mode, Mode::kFault) << "after 12 s it is not";
}

// The edge height bound (docs/control.md "The edge height bound"): off by default.
TEST_F(ModesTest, EdgeBoundIsOffByDefault) {
  EXPECT_DOUBLE_EQ(ModeParams{}.edge_sigmas, 0.0);
  engage();
  ModeInputs in = healthy();
  in.engage = true;
  in.localization = LocStatus::kDeadReckoning;
  in.edge_sigma_z = 1.0;
  const ModeOutputs& o = step(in, 200);
  EXPECT_EQ(o.mode, Mode::kAutoLoading);
  EXPECT_EQ(o.fault_flags & fault::kEdgeUncertain, 0u);
}

// On (edge_sigmas 2): 2 × 1σ against 5 cm.
ModeParams edge_bound_on() {
  ModeParams p;
  p.edge_sigmas = 2.0;
  return p;
}

TEST_F(ModesTest, EdgeUncertaintyLeavesAutoForStandbyWithTheReason) {
  logic = ModeLogic(edge_bound_on());
  engage();
  ModeInputs in = healthy();
  in.engage = true;
  in.localization = LocStatus::kDeadReckoning;
  // The σ of a dead-reckoned edge grows; 2 × 0.0249 = 0.0498 m is still inside.
  for (double sigma = 0.010; sigma <= 0.0249; sigma += 0.0005) {
    in.edge_sigma_z = sigma;
    const ModeOutputs& o = step(in);
    ASSERT_EQ(o.mode, Mode::kAutoLoading) << "σ " << sigma;
    ASSERT_EQ(o.fault_flags & fault::kEdgeUncertain, 0u) << "σ " << sigma;
  }
  in.edge_sigma_z = 0.0251;  // 2σ = 0.0502 m > 0.05 m
  const ModeOutputs& o = step(in);
  EXPECT_EQ(o.mode, Mode::kStandby) << "leaves AUTO, not a FAULT: the blade holds";
  EXPECT_TRUE(o.disengaged_now);
  EXPECT_FALSE(o.auto_active);
  EXPECT_NE(o.fault_flags & fault::kEdgeUncertain, 0u) << "and says why";
  EXPECT_EQ(o.fault_flags & fault::kStaleLocalization, 0u);
  // A fix comes back: the σ falls and the condition clears, but the flag stays latched and
  // nothing engages by itself (the operator's level is still on, no new edge).
  in.localization = LocStatus::kOk;
  in.edge_sigma_z = 0.01;
  const ModeOutputs& back = step(in, 100);
  EXPECT_EQ(back.mode, Mode::kStandby);
  EXPECT_NE(back.fault_flags & fault::kEdgeUncertain, 0u) << "latched until the next engage";
  press(in);
  const ModeOutputs& re = step(in);
  EXPECT_EQ(re.mode, Mode::kAutoLoading) << "a fresh edge engages once the bound is inside";
  EXPECT_EQ(re.fault_flags & fault::kEdgeUncertain, 0u);
}

TEST_F(ModesTest, NoEngageWhileTheEdgeIsUncertain) {
  logic = ModeLogic(edge_bound_on());
  ModeInputs in = healthy();
  in.edge_sigma_z = 0.03;
  ASSERT_EQ(step(in).mode, Mode::kStandby);
  press(in);
  const ModeOutputs& o = step(in, 10);
  EXPECT_EQ(o.mode, Mode::kStandby);
  EXPECT_NE(o.fault_flags & fault::kEdgeUncertain, 0u);
  EXPECT_TRUE(o.armed) << "the edge waits while the operator keeps engage on";
  in.edge_sigma_z = 0.01;
  EXPECT_EQ(step(in).mode, Mode::kAutoLoading);
  in.edge_sigma_z = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(step(in).mode, Mode::kStandby) << "a NaN σ is uncertain, never certain";
}

TEST_F(ModesTest, EdgeBoundFollowsItsParameters) {
  ModeParams p;
  p.max_edge_error = 0.10;
  p.edge_sigmas = 3.0;
  logic = ModeLogic(p);
  engage();
  ModeInputs in = healthy();
  in.engage = true;
  in.edge_sigma_z = 0.033;  // 3σ = 0.099 m
  EXPECT_EQ(step(in).mode, Mode::kAutoLoading);
  in.edge_sigma_z = 0.034;  // 3σ = 0.102 m
  EXPECT_EQ(step(in).mode, Mode::kStandby);
}

TEST_F(ModesTest, MaxDeadReckoningStaysTheOuterLimit) {
  logic = ModeLogic(edge_bound_on());
  engage();
  ModeInputs in = healthy();
  in.engage = true;
  in.localization = LocStatus::kDeadReckoning;
  in.edge_sigma_z = 0.005;  // however certain the filter claims to be
  EXPECT_EQ(step(in, 2300).mode, Mode::kAutoLoading);
  const ModeOutputs& o = step(in, 200);
  EXPECT_EQ(o.mode, Mode::kFault);
  EXPECT_NE(o.fault_flags & fault::kStaleLocalization, 0u);
}

TEST_F(ModesTest, StaleCanFaults) {
  engage();
  ModeInputs in = healthy();
  in.engage = true;
  in.age_can = 0.11;
  const ModeOutputs& o = step(in);
  EXPECT_EQ(o.mode, Mode::kFault);
  EXPECT_TRUE(o.fault_flags & fault::kStaleCan);
}

// The intake's sensor faults (a stale signal, a stale joystick, the valve driver's feedback)
// trip FAULT in the cycle they arrive, with the valve neutral in that cycle; a stale joystick
// also keeps OFF from reaching STANDBY.
TEST_F(ModesTest, IntakeSensorFaultsTripInTheSameCycle) {
  for (const std::uint32_t f : {fault::kStaleLocalization, fault::kStaleCan, fault::kStaleJoystick,
                                fault::kValveFeedback}) {
    SCOPED_TRACE(f);
    logic = ModeLogic{};
    engage();
    ModeInputs in = healthy();
    in.engage = true;
    in.sensor_faults = f;
    const ModeOutputs& o = step(in);
    EXPECT_EQ(o.mode, Mode::kFault);
    EXPECT_FALSE(o.auto_active);
    EXPECT_TRUE(o.disengaged_now);
    EXPECT_NE(o.fault_flags & f, 0u);
  }
  logic = ModeLogic{};
  ModeInputs in = healthy();
  in.sensor_faults = fault::kStaleJoystick;
  EXPECT_EQ(step(in, 10).mode, Mode::kOff);
  in.sensor_faults = 0;
  EXPECT_EQ(step(in).mode, Mode::kStandby);
}

TEST_F(ModesTest, ImplausibleValuesFault) {
  const auto trips = [](auto mutate) {
    ModeLogic fresh;
    ModeInputs in = healthy();
    fresh.step(in, kDt);
    press(in);
    fresh.step(in, kDt);
    mutate(in);
    const ModeOutputs& o = fresh.step(in, kDt);
    return o.mode == Mode::kFault && (o.fault_flags & fault::kImplausibleInput);
  };
  EXPECT_TRUE(trips([](ModeInputs& in) { in.sensors.beta = std::numeric_limits<double>::quiet_NaN(); }));
  EXPECT_TRUE(trips([](ModeInputs& in) { in.sensors.dp_left = 80e6; }));
  EXPECT_TRUE(trips([](ModeInputs& in) { in.sensors.beta = 0.6; }));            // beyond limits
  // A new lift-joint reading 10 ms after the previous one (beta was 0.1 rad): 0.05 rad is 5 rad/s.
  EXPECT_TRUE(trips([](ModeInputs& in) { in.sensors.beta = 0.15; in.sensors.t_beta = 0.01; }));
  EXPECT_TRUE(trips([](ModeInputs& in) { in.sensors.omega_right = -30.0; }));
  EXPECT_TRUE(trips([](ModeInputs& in) { in.sensors.f_V.x() = std::numeric_limits<double>::infinity(); }));
  EXPECT_FALSE(trips([](ModeInputs& in) { in.sensors.beta = 0.102; }));         // same reading held
  // 5 mrad of sensor noise between readings 10 ms apart is not a 1 rad/s motion.
  EXPECT_FALSE(trips([](ModeInputs& in) { in.sensors.beta = 0.105; in.sensors.t_beta = 0.01; }));
}

TEST_F(ModesTest, StalePathDropsFeedforwardOnly) {
  engage();
  ModeInputs in = healthy();
  in.engage = true;
  in.age_path = 2.0;
  const ModeOutputs& o = step(in);
  EXPECT_EQ(o.mode, Mode::kAutoLoading);
  EXPECT_FALSE(o.feedforward_allowed);
  EXPECT_TRUE(o.fault_flags & fault::kStalePath);
  in.age_path = 0.2;
  in.path_valid = false;
  EXPECT_FALSE(step(in).feedforward_allowed);
  in.path_valid = true;
  in.path_rejected = true;
  const ModeOutputs& r = step(in);
  EXPECT_FALSE(r.feedforward_allowed);
  EXPECT_TRUE(r.fault_flags & fault::kPathRejected);
  in.path_rejected = false;
  EXPECT_TRUE(step(in).feedforward_allowed);
}

TEST_F(ModesTest, FaultClearsOnlyAfterDisengageAndQuiet) {
  engage();
  ModeInputs in = healthy();
  in.engage = true;
  in.age_can = 1.0;
  ASSERT_EQ(step(in).mode, Mode::kFault);
  in.age_can = 0.01;
  EXPECT_EQ(step(in, 200).mode, Mode::kFault) << "engage still requested: stays latched";
  in.engage = false;
  EXPECT_EQ(step(in, 50).mode, Mode::kFault) << "0.25 s quiet is not enough";
  EXPECT_EQ(step(in, 60).mode, Mode::kStandby);
  in.engage = true;
  EXPECT_EQ(step(in).mode, Mode::kStandby) << "the engage level from before the fault is no edge";
  in.engage = false;
  step(in);
  press(in);
  EXPECT_EQ(step(in).mode, Mode::kAutoLoading);
}

// Engage is an edge, not a level: the state starts disarmed, so an engage level that was there
// before the start (the transient-local OperatorCommand of a previous run) never engages.
TEST_F(ModesTest, EngageLevelWithoutFreshEdgeNeverEngages) {
  ModeInputs in = healthy();
  in.engage = true;  // engage_edges 0: the intake saw no false → true change
  EXPECT_EQ(step(in, 400).mode, Mode::kStandby);
  EXPECT_FALSE(logic.output().armed);
  press(in);
  EXPECT_TRUE(step(in).engaged_now);
}

TEST_F(ModesTest, AfterDisengageOnlyANewEdgeReengages) {
  engage();
  ModeInputs in = healthy();
  in.engage_edges = 1;
  in.engage = false;
  EXPECT_EQ(step(in).mode, Mode::kStandby);
  in.engage = true;  // level back on, no new edge (e.g. the disengage came from another writer)
  EXPECT_EQ(step(in, 100).mode, Mode::kStandby);
  press(in);
  EXPECT_EQ(step(in).mode, Mode::kAutoLoading);
}

TEST_F(ModesTest, EdgeWhileOffOrHeldJoystickIsDropped) {
  ModeInputs in;  // OFF: no sensors
  press(in);
  in.age_operator = 0.05;
  step(in, 5);
  ModeInputs h = healthy();
  h.engage = true;
  h.engage_edges = in.engage_edges;
  EXPECT_EQ(step(h, 50).mode, Mode::kStandby) << "an engage pressed while OFF is not taken later";
  h.sensors.joystick = 0.5;
  press(h);
  EXPECT_EQ(step(h).mode, Mode::kStandby) << "joystick on the blade: no engage";
  h.sensors.joystick = 0.0;
  EXPECT_EQ(step(h, 20).mode, Mode::kStandby) << "the edge pressed with the joystick held is gone";
}

TEST_F(ModesTest, DisengageAndJoystickWinInTheSameCycle) {
  engage();
  ModeInputs in = healthy();
  in.engage_edges = 1;
  in.engage = false;
  const ModeOutputs& d = step(in);
  EXPECT_EQ(d.mode, Mode::kStandby);
  EXPECT_TRUE(d.disengaged_now);
  EXPECT_FALSE(d.auto_active);
  press(in);
  ASSERT_EQ(step(in).mode, Mode::kAutoLoading);
  press(in);  // a new edge in the same cycle as the joystick: the joystick wins
  in.sensors.joystick = -0.4;
  const ModeOutputs& j = step(in);
  EXPECT_EQ(j.mode, Mode::kStandby);
  EXPECT_FALSE(j.auto_active);
  EXPECT_TRUE(j.fault_flags & fault::kOperatorOverride);
}

// The HMI's heartbeat stops while engaged: FAULT (blade held) once the newest command is older
// than operator_timeout; when it is back and still says engage, FAULT stays; a disengage, the
// quiet time and a new edge are needed.
TEST_F(ModesTest, OperatorLostInAutoFaultsUntilBackDisengagedAndReengaged) {
  engage();
  ModeInputs in = healthy();
  in.engage = true;
  in.engage_edges = 1;
  in.age_operator = 0.49;
  EXPECT_EQ(step(in).mode, Mode::kAutoLoading);
  in.age_operator = 0.51;
  const ModeOutputs& o = step(in);
  EXPECT_EQ(o.mode, Mode::kFault);
  EXPECT_TRUE(o.disengaged_now);
  EXPECT_FALSE(o.auto_active) << "valve neutral";
  EXPECT_TRUE(o.fault_flags & fault::kOperatorLost);
  in.age_operator = 5.0;
  EXPECT_EQ(step(in, 400).mode, Mode::kFault) << "stays while the operator is lost";
  EXPECT_TRUE(logic.output().fault_flags & fault::kOperatorLost);
  in.age_operator = 0.05;  // back, still saying engage
  EXPECT_EQ(step(in, 400).mode, Mode::kFault);
  in.engage = false;
  EXPECT_EQ(step(in, 110).mode, Mode::kStandby);
  press(in);
  EXPECT_EQ(step(in).mode, Mode::kAutoLoading);
}

TEST_F(ModesTest, StaleOrFutureOperatorCannotEngage) {
  ModeInputs in = healthy();
  step(in);
  in.age_operator = 0.6;
  press(in);
  EXPECT_EQ(step(in, 10).mode, Mode::kStandby);
  EXPECT_FALSE(logic.output().armed) << "a stale operator's edge is dropped";
  in.age_operator = -0.5;  // stamped 0.5 s ahead of the loop's clock
  press(in);
  EXPECT_EQ(step(in, 10).mode, Mode::kStandby);
  in.age_operator = std::numeric_limits<double>::quiet_NaN();
  press(in);
  EXPECT_EQ(step(in, 10).mode, Mode::kStandby);
  in.age_operator = ModeInputs::kNoSample;
  press(in);
  EXPECT_EQ(step(in, 10).mode, Mode::kStandby);
}

TEST_F(ModesTest, TripNonFiniteFaultsInAutoAndFlagsElsewhere) {
  ModeInputs in = healthy();
  step(in);
  const ModeOutputs& s = logic.trip(fault::kNonFinite);
  EXPECT_EQ(s.mode, Mode::kStandby);
  EXPECT_TRUE(s.fault_flags & fault::kNonFinite);
  press(in);
  ASSERT_EQ(step(in).mode, Mode::kAutoLoading);
  const ModeOutputs& t = logic.trip(fault::kNonFinite);
  EXPECT_EQ(t.mode, Mode::kFault);
  EXPECT_FALSE(t.auto_active);
  EXPECT_TRUE(t.disengaged_now);
  EXPECT_TRUE(t.fault_flags & fault::kNonFinite);
  EXPECT_EQ(step(in).mode, Mode::kFault) << "latched";
  EXPECT_TRUE(logic.output().fault_flags & fault::kNonFinite);
  in.engage = false;
  EXPECT_EQ(step(in, 110).mode, Mode::kStandby);
}

}  // namespace
}  // namespace dozer::control
