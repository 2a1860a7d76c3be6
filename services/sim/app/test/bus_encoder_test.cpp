#include "dozer/sim/bus_encoder.hpp"

#include <gtest/gtest.h>

#include <numbers>
#include <variant>

#include "dozer/can/messages.hpp"
#include "dozer/nmea/nmea.hpp"

namespace dozer::sim {
namespace {

constexpr std::int64_t kEpoch = 1'700'000'000'000'000'000;
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kRpm = 2.0 * std::numbers::pi / 60.0;  // [rad/s] per rpm

BusEncoder encoder() {
  BusEncoderOptions o;
  o.epoch_ns = kEpoch;
  o.hst_charge_pressure = 2.5e6;
  o.geoid_separation = 18.0;
  return BusEncoder(o);
}

// One sample of every kind, each at its own time.
sensors::SensorOutputs one_of_each() {
  sensors::SensorOutputs out;
  sensors::ImuSample imu;
  imu.t = 1.0;
  imu.w_IV_V = {0.01, -0.02, 0.03};
  imu.f_V = {0.5, -0.25, 9.81};
  out.imu.push_back(imu);
  out.lift_joint.push_back({1.001, 0.25, -0.05});
  out.track_rpm.push_back({1.002, {12.5, -3.25}});
  out.hst_pressure.push_back({1.003, {8e6, -1e6}});
  out.joystick.push_back({1.004, 0.3, true});
  sensors::GnssSample g;
  g.t = 0.95;
  g.quality = sensors::FixQuality::kFixed;
  g.has_position = true;
  g.lat_deg = 61.4981234;
  g.lon_deg = 23.7610987;
  g.h = 121.234;
  g.has_heading = true;
  g.heading = 1.2345;
  g.sigma_east = 0.012;
  g.sigma_north = 0.015;
  g.sigma_up = 0.03;
  g.satellites = 17;
  g.hdop = 0.8;
  out.gnss.push_back(g);
  return out;
}

TEST(BusEncoder, EachSampleBecomesItsDbcFramesThatDecodeBackToTheSample) {
  BusEncoder bus = encoder();
  BusTraffic traffic;
  bus.encode(one_of_each(), traffic);
  // ARI + ACCS, BLADE_JOINT, TRACK_SPEED, HST_PRESSURE, OPERATOR_JOYSTICK, SSI in that order.
  ASSERT_EQ(traffic.frames.size(), 7U);
  const auto& f = traffic.frames;

  const auto ari = can::decode_as<can::AngularRate>(f[0]);
  ASSERT_TRUE(ari.has_value());
  const double ari_lsb = 1.0 / 128.0 * kDeg;  // 1/128 deg/s
  EXPECT_NEAR(ari->w_x, 0.01, ari_lsb / 2);
  EXPECT_NEAR(ari->w_y, -0.02, ari_lsb / 2);
  EXPECT_NEAR(ari->w_z, 0.03, ari_lsb / 2);
  EXPECT_EQ(f[0].stamp_ns, kEpoch + 1'000'000'000);

  const auto accs = can::decode_as<can::Acceleration>(f[1]);
  ASSERT_TRUE(accs.has_value());
  EXPECT_NEAR(accs->f_x, 0.5, 0.005);
  EXPECT_NEAR(accs->f_y, -0.25, 0.005);
  EXPECT_NEAR(accs->f_z, 9.81, 0.005);
  EXPECT_EQ(f[1].stamp_ns, kEpoch + 1'000'000'000);

  const auto joint = can::decode_as<can::BladeJoint>(f[2]);
  ASSERT_TRUE(joint.has_value());
  EXPECT_NEAR(joint->q_lift, 0.25, 0.5e-4);
  EXPECT_NEAR(joint->qd_lift, -0.05, 0.5e-4);
  EXPECT_EQ(f[2].stamp_ns, kEpoch + 1'001'000'000);

  // Sprocket speeds: rpm on the sensor side, rad/s in the message, 0.01 rpm on the wire.
  const auto tracks = can::decode_as<can::TrackSpeed>(f[3]);
  ASSERT_TRUE(tracks.has_value());
  EXPECT_NEAR(tracks->w_left, 12.5 * kRpm, 0.005 * kRpm);
  EXPECT_NEAR(tracks->w_right, -3.25 * kRpm, 0.005 * kRpm);

  // Δp = +80 bar left, −10 bar right: the low side at the 25 bar charge pressure.
  const auto hst = can::decode_as<can::HstPressure>(f[4]);
  ASSERT_TRUE(hst.has_value());
  EXPECT_NEAR(hst->p_left_a, 105e5, 500.0);
  EXPECT_NEAR(hst->p_left_b, 25e5, 500.0);
  EXPECT_NEAR(hst->p_right_a, 25e5, 500.0);
  EXPECT_NEAR(hst->p_right_b, 35e5, 500.0);
  EXPECT_NEAR(hst->p_left_a - hst->p_left_b, 8e6, 1000.0);

  const auto joy = can::decode_as<can::OperatorJoystick>(f[5]);
  ASSERT_TRUE(joy.has_value());
  EXPECT_NEAR(joy->blade_lever, 0.3, 0.5e-4);
  EXPECT_TRUE(joy->auto_engage);
  EXPECT_FALSE(joy->lever_neutral);
  EXPECT_EQ(joy->counter, 0);

  // SSI: the tilt of f_V = (0.5, −0.25, 9.81): roll atan2(−0.25, 9.81), pitch (nose down +)
  // atan2(−0.5, |(−0.25, 9.81)|), at 0.002° per bit.
  const auto ssi = can::decode_as<can::SlopeSensor>(f[6]);
  ASSERT_TRUE(ssi.has_value());
  EXPECT_NEAR(ssi->roll, std::atan2(-0.25, 9.81), 0.002 * kDeg);
  EXPECT_NEAR(ssi->pitch, std::atan2(-0.5, std::hypot(-0.25, 9.81)), 0.002 * kDeg);
  EXPECT_NEAR(ssi->pitch_rate, -0.02, 0.002 * kDeg);
  EXPECT_EQ(f[6].stamp_ns, kEpoch + 1'000'000'000);
}

TEST(BusEncoder, JoystickFramesCarryTheRollingCounterAndCrcTheControlSideChecks) {
  BusEncoder bus = encoder();
  can::SafetyRxChecker checker({can::spec::kOperatorJoystick.id, 50'000'000, 3});
  for (int k = 0; k < 20; ++k) {
    sensors::SensorOutputs out;
    out.joystick.push_back({0.02 * k, k < 10 ? 0.0 : 0.01, false});
    BusTraffic traffic;
    bus.encode(out, traffic);
    ASSERT_EQ(traffic.frames.size(), 1U);
    const can::Frame& f = traffic.frames[0];
    EXPECT_EQ(checker.check(f, f.stamp_ns), can::SafetyVerdict::kAccepted) << "frame " << k;
    const auto joy = can::decode_as<can::OperatorJoystick>(f);
    ASSERT_TRUE(joy.has_value());
    EXPECT_EQ(joy->counter, k % 16);
    EXPECT_TRUE(joy->lever_neutral);  // |lever| < 0.02: in the detent
  }
}

TEST(BusEncoder, AGnssEpochBecomesGgaHdtGstThatTheParserReadsBack) {
  BusEncoder bus = encoder();
  BusTraffic traffic;
  const sensors::SensorOutputs out = one_of_each();
  bus.encode(out, traffic);
  ASSERT_EQ(traffic.sentences.size(), 3U);
  nmea::Parser parser;
  nmea::Sentence s;
  const sensors::GnssSample& g = out.gnss[0];
  // Time of day of epoch_ns + 0.95 s (1.7e18 ns is 22:13:20 UTC).
  const double tod = 22 * 3600.0 + 13 * 60.0 + 20.0 + 0.95;

  ASSERT_EQ(parser.parse(traffic.sentences[0].view(), s), nmea::ParseError::kOk);
  const auto& gga = std::get<nmea::Gga>(s);
  EXPECT_EQ(gga.quality, nmea::FixQuality::kRtkFixed);
  ASSERT_TRUE(gga.has_position);
  EXPECT_NEAR(gga.lat_deg, g.lat_deg, 1e-8);
  EXPECT_NEAR(gga.lon_deg, g.lon_deg, 1e-8);
  EXPECT_NEAR(*gga.altitude_msl_m, g.h - 18.0, 1e-3);
  EXPECT_NEAR(*gga.geoid_separation_m, 18.0, 1e-3);
  EXPECT_EQ(gga.satellites, 17);
  EXPECT_NEAR(*gga.time_of_day_s, tod, 0.006);

  ASSERT_EQ(parser.parse(traffic.sentences[1].view(), s), nmea::ParseError::kOk);
  EXPECT_NEAR(*std::get<nmea::Hdt>(s).heading_rad, g.heading, 0.001 * kDeg);

  ASSERT_EQ(parser.parse(traffic.sentences[2].view(), s), nmea::ParseError::kOk);
  const auto& gst = std::get<nmea::Gst>(s);
  EXPECT_NEAR(*gst.sigma_lat_m, 0.015, 1e-3);
  EXPECT_NEAR(*gst.sigma_lon_m, 0.012, 1e-3);
  EXPECT_NEAR(*gst.sigma_alt_m, 0.03, 1e-3);
  EXPECT_NEAR(*gst.sigma_major_m, 0.015, 1e-3);
  EXPECT_NEAR(*gst.orientation_rad, 0.0, 1e-9);  // north error larger: major axis north
  EXPECT_EQ(parser.accepted(), 3U);
}

TEST(BusEncoder, ALostFixIsAnInvalidGgaWithoutPositionAndNoHeadingAnEmptyHdt) {
  BusEncoder bus = encoder();
  sensors::SensorOutputs out;
  sensors::GnssSample g;
  g.t = 2.0;
  g.quality = sensors::FixQuality::kLost;
  g.has_position = false;
  g.has_heading = false;
  out.gnss.push_back(g);
  BusTraffic traffic;
  bus.encode(out, traffic);
  ASSERT_EQ(traffic.sentences.size(), 2U);  // no GST without a position
  nmea::Sentence s;
  ASSERT_EQ(nmea::parse(traffic.sentences[0].view(), s), nmea::ParseError::kOk);
  EXPECT_EQ(std::get<nmea::Gga>(s).quality, nmea::FixQuality::kInvalid);
  EXPECT_FALSE(std::get<nmea::Gga>(s).has_position);
  ASSERT_EQ(nmea::parse(traffic.sentences[1].view(), s), nmea::ParseError::kOk);
  EXPECT_FALSE(std::get<nmea::Hdt>(s).heading_rad.has_value());
}

TEST(BusEncoder, TrafficIsAppendedInOrderAndClearEmptiesIt) {
  BusEncoder bus = encoder();
  BusTraffic traffic;
  bus.encode(one_of_each(), traffic);
  bus.encode(one_of_each(), traffic);
  // The same instant twice: SSI (10 ms) only once.
  EXPECT_EQ(traffic.frames.size(), 13U);
  EXPECT_EQ(traffic.sentences.size(), 6U);
  EXPECT_EQ(traffic.frames[0].id, can::spec::kAngularRate.id);
  EXPECT_EQ(traffic.frames[6].id, can::spec::kSlopeSensor.id);
  EXPECT_EQ(traffic.frames[7].id, can::spec::kAngularRate.id);
  traffic.clear();
  EXPECT_TRUE(traffic.frames.empty());
  EXPECT_TRUE(traffic.sentences.empty());
}

TEST(BusEncoder, ValveStatusReportsSpoolCurrentsStateAndRejectedCommands) {
  const BusEncoder bus = encoder();
  ValveDriverReport r;
  r.t = 3.0;
  r.spool = 0.5;
  r.last_command_counter = 7;
  r.checker.corrupt = 2;
  r.checker.stale = 1;
  r.checker.accepted = 100;  // not a rejection
  can::Frame f = bus.valve_status(r);
  EXPECT_EQ(f.stamp_ns, kEpoch + 3'000'000'000);
  auto st = can::decode_as<can::LiftValveStatus>(f);
  ASSERT_TRUE(st.has_value());
  EXPECT_NEAR(st->spool_position, 0.5, 0.5e-4);
  EXPECT_NEAR(st->current_a, 0.2 + 0.6 * 0.5, 1e-4);  // raise coil
  EXPECT_NEAR(st->current_b, 0.0, 1e-4);
  EXPECT_EQ(st->state, can::ValveDriverState::kActive);
  EXPECT_EQ(st->last_command_counter, 7);
  EXPECT_EQ(st->rejected_commands, 3);

  r.spool = -0.005;  // inside the 0.01 threshold: no current
  r.timed_out = true;
  st = can::decode_as<can::LiftValveStatus>(bus.valve_status(r));
  ASSERT_TRUE(st.has_value());
  EXPECT_NEAR(st->current_b, 0.0, 1e-4);
  EXPECT_EQ(st->state, can::ValveDriverState::kNeutralTimeout);
  r.rejecting = true;  // a rejected frame outranks the timeout
  st = can::decode_as<can::LiftValveStatus>(bus.valve_status(r));
  ASSERT_TRUE(st.has_value());
  EXPECT_EQ(st->state, can::ValveDriverState::kNeutralRejected);
}

TEST(BusEncoder, StampsArePlantTimeOnTheEpochClockRoundedToTheNanosecond) {
  EXPECT_EQ(stamp_ns(kEpoch, 0.0), kEpoch);
  EXPECT_EQ(stamp_ns(kEpoch, 0.005), kEpoch + 5'000'000);
  EXPECT_EQ(stamp_ns(0, 1.0000000004), 1'000'000'000);
  EXPECT_EQ(stamp_ns(0, 1.0000000006), 1'000'000'001);
}

}  // namespace
}  // namespace dozer::sim
