#include "dozer/can/signal.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace dozer::can {
namespace {

TEST(Bits, IntelPackingAcrossByteBoundary) {
  std::array<uint8_t, 8> d{};
  // 12 bits at start bit 4: LSB nibble lands in byte 0 bits 4..7, the rest in byte 1.
  put_bits(d, 4, 12, 0xABC);
  EXPECT_EQ(d[0], 0xC0);
  EXPECT_EQ(d[1], 0xAB);
  EXPECT_EQ(get_bits(d, 4, 12), 0xABCu);
  // Writing zeros clears only the addressed bits.
  d.fill(0xFF);
  put_bits(d, 20, 4, 0x0);
  EXPECT_EQ(d[2], 0x0F);
  EXPECT_EQ(d[1], 0xFF);
  EXPECT_EQ(d[3], 0xFF);
}

TEST(Bits, SixteenBitLittleEndian) {
  std::array<uint8_t, 8> d{};
  put_bits(d, 16, 16, 0x7D00);  // ARI zero rate: (0 + 250) * 128 = 32000 = 0x7D00
  EXPECT_EQ(d[2], 0x00);
  EXPECT_EQ(d[3], 0x7D);
}

TEST(RawRanges, J1939ReservedTops) {
  EXPECT_EQ(max_valid_raw(SignalKind::kMeasured, 8), 0xFAu);
  EXPECT_EQ(max_valid_raw(SignalKind::kMeasured, 16), 0xFAFFu);
  EXPECT_EQ(max_valid_raw(SignalKind::kMeasured, 32), 0xFAFFFFFFu);
  EXPECT_EQ(max_valid_raw(SignalKind::kDiscrete, 2), 1u);
  EXPECT_EQ(max_valid_raw(SignalKind::kEnum, 4), 13u);
  EXPECT_EQ(max_valid_raw(SignalKind::kRaw, 4), 15u);

  const SignalSpec s16{"x", 0, 16, 1.0, 0.0, 0.0, 64255.0, SignalKind::kMeasured, "", false};
  EXPECT_EQ(classify_raw(s16, 0xFAFF), RawStatus::kValid);
  EXPECT_EQ(classify_raw(s16, 0xFB00), RawStatus::kError);  // reserved counts as error
  EXPECT_EQ(classify_raw(s16, 0xFE12), RawStatus::kError);
  EXPECT_EQ(classify_raw(s16, 0xFF00), RawStatus::kNotAvailable);
  EXPECT_EQ(classify_raw(s16, 0xFFFF), RawStatus::kNotAvailable);
  const SignalSpec s2{"b", 0, 2, 1.0, 0.0, 0.0, 1.0, SignalKind::kDiscrete, "", false};
  EXPECT_EQ(classify_raw(s2, 1), RawStatus::kValid);
  EXPECT_EQ(classify_raw(s2, 2), RawStatus::kError);
  EXPECT_EQ(classify_raw(s2, 3), RawStatus::kNotAvailable);
}

TEST(Scaling, RoundsClampsAndMarksNaN) {
  const SignalSpec s{"p", 0, 16, 0.01, -320.0, -320.0, 322.55, SignalKind::kMeasured, "", false};
  EXPECT_EQ(to_raw(s, 0.0), 32000u);      // (0 + 320) / 0.01
  EXPECT_EQ(to_raw(s, 9.806), 32981u);    // 32980.6 rounds up
  EXPECT_EQ(to_raw(s, -1000.0), 0u);      // clamped to min
  EXPECT_EQ(to_raw(s, 1000.0), 0xFAFFu);  // clamped to max = 64255 counts
  EXPECT_EQ(to_raw(s, std::nan("")), 0xFFFFu);
  EXPECT_DOUBLE_EQ(to_physical(s, 32981), 9.81);
}

}  // namespace
}  // namespace dozer::can
