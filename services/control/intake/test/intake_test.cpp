// ControlIntake: each CAN signal and NMEA sentence the loop uses, from the encoder's frame to the
// controller's input, with the rules of intake.hpp (pairing, safety check, neutral, GST one
// epoch late, counting of what is refused); no allocation per cycle. ControlNode: the valve
// frame by mode and the operator command's defaults.
#include "dozer/control_intake/intake.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <span>
#include <string>

#include "dozer/can/messages.hpp"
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
  const std::string gga = write(g);
  begin(0.0);
  intake.on_nmea(gga, true);  // warm-up
  const std::uint64_t before = rt::allocation_count();
  for (int k = 1; k <= 1000; ++k) {
    const double t = 0.005 * k;
    begin(t);
    for (can::Frame* f : {&ari, &accs, &joint}) {
      f->stamp_ns = stamp(t);
      intake.on_can_frame(*f);
    }
    if (k % 20 == 0) intake.on_nmea(gga, true);
    intake.end_cycle();
  }
  EXPECT_EQ(rt::allocation_count() - before, 0u);
  EXPECT_EQ(intake.counters().can_frames, 3000u);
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
