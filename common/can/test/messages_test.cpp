#include "dozer/can/messages.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "dozer/can/safety.hpp"

namespace dozer::can {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

TEST(AngularRate, HandPackedFrame) {
  AngularRate m;
  m.w_x = 10.0 * kDeg;  // roll:  (10 + 250) * 128 = 33280 = 0x8200
  m.w_y = 0.0;          // pitch: 250 * 128 = 32000 = 0x7D00
  m.w_z = -2.5 * kDeg;  // yaw:   247.5 * 128 = 31680 = 0x7BC0
  m.fom_z = FigureOfMerit::kDegraded;
  m.latency_s = 0.002;  // 2 ms / 0.5 ms = 4
  Frame f;
  f.stamp_ns = 77;
  encode(m, f);
  EXPECT_EQ(f.id, 0x0CF02A80u);
  EXPECT_TRUE(f.extended);
  EXPECT_EQ(f.dlc, 8);
  EXPECT_EQ(f.stamp_ns, 77);  // left alone
  const std::array<uint8_t, 8> expected{0x00, 0x7D, 0x00, 0x82, 0xC0, 0x7B,
                                        // FOMs 0,0,1 in bits 0..5, reserved bits 6..7 = 1
                                        0xD0, 0x04};
  EXPECT_EQ(f.data, expected);

  AngularRate back;
  ASSERT_EQ(decode(f, back), DecodeStatus::kOk);
  EXPECT_NEAR(back.w_x, m.w_x, 1e-12);
  EXPECT_NEAR(back.w_y, 0.0, 1e-12);
  EXPECT_NEAR(back.w_z, m.w_z, 1e-12);
  EXPECT_EQ(back.fom_z, FigureOfMerit::kDegraded);
  ASSERT_TRUE(back.latency_s.has_value());
  EXPECT_DOUBLE_EQ(*back.latency_s, 0.002);
}

TEST(AngularRate, RejectsNotAvailableErrorAndFomError) {
  Frame f;
  encode(AngularRate{}, f);
  Frame na = f;
  na.data[4] = 0xFF;
  na.data[5] = 0xFF;  // yaw rate not available
  AngularRate m;
  EXPECT_EQ(decode(na, m), DecodeStatus::kNotAvailable);
  Frame err = f;
  err.data[5] = 0xFE;  // 0xFExx = error indicator
  EXPECT_EQ(decode(err, m), DecodeStatus::kErrorIndicator);
  Frame fom = f;
  fom.data[6] = static_cast<uint8_t>((fom.data[6] & ~0x03) | 0x02);  // pitch-rate FOM = error
  EXPECT_EQ(decode(fom, m), DecodeStatus::kErrorIndicator);
  Frame no_latency = f;
  no_latency.data[7] = 0xFF;  // optional: accepted, latency empty
  ASSERT_EQ(decode(no_latency, m), DecodeStatus::kOk);
  EXPECT_FALSE(m.latency_s.has_value());
}

TEST(Decode, RejectsWrongIdLengthAndSource) {
  Frame f;
  encode(TrackSpeed{1.0, 1.0}, f);
  TrackSpeed m;
  Frame short_frame = f;
  short_frame.dlc = 4;
  EXPECT_EQ(decode(short_frame, m), DecodeStatus::kWrongLength);
  Frame other_source = f;
  other_source.id = (f.id & ~0xFFu) | 0x42u;
  EXPECT_EQ(decode(other_source, m), DecodeStatus::kWrongId);
  Frame standard = f;
  standard.extended = false;
  EXPECT_EQ(decode(standard, m), DecodeStatus::kWrongId);
  HstPressure p;
  EXPECT_EQ(decode(f, p), DecodeStatus::kWrongId);
  // Priority does not matter to the receiver (J1939).
  Frame other_priority = f;
  other_priority.id = (f.id & ~(0x7u << 26)) | (6u << 26);
  EXPECT_EQ(decode(other_priority, m), DecodeStatus::kOk);
}

TEST(Decode, OutOfRangeLeverIsRejected) {
  Frame f;
  encode(OperatorJoystick{}, f);
  // 30000 counts * 0.0001 - 1 = 2.0: a valid J1939 raw value but outside [-1, 1].
  put_bits(f.data, 0, 16, 30000);
  OperatorJoystick m;
  EXPECT_EQ(decode(f, m), DecodeStatus::kOutOfRange);
}

TEST(Encode, ClampsToDbcRangeAndNaNIsNotAvailable) {
  Frame f;
  encode(LiftValveCommand{3.0, true, ControlMode::kAutoLoading, 0}, f);
  LiftValveCommand m;
  ASSERT_EQ(decode(f, m), DecodeStatus::kOk);
  EXPECT_DOUBLE_EQ(m.spool, 1.0);
  encode(BladeJoint{std::nan(""), 0.0}, f);
  BladeJoint b;
  EXPECT_EQ(decode(f, b), DecodeStatus::kNotAvailable);
}

TEST(RoundTrip, EveryMessageWithinHalfAnLsb) {
  Frame f;
  {
    Acceleration m{0.31,
                   -1.27,
                   9.81,
                   FigureOfMerit::kFullyFunctional,
                   FigureOfMerit::kDegraded,
                   FigureOfMerit::kNotAvailable,
                   std::nullopt};
    encode(m, f);
    const auto back = decode_as<Acceleration>(f);
    ASSERT_TRUE(back);
    EXPECT_NEAR(back->f_x, 0.31, 0.005);
    EXPECT_NEAR(back->f_y, -1.27, 0.005);
    EXPECT_NEAR(back->f_z, 9.81, 0.005);
    EXPECT_EQ(back->fom_y, FigureOfMerit::kDegraded);
    EXPECT_EQ(back->fom_z, FigureOfMerit::kNotAvailable);
    EXPECT_FALSE(back->latency_s);
  }
  {
    SlopeSensor m{-3.0 * kDeg, 5.5 * kDeg, 1.25 * kDeg, {}, {}, {}, 0.0105};
    encode(m, f);
    const auto back = decode_as<SlopeSensor>(f);
    ASSERT_TRUE(back);
    EXPECT_NEAR(back->roll, m.roll, 0.001 * kDeg);
    EXPECT_NEAR(back->pitch, m.pitch, 0.001 * kDeg);
    EXPECT_NEAR(back->pitch_rate, m.pitch_rate, 0.001 * kDeg);
    EXPECT_NEAR(*back->latency_s, 0.0105, 0.00025);
  }
  {
    // 12 rpm = 1.2566 rad/s
    TrackSpeed m{12.0 * 2.0 * std::numbers::pi / 60.0, -0.5};
    encode(m, f);
    const auto back = decode_as<TrackSpeed>(f);
    ASSERT_TRUE(back);
    EXPECT_NEAR(back->w_left, m.w_left, 0.005 * 2.0 * std::numbers::pi / 60.0);
    EXPECT_NEAR(back->w_right, -0.5, 0.005 * 2.0 * std::numbers::pi / 60.0);
  }
  {
    HstPressure m{250.0e5, 18.0e5, 240.5e5, 17.25e5};
    encode(m, f);
    const auto back = decode_as<HstPressure>(f);
    ASSERT_TRUE(back);
    EXPECT_NEAR(back->p_left_a, 250.0e5, 500.0);  // half an LSB = 0.005 bar = 500 Pa
    EXPECT_NEAR(back->p_left_b, 18.0e5, 500.0);
    EXPECT_NEAR(back->p_right_a, 240.5e5, 500.0);
    EXPECT_NEAR(back->p_right_b, 17.25e5, 500.0);
  }
  {
    BladeJoint m{-0.4321, 0.0567};
    encode(m, f);
    const auto back = decode_as<BladeJoint>(f);
    ASSERT_TRUE(back);
    EXPECT_NEAR(back->q_lift, -0.4321, 5e-5);
    EXPECT_NEAR(back->qd_lift, 0.0567, 5e-5);
  }
  {
    OperatorJoystick m{-0.25, true, false, 9};
    encode(m, f);
    EXPECT_EQ(f.data[kChecksumByte], safety_checksum(f));
    const auto back = decode_as<OperatorJoystick>(f);
    ASSERT_TRUE(back);
    EXPECT_NEAR(back->blade_lever, -0.25, 5e-5);
    EXPECT_TRUE(back->auto_engage);
    EXPECT_FALSE(back->lever_neutral);
    EXPECT_EQ(back->counter, 9);
  }
  {
    LiftValveCommand m{0.3333, true, ControlMode::kAutoCarrying, 15};
    encode(m, f);
    EXPECT_EQ(f.id, 0x08FF3027u);
    const auto back = decode_as<LiftValveCommand>(f);
    ASSERT_TRUE(back);
    EXPECT_NEAR(back->spool, 0.3333, 5e-5);
    EXPECT_TRUE(back->enable);
    EXPECT_EQ(back->mode, ControlMode::kAutoCarrying);
    EXPECT_EQ(back->counter, 15);
  }
  {
    LiftValveStatus m{-0.5, 0.812, 0.0, ValveDriverState::kNeutralTimeout, 7, 200};
    encode(m, f);
    const auto back = decode_as<LiftValveStatus>(f);
    ASSERT_TRUE(back);
    EXPECT_NEAR(back->spool_position, -0.5, 5e-5);
    EXPECT_NEAR(back->current_a, 0.812, 5e-5);
    EXPECT_NEAR(back->current_b, 0.0, 5e-5);
    EXPECT_EQ(back->state, ValveDriverState::kNeutralTimeout);
    EXPECT_EQ(back->last_command_counter, 7);
    EXPECT_EQ(back->rejected_commands, 200);
  }
}

TEST(Decode, UnknownEnumValueIsOutOfRange) {
  Frame f;
  encode(LiftValveCommand{}, f);
  put_bits(f.data, 20, 4, 9);  // mode 9 is valid J1939 raw but not a defined mode
  LiftValveCommand m;
  EXPECT_EQ(decode(f, m), DecodeStatus::kOutOfRange);
  put_bits(f.data, 20, 4, 15);
  EXPECT_EQ(decode(f, m), DecodeStatus::kNotAvailable);
}

TEST(FindMessage, ByPgnAndSource) {
  Frame f;
  encode(HstPressure{}, f);
  ASSERT_NE(find_message(f), nullptr);
  EXPECT_EQ(find_message(f)->name, "HST_PRESSURE");
  f.id = 0x18FEF100;  // CCVS from an engine: not ours
  EXPECT_EQ(find_message(f), nullptr);
}

TEST(J1939Id, FieldsAndPdu1) {
  EXPECT_EQ(pgn_of(0x0CF02A80), 0xF02Au);
  EXPECT_EQ(source_address_of(0x0CF02A80), 0x80);
  EXPECT_EQ(priority_of(0x0CF02A80), 3);
  // PDU1 (PF < 240): the PS byte is a destination address, not part of the PGN.
  EXPECT_EQ(j1939_id(6, 0xEA00, 0x27, 0x80), 0x18EA8027u);
  EXPECT_EQ(pgn_of(0x18EA8027), 0xEA00u);
}

}  // namespace
}  // namespace dozer::can
