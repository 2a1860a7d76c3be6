// ControlIntake: each CAN signal and NMEA sentence the loop uses, from the encoder's frame to the
// controller's input, with the rules of intake.hpp (pairing, safety check, neutral, GST one
// epoch late, counting of what is refused); no allocation per cycle. ControlNode: the valve
// frame by mode and the operator command's defaults.
#include "dozer/control_intake/intake.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <span>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>

#include "dozer/can/messages.hpp"
#include "dozer/control/modes.hpp"
#include "dozer/control_intake/node.hpp"
#include "dozer/rt/alloc_hook.hpp"

namespace dozer::control_intake {
namespace {

constexpr std::int64_t kEpoch = 1'700'000'000'000'000'000;  // stamp clock at t = 0 [ns]

std::int64_t stamp(double t) {
  return kEpoch + static_cast<std::int64_t>(std::llround(t * 1e9));
}

can::Frame frame_at(double t) {
  can::Frame f;
  f.stamp_ns = stamp(t);
  return f;
}

class IntakeTest : public ::testing::Test {
 protected:
  ControlIntake intake{IntakeConfig{}};
  void begin(double t) { intake.begin_cycle(t, stamp(t), -kEpoch); }
  template <class M>
  void send(const M& m, double t) {
    can::Frame f = frame_at(t);
    can::encode(m, f);
    intake.on_can_frame(f);
  }
  template <class S>
  std::string write(const S& s) {
    std::array<char, 128> buf{};
    const std::size_t n = nmea::write(s, buf);
    return std::string(buf.data(), n);
  }
};

TEST_F(IntakeTest, HeldCanSignalsCarryTheirValueAndStampOnTheControllersClock) {
  begin(2.0);
  send(can::BladeJoint{0.125, -0.25}, 1.996);
  send(can::TrackSpeed{3.5, 3.25}, 1.997);
  // Δp = p_A − p_B per side (eq. 12's Δp_m).
  send(can::HstPressure{12.5e6, 2.5e6, 2.5e6, 7.5e6}, 1.998);
  intake.end_cycle();
  const control::CanValues& c = intake.inputs().can;
  EXPECT_NEAR(c.beta, 0.125, 1e-3);
  EXPECT_NEAR(c.beta_rate, -0.25, 1e-3);
  EXPECT_NEAR(c.t_lift, 1.996, 1e-9);
  EXPECT_NEAR(c.omega_left, 3.5, 0.01);
  EXPECT_NEAR(c.omega_right, 3.25, 0.01);
  EXPECT_NEAR(c.t_rpm, 1.997, 1e-9);
  EXPECT_NEAR(c.dp_left, 10e6, 1e4);
  EXPECT_NEAR(c.dp_right, -5e6, 1e4);
  EXPECT_NEAR(c.t_hst, 1.998, 1e-9);
  EXPECT_EQ(intake.counters().can_frames, 3u);
  EXPECT_EQ(intake.counters().can_decode_rejected, 0u);
  // The next cycle keeps the held values.
  begin(2.005);
  intake.end_cycle();
  EXPECT_NEAR(intake.inputs().can.beta, 0.125, 1e-3);
}

TEST_F(IntakeTest, AnAccelerationFramePairsWithTheNewestAngularRate) {
  begin(1.0);
  can::Acceleration a;
  a.f_x = 0.5;
  a.f_z = 9.81;
  send(a, 0.999);  // no ARI yet: no IMU sample
  EXPECT_EQ(intake.inputs().imu_count, 0);
  can::AngularRate w;
  w.w_y = 0.02;
  send(w, 0.9995);
  send(a, 0.9995);
  ASSERT_EQ(intake.inputs().imu_count, 1);
  const control::ImuSample& s = intake.inputs().imu[0];
  EXPECT_NEAR(s.t, 0.9995, 1e-9);
  EXPECT_NEAR(s.m.w_V.y(), 0.02, 1e-4);
  EXPECT_NEAR(s.m.f_V.x(), 0.5, 0.01);
  EXPECT_NEAR(s.m.f_V.z(), 9.81, 0.01);
  // More samples than a cycle holds are counted, not written past the array.
  for (int k = 0; k < control::ControlInputs::kMaxImu + 2; ++k) send(a, 0.9996);
  EXPECT_EQ(intake.inputs().imu_count, control::ControlInputs::kMaxImu);
  EXPECT_EQ(intake.counters().imu_overflow, 3u);
  begin(1.005);  // a new cycle starts with no samples
  EXPECT_EQ(intake.inputs().imu_count, 0);
}

TEST_F(IntakeTest, UnknownAndRefusedFramesAreCountedAndChangeNothing) {
  begin(1.0);
  send(can::BladeJoint{0.1, 0.0}, 0.999);
  can::Frame f = frame_at(0.999);
  can::encode(can::BladeJoint{0.3, 0.0}, f);
  f.dlc = 4;  // wrong length
  intake.on_can_frame(f);
  can::Frame unknown = frame_at(0.999);
  unknown.id = 0x18FEEE00;
  unknown.extended = true;
  unknown.dlc = 8;
  intake.on_can_frame(unknown);
  EXPECT_NEAR(intake.inputs().can.beta, 0.1, 1e-3);
  EXPECT_EQ(intake.counters().can_unknown, 1u);
  EXPECT_EQ(intake.counters().can_decode_rejected, 1u);
  EXPECT_EQ(
      intake.counters().can_by_status[static_cast<std::size_t>(can::DecodeStatus::kWrongLength)],
      1u);
}

TEST_F(IntakeTest, TheJoystickIsSafetyCheckedAndReadsNeutralWhenStaleOrInDetent) {
  can::OperatorJoystick j;
  j.blade_lever = -0.5;
  j.lever_neutral = false;
  begin(1.0);
  j.counter = 0;
  send(j, 0.999);
  intake.end_cycle();
  EXPECT_NEAR(intake.inputs().can.joystick, -0.5, 0.01);
  EXPECT_EQ(intake.counters().joy_accepted, 1u);

  begin(1.005);
  send(j, 1.004);  // same counter: a repeat, ignored
  can::Frame corrupt = frame_at(1.004);
  j.counter = 1;
  can::encode(j, corrupt);
  corrupt.data[7] ^= 0x5A;
  intake.on_can_frame(corrupt);
  intake.end_cycle();
  EXPECT_EQ(intake.counters().joy_repeated, 1u);
  EXPECT_EQ(intake.counters().joy_corrupt, 1u);
  EXPECT_NEAR(intake.inputs().can.joystick, -0.5, 0.01);  // still fresh from the accepted one

  begin(1.01);
  j.counter = 2;
  j.lever_neutral = true;  // the detent switch wins over a lever value
  send(j, 1.009);
  intake.end_cycle();
  EXPECT_DOUBLE_EQ(intake.inputs().can.joystick, 0.0);

  begin(1.02);
  j.counter = 3;
  j.lever_neutral = false;
  send(j, 1.019);
  intake.end_cycle();
  EXPECT_NEAR(intake.inputs().can.joystick, -0.5, 0.01);
  begin(1.2);  // no frame for longer than joystick_timeout (0.1 s): no override
  intake.end_cycle();
  EXPECT_DOUBLE_EQ(intake.inputs().can.joystick, 0.0);
}

TEST_F(IntakeTest, GgaIsConvertedToTheWorksiteFrameAndCarriesThePreviousEpochsGst) {
  const IntakeConfig cfg;
  nmea::Gga g;
  g.time_of_day_s = 3600.0;
  g.has_position = true;
  g.lat_deg = cfg.origin.lat_deg;
  g.lon_deg = cfg.origin.lon_deg + 1e-4;  // ≈ 5.3 m east at 61.5° N
  g.quality = nmea::FixQuality::kRtkFixed;
  g.satellites = 12;
  g.hdop = 0.8;
  g.altitude_msl_m = cfg.origin.h - 18.0 + 1.0;  // 1 m above the origin
  g.geoid_separation_m = 18.0;
  nmea::Gst s;
  s.time_of_day_s = 3600.0;
  s.sigma_lat_m = 0.02;
  s.sigma_lon_m = 0.01;
  s.sigma_alt_m = 0.03;
  nmea::Hdt h;
  h.heading_rad = 0.0;  // north: yaw π/2 in ENU

  begin(1.0);
  intake.on_nmea(write(g) + write(h) + write(s), true);
  const control::ControlInputs& in = intake.inputs();
  ASSERT_TRUE(in.gnss_new);
  EXPECT_EQ(in.gnss.quality, control::FixQuality::kRtkFixed);
  const double east = 1e-4 * std::numbers::pi / 180.0 * 6394209.0 *
                      std::cos(cfg.origin.lat_deg * std::numbers::pi / 180.0);
  EXPECT_NEAR(in.gnss.p_IA_I.x(), east, 0.05);
  EXPECT_NEAR(in.gnss.p_IA_I.y(), 0.0, 0.01);
  EXPECT_NEAR(in.gnss.p_IA_I.z(), 1.0, 0.01);
  EXPECT_EQ(in.gnss.sigma_enu, Eigen::Vector3d::Zero());  // GST of this epoch comes after the GGA
  ASSERT_TRUE(in.heading_new);
  EXPECT_NEAR(in.heading.yaw_I, std::numbers::pi / 2.0, 1e-6);

  begin(1.1);
  EXPECT_FALSE(intake.inputs().gnss_new);
  g.time_of_day_s = 3600.1;  // the next epoch
  intake.on_nmea(write(g), true);
  EXPECT_NEAR(in.gnss.sigma_enu.x(), 0.01, 1e-3);  // east = σ_lon
  EXPECT_NEAR(in.gnss.sigma_enu.y(), 0.02, 1e-3);
  EXPECT_NEAR(in.gnss.sigma_enu.z(), 0.03, 1e-3);
  EXPECT_EQ(intake.counters().gga, 2u);
  EXPECT_EQ(intake.counters().gst, 1u);
  EXPECT_EQ(intake.counters().hdt, 1u);
}

TEST_F(IntakeTest, AFixWithoutPositionOrAltitudeIsQualityNoneAndBadSentencesAreCounted) {
  nmea::Gga g;
  g.time_of_day_s = 10.0;
  g.quality = nmea::FixQuality::kInvalid;
  begin(1.0);
  intake.on_nmea(write(g), true);
  EXPECT_TRUE(intake.inputs().gnss_new);
  EXPECT_EQ(intake.inputs().gnss.quality, control::FixQuality::kNone);
  std::string bad = write(g);
  bad[bad.find('*') + 1] = bad[bad.find('*') + 1] == '0' ? '1' : '0';  // checksum
  intake.on_nmea(bad, true);
  intake.on_nmea("$GPXXX,1,2,3*00\r\n", true);
  EXPECT_EQ(intake.counters().nmea_rejected, 2u);
  EXPECT_EQ(intake.counters().nmea_accepted, 1u);
  // A sentence cut between two stream reads is taken once whole.
  g.time_of_day_s = 10.1;
  const std::string whole = write(g);
  intake.on_nmea(std::string_view(whole).substr(0, 10), false);
  EXPECT_EQ(intake.counters().gga, 1u);
  intake.on_nmea(std::string_view(whole).substr(10), false);
  EXPECT_EQ(intake.counters().gga, 2u);
}

TEST_F(IntakeTest, ACycleAllocatesNothing) {
  can::Frame ari = frame_at(0.0), accs = frame_at(0.0), joint = frame_at(0.0);
  can::encode(can::AngularRate{}, ari);
  can::Acceleration a;
  a.f_z = 9.81;
  can::encode(a, accs);
  can::encode(can::BladeJoint{0.1, 0.0}, joint);
  nmea::Gga g;
  g.time_of_day_s = 1.0;
  g.has_position = true;
  g.lat_deg = 61.4981;
  g.lon_deg = 23.761;
  g.quality = nmea::FixQuality::kRtkFixed;
  g.altitude_msl_m = 102.0;
  std::string gga = write(g);
  begin(0.0);
  intake.on_nmea(gga, true);  // warm-up
  g.time_of_day_s = 2.0;
  const std::string gga2 = write(g);
  const std::uint64_t before = rt::allocation_count();
  for (int k = 1; k <= 1000; ++k) {
    const double t = 0.005 * k;
    begin(t);
    for (can::Frame* f : {&ari, &accs, &joint}) {
      f->stamp_ns = stamp(t);
      intake.on_can_frame(*f);
    }
    if (k % 20 == 0) intake.on_nmea(k % 40 == 0 ? gga : gga2, true);
    intake.end_cycle();
  }
  EXPECT_EQ(rt::allocation_count() - before, 0u);
  EXPECT_EQ(intake.counters().can_frames, 3000u);
}

// --- sensor integrity (issue 12) ----------------------------------------------------------

// Every signal the loop uses, fresh at t: the frames and the GNSS epoch the machine sends.
class FreshnessTest : public IntakeTest {
 protected:
  std::uint8_t joy_counter = 0;
  double tod = 3600.0;
  bool position = true;  // the GGA has a fix
  void all_but(double t, Signal skip) {
    if (skip != Signal::kAri) send(can::AngularRate{}, t);
    can::Acceleration a;
    a.f_z = 9.81;
    if (skip != Signal::kAccs) send(a, t);
    if (skip != Signal::kSsi) send(can::SlopeSensor{}, t);
    if (skip != Signal::kBladeJoint) send(can::BladeJoint{0.1, 0.0}, t);
    if (skip != Signal::kHstPressure) send(can::HstPressure{3e6, 2.5e6, 3e6, 2.5e6}, t);
    if (skip != Signal::kTrackSpeed) send(can::TrackSpeed{1.0, 1.0}, t);
    if (skip != Signal::kJoystick) {
      can::OperatorJoystick j;
      j.counter = joy_counter;
      joy_counter = static_cast<std::uint8_t>((joy_counter + 1) & 0x0F);
      send(j, t);
    }
    tod += 0.1;
    nmea::Gga g;
    g.time_of_day_s = tod;
    if (position) {
      g.has_position = true;
      g.lat_deg = 61.4981;
      g.lon_deg = 23.761;
      g.quality = nmea::FixQuality::kRtkFixed;
      g.altitude_msl_m = 102.0;
    }
    nmea::Gst s;
    s.time_of_day_s = tod;
    s.sigma_lat_m = s.sigma_lon_m = s.sigma_alt_m = 0.02;
    nmea::Hdt h;
    h.heading_rad = 1.0;
    if (skip != Signal::kGga) intake.on_nmea(write(g), true);
    if (skip != Signal::kHdt) intake.on_nmea(write(h), true);
    if (skip != Signal::kGst) intake.on_nmea(write(s), true);
  }
  std::uint32_t cycle(double t, Signal skip = Signal::kCount) {
    begin(t);
    all_but(t - 0.001, skip);
    intake.end_cycle();
    return intake.inputs().sensor_faults;
  }
};

// The finding: ARI lost for 25 s went unnoticed (the held gyro drove the EKF). Each
// signal alone, missing for longer than its timeout, is a fault with its flag; the others
// stay fresh.
TEST_F(FreshnessTest, EachSignalAloneGoesStaleWithItsOwnFlag) {
  const std::pair<Signal, std::uint32_t> cases[] = {
      {Signal::kAri, control::fault::kStaleLocalization},   {Signal::kAccs, control::fault::kStaleLocalization},
      {Signal::kSsi, control::fault::kStaleCan},            {Signal::kBladeJoint, control::fault::kStaleCan},
      {Signal::kHstPressure, control::fault::kStaleCan},    {Signal::kTrackSpeed, control::fault::kStaleCan},
      {Signal::kJoystick, control::fault::kStaleJoystick},  {Signal::kGga, control::fault::kStaleLocalization},
      {Signal::kGst, control::fault::kStaleLocalization},   {Signal::kHdt, control::fault::kStaleLocalization}};
  for (const auto& [sig, flag] : cases) {
    SCOPED_TRACE(name(sig));
    ControlIntake fresh{IntakeConfig{}};
    std::swap(intake, fresh);
    double t = 1.0;
    EXPECT_EQ(cycle(t), 0u);
    const double timeout = SensorTimeouts{}.of(sig, IntakeConfig{}.joystick_timeout);
    // Missing for less than the timeout: fresh (GNSS sentences count at the cycle they came in).
    for (; t < 1.0 + timeout - 0.01; t += 0.005) EXPECT_EQ(cycle(t, sig), 0u) << t;
    // Beyond it: stale, at the latest one cycle after.
    for (; t < 1.0 + timeout + 0.006; t += 0.005) cycle(t, sig);
    EXPECT_EQ(cycle(t, sig), flag) << t;
    EXPECT_GT(intake.ages()[sig], timeout);
    EXPECT_GT(intake.counters().stale[static_cast<std::size_t>(sig)], 0u);
    // Back: fresh again.
    EXPECT_EQ(cycle(t + 0.005), 0u);
  }
}

TEST_F(FreshnessTest, AnAccelerationWithoutAFreshGyroMakesNoImuSample) {
  cycle(1.0);
  begin(1.1);  // ARI gone for 0.1 s: ACCS alone must not pair with the held gyro
  can::Acceleration a;
  a.f_z = 9.81;
  send(a, 1.099);
  intake.end_cycle();
  EXPECT_EQ(intake.inputs().imu_count, 0);
  EXPECT_NE(intake.inputs().sensor_faults & control::fault::kStaleLocalization, 0u);
}

TEST_F(FreshnessTest, FutureStampsAreRefusedAndTimeGoingBackwardsIsStale) {
  EXPECT_EQ(cycle(1.0), 0u);
  begin(1.005);
  send(can::BladeJoint{0.3, 0.0}, 1.5);  // stamped 0.5 s ahead
  intake.end_cycle();
  EXPECT_EQ(intake.counters().future, 1u);
  EXPECT_NEAR(intake.inputs().can.beta, 0.1, 1e-3);  // the held value, not the future one
  // The controller's clock behind every sample (stepped back 1 s): nothing is fresh.
  begin(0.0);
  intake.end_cycle();
  EXPECT_EQ(intake.ages()[Signal::kAri], control::ModeInputs::kNoSample);
  EXPECT_NE(intake.inputs().sensor_faults & control::fault::kStaleLocalization, 0u);
  EXPECT_NE(intake.inputs().sensor_faults & control::fault::kStaleCan, 0u);
}

TEST_F(FreshnessTest, RefusedValuesAreCountedAndTurnTheSignalStale) {
  EXPECT_EQ(cycle(1.0), 0u);
  double t = 1.0;
  for (int k = 0; k < 30; ++k) {
    t += 0.005;
    begin(t);
    all_but(t - 0.001, Signal::kBladeJoint);
    can::Frame f = frame_at(t - 0.001);
    can::encode(can::BladeJoint{0.2, 0.0}, f);
    f.data[0] = f.data[1] = 0xFF;  // J1939 "not available"
    intake.on_can_frame(f);
    intake.end_cycle();
  }
  EXPECT_EQ(intake.counters().rejected[static_cast<std::size_t>(Signal::kBladeJoint)], 30u);
  EXPECT_NEAR(intake.inputs().can.beta, 0.1, 1e-3);
  EXPECT_EQ(intake.inputs().sensor_faults, control::fault::kStaleCan);
}

TEST_F(FreshnessTest, FrozenOrBackwardsTimeOfFixIsRefused) {
  nmea::Gga g;
  g.time_of_day_s = 100.0;
  g.quality = nmea::FixQuality::kInvalid;
  begin(1.0);
  intake.on_nmea(write(g), true);
  intake.on_nmea(write(g), true);  // the same time again: frozen
  g.time_of_day_s = 99.9;
  intake.on_nmea(write(g), true);  // back
  g.time_of_day_s = 100.1;
  intake.on_nmea(write(g), true);
  EXPECT_EQ(intake.counters().gga, 2u);
  EXPECT_EQ(intake.counters().nmea_time_repeated, 1u);
  EXPECT_EQ(intake.counters().nmea_time_back, 1u);
  // Midnight: 23:59:59.9 → 00:00:00.0 is the next epoch.
  g.time_of_day_s = 86399.9;
  intake.on_nmea(write(g), true);
  g.time_of_day_s = 0.0;
  intake.on_nmea(write(g), true);
  EXPECT_EQ(intake.counters().gga, 4u);
  nmea::Gst s;
  s.time_of_day_s = 5.0;
  intake.on_nmea(write(s), true);
  intake.on_nmea(write(s), true);
  EXPECT_EQ(intake.counters().gst, 1u);
}

// A fix kilometres off the worksite (a receiver gone wrong, or a machine file whose origin is
// a typo) is refused and counted, its signal goes stale like any refused one, and no fix of it
// reaches the filter (which would re-anchor to it after gate_max_rejects epochs). One within
// max_fix_distance is taken.
TEST_F(FreshnessTest, AFixOffTheWorksiteIsRefusedCountedAndTurnsTheGgaStale) {
  const IntakeConfig cfg;
  EXPECT_DOUBLE_EQ(cfg.max_fix_distance, 20000.0);
  nmea::Gga g;
  g.has_position = true;
  g.quality = nmea::FixQuality::kRtkFixed;
  g.lat_deg = cfg.origin.lat_deg + 1.0;  // 111 km north
  g.lon_deg = cfg.origin.lon_deg;
  g.altitude_msl_m = cfg.origin.h - 18.0;
  g.geoid_separation_m = 18.0;
  double t = 1.0;
  EXPECT_EQ(cycle(t), 0u);
  for (int k = 0; k < 60; ++k) {  // 0.3 s of cycles, a fix every 20 ms
    t += 0.005;
    begin(t);
    all_but(t - 0.001, Signal::kGga);
    if (k % 4 == 0) {
      g.time_of_day_s = tod;
      intake.on_nmea(write(g), true);
    }
    intake.end_cycle();
    EXPECT_FALSE(intake.inputs().gnss_new && intake.inputs().gnss.p_IA_I.y() > 1e4) << k;
  }
  EXPECT_EQ(intake.counters().gga_off_site, 15u);
  EXPECT_NEAR(intake.counters().gga_off_site_last_m, 111.3e3, 1e3);
  EXPECT_EQ(intake.counters().rejected[static_cast<std::size_t>(Signal::kGga)], 15u);
  EXPECT_EQ(intake.inputs().sensor_faults, control::fault::kStaleLocalization);
  // 5 km north is a (large) worksite: taken.
  g.lat_deg = cfg.origin.lat_deg + 0.045;
  g.time_of_day_s = tod + 0.05;
  begin(t + 0.005);
  intake.on_nmea(write(g), true);
  ASSERT_TRUE(intake.inputs().gnss_new);
  EXPECT_NEAR(intake.inputs().gnss.p_IA_I.y(), 5.0e3, 0.1e3);
  EXPECT_EQ(intake.counters().gga_off_site, 15u);
  IntakeConfig bad;
  bad.max_fix_distance = std::nan("");
  EXPECT_THROW(ControlIntake{bad}, std::invalid_argument);
}

TEST_F(FreshnessTest, WithoutAPositionTheReceiverSendsNoGstAndThatIsNoFault) {
  position = false;  // GGA quality 0 without a position, HDT empty: no GST from the receiver
  for (int k = 0; k < 100; ++k) EXPECT_EQ(cycle(1.0 + 0.005 * k, Signal::kGst), 0u) << k;
  position = true;  // a fix again: GST must come with it
  std::uint32_t f = 0;
  for (int k = 100; k < 200 && f == 0; ++k) f = cycle(1.0 + 0.005 * k, Signal::kGst);
  EXPECT_EQ(f, control::fault::kStaleLocalization);
}

// Joystick frames of 1 s ago (50 frames: counter − 2) replayed between the live ones: the old
// ones are refused as out of sequence, the live ones keep the joystick fresh.
TEST_F(FreshnessTest, ReplayedJoystickFramesAreRefusedAndTheLiveOnesUsed) {
  double t = 1.0;
  for (int k = 0; k < 200; ++k, t += 0.005) {
    begin(t);
    all_but(t - 0.001, Signal::kJoystick);
    if (k % 4 == 0) {
      can::OperatorJoystick live;
      live.counter = joy_counter;
      send(live, t - 0.001);
      can::OperatorJoystick old;
      old.counter = static_cast<std::uint8_t>((joy_counter - 2) & 0x0F);
      old.blade_lever = 0.9;  // what the operator did a second ago
      old.lever_neutral = false;
      send(old, t - 0.0005);
      joy_counter = static_cast<std::uint8_t>((joy_counter + 1) & 0x0F);
    }
    intake.end_cycle();
    EXPECT_EQ(intake.inputs().sensor_faults, 0u) << k;
    EXPECT_DOUBLE_EQ(intake.inputs().can.joystick, 0.0) << k;
  }
  EXPECT_EQ(intake.counters().joy_accepted, 50u);
  EXPECT_EQ(intake.counters().joy_skipped, 50u);
}

// The same joystick frame repeated (a frozen node): refused every time, stale after the timeout.
TEST_F(FreshnessTest, AFrozenJoystickTurnsStale) {
  EXPECT_EQ(cycle(1.0), 0u);
  can::OperatorJoystick frozen;
  frozen.counter = static_cast<std::uint8_t>((joy_counter - 1) & 0x0F);
  std::uint32_t f = 0;
  int k = 0;
  for (; k < 100 && f == 0; ++k) {
    const double t = 1.005 + 0.005 * k;
    begin(t);
    all_but(t - 0.001, Signal::kJoystick);
    if (k % 4 == 0) send(frozen, t - 0.001);
    intake.end_cycle();
    f = intake.inputs().sensor_faults;
  }
  EXPECT_EQ(f, control::fault::kStaleJoystick);
  EXPECT_NEAR(0.005 * k, IntakeConfig{}.joystick_timeout, 0.011);
  for (; k < 100; ++k) {  // and stays stale: a frozen sender never resynchronises
    const double t = 1.005 + 0.005 * k;
    begin(t);
    all_but(t - 0.001, Signal::kJoystick);
    if (k % 4 == 0) send(frozen, t - 0.001);
    intake.end_cycle();
    EXPECT_EQ(intake.inputs().sensor_faults, control::fault::kStaleJoystick) << k;
  }
}

TEST(IntakeConfigTest, TimeoutsMustBeFiniteAndPositive) {
  for (const double bad : {std::numeric_limits<double>::infinity(), std::nan(""), 0.0, -0.05}) {
    IntakeConfig c;
    c.timeouts.ari = bad;
    EXPECT_THROW(ControlIntake{c}, std::invalid_argument);
    c = IntakeConfig{};
    c.joystick_timeout = bad;
    EXPECT_THROW(ControlIntake{c}, std::invalid_argument);
  }
  IntakeConfig c;
  c.timeouts.gst = std::numeric_limits<double>::infinity();
  try {
    validate(c);
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("timeouts.gst"), std::string::npos) << e.what();
  }
}

// The valve driver's LIFT_VALVE_STATUS while we send commands.
class ValveFeedbackTest : public ::testing::Test {
 protected:
  ControlIntake intake{IntakeConfig{}};
  std::uint8_t counter = 0;
  double t = 1.0;
  // One 5 ms cycle: the status (every 2nd cycle) echoing the counter sent `lag` cycles ago,
  // in `state`; then our command.
  std::uint32_t cycle(can::ValveDriverState state = can::ValveDriverState::kActive, int lag = 1,
                      bool status = true) {
    t += 0.005;
    intake.begin_cycle(t, stamp(t), -kEpoch);
    if (status && std::lround(t / 0.005) % 2 == 0) {
      can::LiftValveStatus s;
      s.state = state;
      s.last_command_counter = static_cast<std::uint8_t>((counter - lag) & 0x0F);
      can::Frame f = frame_at(t - 0.001);
      can::encode(s, f);
      intake.on_can_frame(f);
    }
    intake.end_cycle();
    const std::uint32_t faults = intake.inputs().sensor_faults & control::fault::kValveFeedback;
    intake.note_valve_command(counter);
    counter = static_cast<std::uint8_t>((counter + 1) & 0x0F);
    return faults;
  }
  void run(int n, can::ValveDriverState state = can::ValveDriverState::kActive, int lag = 1, bool status = true) {
    for (int k = 0; k < n; ++k) cycle(state, lag, status);
  }
};

TEST_F(ValveFeedbackTest, AFollowingDriverIsNoFaultAndItsStartUpTimeoutIsForgiven) {
  // The first statuses after we start sending still say timeout (OFF → STANDBY).
  for (int k = 0; k < 8; ++k) EXPECT_EQ(cycle(can::ValveDriverState::kNeutralTimeout), 0u) << k;
  for (int k = 0; k < 200; ++k) EXPECT_EQ(cycle(), 0u) << k;
  EXPECT_GT(intake.counters().valve_status, 90u);
}

TEST(ValveFeedback, NotSendingASilentDriverIsNoFault) {
  ControlIntake intake{IntakeConfig{}};
  for (int k = 1; k <= 100; ++k) {
    intake.begin_cycle(0.005 * k, stamp(0.005 * k), -kEpoch);
    intake.end_cycle();
    EXPECT_EQ(intake.inputs().sensor_faults & control::fault::kValveFeedback, 0u);
  }
}

TEST_F(ValveFeedbackTest, SilentRejectingFaultyOrNotFollowingIsAFault) {
  run(40);
  EXPECT_EQ(cycle(), 0u);
  // Silent: stale after the status timeout.
  int k = 0;
  while (cycle(can::ValveDriverState::kActive, 1, false) == 0 && k < 100) ++k;
  EXPECT_NEAR(k * 0.005, SensorTimeouts{}.valve_status, 0.011);
  run(40);
  EXPECT_EQ(cycle(), 0u);
  for (const auto st : {can::ValveDriverState::kNeutralRejected, can::ValveDriverState::kNeutralTimeout,
                        can::ValveDriverState::kFault}) {
    run(2, st);
    EXPECT_NE(cycle(st), 0u) << static_cast<int>(st);
    run(4);
    EXPECT_EQ(cycle(), 0u);
  }
  // The counter of 12 cycles ago (60 ms > the 40 ms window): the driver is not taking ours.
  run(8, can::ValveDriverState::kActive, 12);
  EXPECT_NE(cycle(can::ValveDriverState::kActive, 12), 0u);
  EXPECT_GT(intake.counters().valve_counter_lag, 2u);
}

TEST(ControlNode, NoValveFrameInOffAndTheOperatorsDefaultTarget) {
  control::ControlParams params;
  params.c_Ld_default = 0.5;
  ControlNode node(IntakeConfig{}, params);
  node.begin_cycle(0.005, stamp(0.005), -kEpoch, false);
  const control::ControlOutputs& out = node.step();
  EXPECT_EQ(out.mode, control::Mode::kOff);  // no sensors yet
  EXPECT_EQ(node.valve_frame(), nullptr);
  EXPECT_FALSE(node.operator_sample().op.engage);
  EXPECT_DOUBLE_EQ(node.operator_sample().op.c_Ld, 0.5);

  dozer_msgs::msg::OperatorCommand m;
  m.seq(7);
  m.engage(true);
  m.target_c_Ld(std::nanf(""));
  m.feedforward(false);
  const OperatorSample o = from_msg(m, params);
  EXPECT_EQ(o.seq, 7u);
  EXPECT_TRUE(o.op.engage);
  EXPECT_DOUBLE_EQ(o.op.c_Ld, 0.5);
  EXPECT_FALSE(o.op.feedforward);
  m.target_c_Ld(0.6F);
  EXPECT_NEAR(from_msg(m, params).op.c_Ld, 0.6, 1e-6);
}

}  // namespace
}  // namespace dozer::control_intake
