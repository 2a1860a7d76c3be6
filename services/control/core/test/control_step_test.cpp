// The composed control step: start-up to AUTO on synthetic sensors, the operator override, and
// the real-time contract (10 000 cycles after start-up allocate nothing).
#include "dozer/control/control_step.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "dozer/rt/alloc_hook.hpp"
#include "synthetic.hpp"

namespace dozer::control {
namespace {

constexpr double kDt = 0.005;

// Synthetic machine: the EKF test trajectory, a lift joint driven by the simulator's valve
// model, HST pressure for a given c_L, sprockets turning 5 % faster than the ground.
class Rig {
 public:
  explicit Rig(unsigned seed) : sim_({}, seed) {
    const spline::Segment flat{0.0, 0.0, 0.0, 0.0, 0.0};
    curve_.assign(&flat, 1, 200.0);
  }

  ControlInputs next(double c_L, double joystick = 0.0) {
    ControlInputs in;
    t_ += kDt;
    in.t = t_;
    in.imu[0] = {t_, sim_.step(kDt)};
    in.imu_count = 1;
    if (++cycle_ % 20 == 0) {
      in.gnss_new = true;
      in.gnss = sim_.gnss(LocalizationParams{}.r_VA_V, 0.015);
      if (rtk_float) in.gnss.quality = FixQuality::kRtkFloat;  // not fused (use_float false)
      in.heading_new = true;
      in.heading = sim_.heading(0.003);
    }
    // Lift joint: the valve model of services/sim (deadband, lag, flow limit).
    const ValveModel v;
    const LinkageModel l;
    spool_ = valve_ + (spool_ - valve_) * std::exp(-kDt / 0.08);
    const double a = std::abs(spool_);
    const double open = a <= v.deadband ? 0.0 : std::copysign(std::min(1.0, (a - v.deadband) / (1 - v.deadband)), spool_);
    const double q = std::clamp(v.rated_flow * open, -v.max_flow, v.max_flow);
    const double ldot = q > 0.0 ? -q / (2 * v.annulus_area) : -q / (2 * v.piston_area);
    const double beta_rate = ldot / l.cylinder_length_dbeta(beta_);
    beta_ = std::clamp(beta_ + beta_rate * kDt, l.beta_min, l.beta_max);
    in.can.t_lift = in.can.t_hst = in.can.t_rpm = t_;
    in.can.beta = beta_;
    in.can.beta_rate = beta_rate;
    const double dp = c_L * DriveParams{}.weight() / (2.0 * eq12_force(1.0, {}));
    in.can.dp_left = in.can.dp_right = dp;
    // Sprockets 5 % faster than each track's ground speed (slip 0.048), yaw rate included.
    const double u = sim_.speed(sim_.t()), half = 0.5 * DriveParams{}.gauge, r = DriveParams{}.wheel_radius;
    in.can.omega_left = (u - sim_.omega(sim_.t()).z() * half) * 1.05 / r;
    in.can.omega_right = (u + sim_.omega(sim_.t()).z() * half) * 1.05 / r;
    in.can.joystick = joystick;
    // The operator station: a heartbeat every cycle; setting engage is a fresh edge.
    if (engage && !engaged_) ++edges_;
    engaged_ = engage;
    in.op.engage = engage;
    in.op.engage_edges = edges_;
    in.op.t_stamp = t_;
    in.op.c_Ld = 0.55;
    in.path.view.curve = &curve_;
    in.path.view.start_I = sim_.truth().p_IV_I.head<2>();
    in.path.view.t_fit = std::floor(t_);  // refitted every second
    in.path.valid = true;
    return in;
  }
  void apply(const ControlOutputs& o) { valve_ = o.send_valve ? o.valve : 0.0; }
  const test::Synthetic& sim() const { return sim_; }
  // The path the next inputs carry (z_G(s) [m] over 200 m).
  void set_path(const spline::Segment& s) { curve_.assign(&s, 1, 200.0); }

  bool engage = false;
  bool rtk_float = false;  // GGA quality 5 instead of 4

 private:
  test::Synthetic sim_;
  spline::PiecewiseCubic curve_;
  double t_ = 0.0;
  long cycle_ = 0;
  double beta_ = 0.1, spool_ = 0.0, valve_ = 0.0;
  bool engaged_ = false;
  std::uint64_t edges_ = 0;
};

// Start-up (400 cycles: the EKF converges), then engage and 3 s in AUTO at c_L 0.3.
void start_engaged(Rig& rig, ControlStep& step) {
  for (int k = 0; k < 400; ++k) rig.apply(step.step(rig.next(0.3)));
  rig.engage = true;
  for (int k = 0; k < 600; ++k) rig.apply(step.step(rig.next(0.3)));
}

TEST(ControlStep, StartsUpEngagesAndOverrideNeutralizesAtOnce) {
  Rig rig(21);
  ControlStep step;
  for (int k = 0; k < 400; ++k) rig.apply(step.step(rig.next(0.2)));  // 2 s
  EXPECT_EQ(step.output().mode, Mode::kStandby);
  EXPECT_EQ(step.output().localization, LocStatus::kOk);
  EXPECT_DOUBLE_EQ(step.output().valve, 0.0);
  rig.engage = true;
  for (int k = 0; k < 400; ++k) rig.apply(step.step(rig.next(0.2)));
  EXPECT_EQ(step.output().mode, Mode::kAutoLoading);
  EXPECT_EQ(step.output().subtask, Subtask::kLoading);
  EXPECT_LT(step.output().zdot_d, 0.0) << "loading digs";
  EXPECT_NE(step.output().valve, 0.0);
  EXPECT_TRUE(step.output().feedforward_active);
  // The load reaches the target: carrying.
  for (int k = 0; k < 200; ++k) rig.apply(step.step(rig.next(0.65)));
  EXPECT_EQ(step.output().mode, Mode::kAutoCarrying);
  EXPECT_GT(step.output().zdot_d, 0.0) << "over target: the blade rises";
  // Operator grabs the joystick: neutral in the same cycle.
  const ControlOutputs& o = step.step(rig.next(0.65, 0.5));
  EXPECT_EQ(o.mode, Mode::kStandby);
  EXPECT_DOUBLE_EQ(o.valve, 0.0);
  EXPECT_TRUE(o.fault_flags & fault::kOperatorOverride);
}

// A nominal path whose coefficients overflow (1.7e308) makes z_G and ∂z_G/∂s non-finite: in
// AUTO that is a FAULT (FAULT_NONFINITE) with the valve neutral in the same cycle — never a
// valve command of 0 while the mode says AUTO; a fresh engage is needed afterwards.
TEST(ControlStep, NonFiniteReferenceIsAFaultWithValveNeutral) {
  Rig rig(23);
  ControlStep step;
  for (int k = 0; k < 400; ++k) rig.apply(step.step(rig.next(0.2)));
  rig.engage = true;
  for (int k = 0; k < 400; ++k) rig.apply(step.step(rig.next(0.2)));
  ASSERT_EQ(step.output().mode, Mode::kAutoLoading);
  ASSERT_TRUE(step.output().feedforward_active);
  rig.set_path(spline::Segment{0.0, 0.0, 1.7e308, 1.7e308, 1.7e308});
  bool tripped = false;
  for (int k = 0; k < 20 && !tripped; ++k) {
    const ControlOutputs& o = step.step(rig.next(0.2));
    rig.apply(o);
    if (o.mode == Mode::kAutoLoading || o.mode == Mode::kAutoCarrying) {
      EXPECT_TRUE(std::isfinite(o.valve)) << "AUTO with a non-finite valve command";
      continue;
    }
    tripped = true;
    EXPECT_EQ(o.mode, Mode::kFault);
    EXPECT_TRUE(o.fault_flags & fault::kNonFinite);
    EXPECT_DOUBLE_EQ(o.valve, 0.0);
    EXPECT_TRUE(o.send_valve);
  }
  ASSERT_TRUE(tripped) << "20 cycles of a non-finite reference without a fault";
  const spline::Segment flat{0.0, 0.0, 0.0, 0.0, 0.0};
  rig.set_path(flat);
  for (int k = 0; k < 200; ++k) rig.apply(step.step(rig.next(0.2)));
  EXPECT_EQ(step.output().mode, Mode::kFault) << "engage still held: latched";
  rig.engage = false;
  for (int k = 0; k < 200; ++k) rig.apply(step.step(rig.next(0.2)));
  EXPECT_EQ(step.output().mode, Mode::kStandby);
  rig.engage = true;
  for (int k = 0; k < 10; ++k) rig.apply(step.step(rig.next(0.2)));
  EXPECT_EQ(step.output().mode, Mode::kAutoLoading)
      << "a fresh edge engages again; flags " << step.output().fault_flags << " z_d " << step.output().z_d
      << " z_G " << step.output().z_G << " dzG " << step.output().dzG_ds << " zdot_d " << step.output().zdot_d;
}

TEST(ControlStep, StaleCanGoesToFaultWithValveNeutral) {
  Rig rig(22);
  ControlStep step;
  for (int k = 0; k < 400; ++k) rig.apply(step.step(rig.next(0.2)));  // the EKF converges
  rig.engage = true;
  for (int k = 0; k < 400; ++k) rig.apply(step.step(rig.next(0.2)));
  ASSERT_EQ(step.output().mode, Mode::kAutoLoading);
  ControlInputs in = rig.next(0.2);
  in.can.t_hst = in.t - 0.2;  // HST pressure frames stopped 200 ms ago
  const ControlOutputs& o = step.step(in);
  EXPECT_EQ(o.mode, Mode::kFault);
  EXPECT_DOUBLE_EQ(o.valve, 0.0);
  EXPECT_TRUE(o.send_valve);
}

// "No frame yet" is kNever (−∞): its age is +∞, so a signal that never arrived is stale on any
// clock, and a path never fitted is stale too (feedforward dropped, reactive control goes on).
TEST(ControlStep, ASignalNeverReceivedIsStaleOnAnyClock) {
  Rig rig(24);
  ControlStep step;
  for (int k = 0; k < 400; ++k) rig.apply(step.step(rig.next(0.2)));
  rig.engage = true;
  for (int k = 0; k < 400; ++k) rig.apply(step.step(rig.next(0.2)));
  ASSERT_EQ(step.output().mode, Mode::kAutoLoading);
  ControlInputs in = rig.next(0.2);
  in.path.view.t_fit = kNever;  // a curve, but no fit time
  const ControlOutputs& o1 = step.step(in);
  // A path without a fit time is also the obstacle signal lost: not "clear" (docs/control.md
  // §Obstacle rule), so AUTO is left as for an obstacle.
  EXPECT_EQ(o1.mode, Mode::kStandby);
  EXPECT_TRUE(o1.fault_flags & fault::kObstacle);
  EXPECT_TRUE(o1.fault_flags & fault::kStalePath);
  EXPECT_FALSE(o1.feedforward_active);
  in = rig.next(0.2);
  in.can.t_rpm = CanValues{}.t_rpm;  // the default: no track speed frame ever
  EXPECT_EQ(in.can.t_rpm, kNever);
  const ControlOutputs& o2 = step.step(in);
  EXPECT_EQ(o2.mode, Mode::kFault);
  EXPECT_TRUE(o2.fault_flags & fault::kStaleCan);
  EXPECT_DOUBLE_EQ(o2.valve, 0.0);
}

TEST(ControlStep, BeforeAnyImuSampleLocalizationIsStaleAndBeforeAnyCanFrameCanIs) {
  ControlStep step;
  ControlInputs in;                // every stamp kNever, no IMU sample
  for (double t : {0.0, 1.7e9}) {  // a clock from zero or the Unix epoch
    in.t = t;
    const ControlOutputs& o = step.step(in);
    EXPECT_TRUE(o.fault_flags & fault::kStaleLocalization) << "t = " << t;
    EXPECT_TRUE(o.fault_flags & fault::kStaleCan) << "t = " << t;
    EXPECT_TRUE(o.fault_flags & fault::kStalePath) << "t = " << t;
  }
}

// Issue 15's RTK float rule (docs/control.md "The edge height bound"), switched on
// (modes.edge_sigmas 2): under float the filter dead-reckons, the edge height's σ grows, and once
// 2σ passes 5 cm AUTO is left for STANDBY with FAULT_EDGE_UNCERTAIN (not a FAULT: the blade
// holds); fixes bring σ back and a fresh engage engages again.
TEST(ControlStep, UnderRtkFloatTheEdgeSigmaGrowsAutoIsLeftWithTheReasonAndAFixResetsIt) {
  Rig rig(25);
  ControlParams params;
  params.modes.edge_sigmas = 2.0;
  ControlStep step(params);
  start_engaged(rig, step);
  ASSERT_EQ(step.output().mode, Mode::kAutoLoading);
  const double sigma_fixed = step.output().edge_sigma_z;
  EXPECT_GT(sigma_fixed, 0.0);
  EXPECT_LT(2.0 * sigma_fixed, 0.05) << "RTK fixed never trips the bound";
  EXPECT_EQ(step.output().fault_flags & fault::kEdgeUncertain, 0u);
  rig.rtk_float = true;
  double sigma_prev = sigma_fixed, t_left = -1.0;
  for (int k = 1; k <= 2400 && t_left < 0.0; ++k) {  // ≤ 12 s
    const ControlOutputs& o = step.step(rig.next(0.3));
    rig.apply(o);
    if (k % 100 == 0) {
      EXPECT_GT(o.edge_sigma_z, sigma_prev) << k * kDt << " s of float: σ grows";
      sigma_prev = o.edge_sigma_z;
    }
    if (o.mode != Mode::kAutoLoading && o.mode != Mode::kAutoCarrying) {
      t_left = k * kDt;
      EXPECT_EQ(o.mode, Mode::kStandby);
      EXPECT_NE(o.fault_flags & fault::kEdgeUncertain, 0u) << "the reason is reported";
      EXPECT_EQ(o.fault_flags & fault::kStaleLocalization, 0u) << "before max_dead_reckoning";
      EXPECT_GT(2.0 * o.edge_sigma_z, 0.05);
      EXPECT_DOUBLE_EQ(o.valve, 0.0) << "valve neutral in the same cycle";
      EXPECT_EQ(o.localization, LocStatus::kDeadReckoning);
    }
  }
  ASSERT_GT(t_left, 0.5) << "AUTO left on the bound, not at once";
  EXPECT_LT(t_left, ModeParams{}.max_dead_reckoning);
  RecordProperty("float_seconds_to_leave_auto", std::to_string(t_left));
  // Fixed again: σ falls back within 2 s, the flag stays latched, nothing engages by itself.
  rig.rtk_float = false;
  for (int k = 0; k < 400; ++k) rig.apply(step.step(rig.next(0.3)));
  EXPECT_LT(step.output().edge_sigma_z, 1.5 * sigma_fixed);
  EXPECT_EQ(step.output().localization, LocStatus::kOk);
  EXPECT_EQ(step.output().mode, Mode::kStandby);
  EXPECT_NE(step.output().fault_flags & fault::kEdgeUncertain, 0u);
  rig.engage = false;
  rig.apply(step.step(rig.next(0.3)));
  rig.engage = true;
  for (int k = 0; k < 10; ++k) rig.apply(step.step(rig.next(0.3)));
  EXPECT_EQ(step.output().mode, Mode::kAutoLoading) << "a fresh engage after the fix";
  EXPECT_EQ(step.output().fault_flags & fault::kEdgeUncertain, 0u);
}

// With the shipped default (the bound off) a 10 s float episode stays in AUTO; σ is still
// computed and reported, and max_dead_reckoning (12 s) stays the limit.
TEST(ControlStep, UnderRtkFloatTheDefaultRidesThroughTenSeconds) {
  Rig rig(25);
  ControlStep step;
  start_engaged(rig, step);
  ASSERT_EQ(step.output().mode, Mode::kAutoLoading);
  const double sigma_fixed = step.output().edge_sigma_z;
  rig.rtk_float = true;
  for (int k = 1; k <= 2000; ++k) {  // 10 s
    const ControlOutputs& o = step.step(rig.next(0.3));
    rig.apply(o);
    ASSERT_TRUE(o.mode == Mode::kAutoLoading || o.mode == Mode::kAutoCarrying) << k * kDt << " s of float";
    ASSERT_EQ(o.fault_flags & fault::kEdgeUncertain, 0u);
  }
  EXPECT_EQ(step.output().localization, LocStatus::kDeadReckoning);
  EXPECT_GT(step.output().edge_sigma_z, 2.0 * sigma_fixed) << "σ_e grows and is reported";
}

// Eq. 15's ground speed is the EKF's, and under RTK float (not fused) nothing observes the
// forward speed: the accelerometer's bias error integrates into it. In the closed loop
// (gnss_float seed 17, float 38–48 s) the estimated slip climbed 0.04 → 0.78 over the 10 s while
// the true slip was 0.02–0.05, and eq. 10's slip term lifted the blade 0.4 m out of the cut. The
// sprockets here turn 5 % faster than the ground (slip 0.048): what is reported under float may
// not read more than that falsely, and a speed nothing observes is said to be so.
TEST(ControlStep, UnderRtkFloatAnUnobservedGroundSpeedDoesNotMakeSlip) {
  Rig rig(25);
  ControlStep step;
  start_engaged(rig, step);
  ASSERT_EQ(step.output().mode, Mode::kAutoLoading);
  EXPECT_TRUE(step.output().slip_observed) << "RTK fixed: the ground speed is observed";
  EXPECT_NEAR(step.output().slip_left, 0.048, 0.03);
  rig.rtk_float = true;
  double slip_max = 0.0;
  bool unobserved = false;
  for (int k = 1; k <= 2000; ++k) {  // 10 s
    const ControlOutputs& o = step.step(rig.next(0.3));
    rig.apply(o);
    slip_max = std::max({slip_max, o.slip_left, o.slip_right});
    unobserved = unobserved || !o.slip_observed;
    if (!o.slip_observed) {
      EXPECT_NE(o.fault_flags & fault::kSlipUnobserved, 0u) << "and said so";
    }
    ASSERT_TRUE(o.mode == Mode::kAutoLoading || o.mode == Mode::kAutoCarrying) << "not a FAULT";
  }
  RecordProperty("float_slip_max", std::to_string(slip_max));
  EXPECT_LT(slip_max, BladeLawParams{}.s0) << "no false slip above s_0 from the drifting speed";
  EXPECT_TRUE(unobserved) << "the dead-reckoned speed is reported as not observed";
  // Fixed again: the slip is measured again within a few seconds.
  rig.rtk_float = false;
  for (int k = 0; k < 800; ++k) rig.apply(step.step(rig.next(0.3)));
  EXPECT_TRUE(step.output().slip_observed);
  EXPECT_NEAR(step.output().slip_left, 0.048, 0.03);
}

// Track-speed aiding: under RTK float the sprockets' speed (5 % faster than the ground here, the
// slip measured before float held) stands in for the forward speed nothing else observes. The
// synthetic body pitches by 0.02 rad ± its oscillation, so the height follows the speed's error.
// With the aiding the speed and the height stay near the truth over 10 s of float; without it
// (track_aiding false, as before) the speed's error grows.
TEST(ControlStep, UnderRtkFloatTheTracksHoldTheForwardSpeedAndTheHeight) {
  struct Errors {
    double speed = 0.0, height = 0.0, sigma_v = 0.0;
  };
  auto run = [](bool aiding) {
    Rig rig(26);
    ControlParams params;
    params.localization.track_aiding = aiding;
    ControlStep step(params);
    start_engaged(rig, step);
    rig.rtk_float = true;
    Errors e;
    for (int k = 1; k <= 2000; ++k) {  // 10 s
      rig.apply(step.step(rig.next(0.3)));
      const auto& x = step.localization().state();
      const auto& t = rig.sim().truth();
      const Eigen::Vector3d x_V = t.q_IV * Eigen::Vector3d::UnitX();
      e.speed = std::max(e.speed, std::abs((x.v_IV_I - t.v_IV_I).dot(x_V)));
      e.height = std::max(e.height, std::abs(x.p_IV_I.z() - t.p_IV_I.z()));
    }
    e.sigma_v = std::sqrt(step.localization().forward_speed_variance());
    return e;
  };
  const Errors aided = run(true), free = run(false);
  RecordProperty("aided_speed_error", std::to_string(aided.speed));
  RecordProperty("free_speed_error", std::to_string(free.speed));
  RecordProperty("aided_height_error", std::to_string(aided.height));
  RecordProperty("free_height_error", std::to_string(free.height));
  std::printf("10 s of float: speed error max %.3f (aided) / %.3f m/s, height error max %.3f / %.3f m, sigma_v %.3f / %.3f m/s\n",
              aided.speed, free.speed, aided.height, free.height, aided.sigma_v, free.sigma_v);
  EXPECT_LT(aided.speed, 0.075) << "the sprockets' speed less the held slip: within the 5 % slip and the noise";
  EXPECT_LT(aided.sigma_v, 0.1) << "and the filter knows it";
  EXPECT_GT(free.speed, 2.0 * aided.speed) << "without the tracks the speed drifts";
  EXPECT_GT(free.sigma_v, 3.0 * aided.sigma_v);
  EXPECT_LT(aided.height, 0.05);
}

TEST(ControlStep, TenThousandCyclesAfterStartUpAllocateNothing) {
  Rig rig(23);
  ControlParams params;
  params.blade.grade_gain = 1.0;  // the grade prediction's surface record runs too
  params.blade.slope_step_grade = 0.15;  // and the step lag's cells of eq. 7's slope
  ControlStep step(params);
  for (int k = 0; k < 400; ++k) rig.apply(step.step(rig.next(0.3)));  // start-up: EKF converges
  rig.engage = true;
  for (int k = 0; k < 600; ++k) rig.apply(step.step(rig.next(0.3)));
  ASSERT_EQ(step.output().mode, Mode::kAutoLoading);
  const std::uint64_t before = rt::allocation_count();
  Mode worst = Mode::kAutoLoading;
  for (int k = 0; k < 10000; ++k) {
    const ControlOutputs& o = step.step(rig.next(k < 5000 ? 0.3 : 0.6));
    rig.apply(o);
    if (!(o.mode == Mode::kAutoLoading || o.mode == Mode::kAutoCarrying)) worst = o.mode;
  }
  const std::uint64_t allocations = rt::allocation_count() - before;
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(worst, Mode::kAutoLoading) << "the loop stayed in automatic control throughout";
  EXPECT_EQ(step.output().mode, Mode::kAutoCarrying);
  EXPECT_TRUE(rt::counts_malloc() || allocations == 0u);
}

}  // namespace
}  // namespace dozer::control

namespace dozer::control {
namespace {

// The near obstacle hold (ModeParams::obstacle_hold_distance): an obstacle one path reports 5 m
// ahead, which the next paths no longer report (the lidar lost it close in front of the
// blade), still stops the machine when the edge comes within obstacle_stop_distance of where
// it was. Without the hold the machine drove on (obstacle.yaml seed 2 drove through the person).
double run_until_obstacle_stop(double hold, double* travelled) {
  Rig rig(31);
  ControlParams p;
  p.modes.obstacle_hold_distance = hold;
  ControlStep step(p);
  for (int k = 0; k < 400; ++k) rig.apply(step.step(rig.next(0.2)));
  rig.engage = true;
  for (int k = 0; k < 400; ++k) rig.apply(step.step(rig.next(0.2)));
  EXPECT_EQ(step.output().mode, Mode::kAutoLoading);
  ControlInputs in = rig.next(0.2);
  const Eigen::Vector2d edge0 = step.output().p_IE_I.head<2>();
  const Eigen::Vector2d dir(std::cos(in.path.view.heading), std::sin(in.path.view.heading));
  in.path.obstacle = true;
  in.path.obstacle_s = (edge0 - in.path.view.start_I).dot(dir) + 5.0;
  rig.apply(step.step(in));
  EXPECT_TRUE(step.output().mode == Mode::kAutoLoading || step.output().mode == Mode::kAutoCarrying)
      << "5 m is beyond the stop distance";
  for (int k = 0; k < 4000; ++k) {  // 20 s: the paths say "clear" from now on
    rig.apply(step.step(rig.next(0.2)));
    *travelled = (step.output().p_IE_I.head<2>() - edge0).dot(dir);
    if (step.output().mode == Mode::kStandby) return step.output().fault_flags;
  }
  return -1.0;
}

TEST(ControlStep, ANearObstacleIsHeldUntilTheMachineStopsForIt) {
  double travelled = 0.0;
  const double flags = run_until_obstacle_stop(6.0, &travelled);
  ASSERT_GE(flags, 0.0) << "drove on past the obstacle's place (" << travelled << " m)";
  EXPECT_TRUE(static_cast<std::uint32_t>(flags) & fault::kObstacle);
  EXPECT_NEAR(travelled, 2.0, 0.05) << "stopped 3 m short of where it was reported";
  // Without the hold, "clear" is believed and the machine drives past the place.
  EXPECT_LT(run_until_obstacle_stop(0.0, &travelled), 0.0);
  EXPECT_GT(travelled, 5.0);
}

}  // namespace
}  // namespace dozer::control

namespace dozer::control {
namespace {

// With a design loaded (a plane 0.10 m below the edge at engage), loading digs down to it and
// no further: z_d and the true edge's points stay on or above the design; and the 5 ms path
// still allocates nothing over 10 000 cycles (the rt contract with a design).
TEST(ControlStep, WithADesignTheReferenceStopsAtItAndNothingIsAllocated) {
  Rig rig(23);
  ControlStep step;
  for (int k = 0; k < 400; ++k) rig.apply(step.step(rig.next(0.3)));
  const Eigen::Vector3d e0 = step.output().p_IE_I;
  design::Tin t;
  t.name = "pad";
  const double z = e0.z() - 0.10;
  t.p_I = {{e0.x() - 300, e0.y() - 300, z}, {e0.x() + 300, e0.y() - 300, z},
           {e0.x() + 300, e0.y() + 300, z}, {e0.x() - 300, e0.y() + 300, z}};
  t.faces = {{0, 1, 2}, {0, 2, 3}};
  design::DesignGrid grid;
  grid.build(t, {1.0, 1u << 20}, design::content_id(t));
  auto with_design = [&](ControlInputs in) {
    in.design.grid = &grid;
    in.design.t_confirmed = in.t;
    return in;
  };
  rig.engage = true;
  for (int k = 0; k < 600; ++k) rig.apply(step.step(with_design(rig.next(0.3))));
  ASSERT_EQ(step.output().mode, Mode::kAutoLoading);
  const std::uint64_t before = rt::allocation_count();
  double min_zd = 1e9;
  int clamped = 0;
  for (int k = 0; k < 10000; ++k) {
    const ControlOutputs& o = step.step(with_design(rig.next(0.3)));
    rig.apply(o);
    if (o.mode == Mode::kAutoLoading || o.mode == Mode::kAutoCarrying) min_zd = std::min(min_zd, o.z_d);
    if (o.design_state == DesignState::kClamped) ++clamped;
  }
  EXPECT_EQ(rt::allocation_count() - before, 0u);
  EXPECT_GT(clamped, 1000) << "the dig reached the design";
  // The floor is the design plus the low end's roll offset: never below the design itself.
  EXPECT_GE(min_zd, z - 1e-6);
  EXPECT_NEAR(step.output().z_design, z, 1e-4);
  EXPECT_EQ(step.output().fault_flags & fault::kDesignStale, 0u);
}

}  // namespace
}  // namespace dozer::control
