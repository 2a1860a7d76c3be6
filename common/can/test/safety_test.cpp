#include "dozer/can/safety.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <string_view>

#include "dozer/can/messages.hpp"

namespace dozer::can {
namespace {

constexpr int64_t kMs = 1'000'000;

TEST(Crc8, SaeJ1850CheckValue) {
  constexpr std::string_view s = "123456789";
  const std::span<const uint8_t> bytes(reinterpret_cast<const uint8_t*>(s.data()), s.size());
  EXPECT_EQ(crc8_j1850(bytes), 0x4B);  // catalogued check value of CRC-8/SAE-J1850
  const std::array<uint8_t, 1> zero{0x00};
  // One zero byte: 0xFF shifted through poly 0x1D eight times → 0xC4, xorout → 0x3B.
  EXPECT_EQ(crc8_j1850(zero), 0x3B);
}

TEST(Crc8, ChecksumCoversIdAndEveryDataByte) {
  Frame f;
  encode(LiftValveCommand{0.5, true, ControlMode::kAutoLoading, 3}, f);
  const uint8_t good = f.data[kChecksumByte];
  EXPECT_EQ(good, safety_checksum(f));
  for (int byte = 0; byte < kChecksumByte; ++byte) {
    for (int bit = 0; bit < 8; ++bit) {
      Frame g = f;
      g.data[byte] = static_cast<uint8_t>(g.data[byte] ^ (1u << bit));
      EXPECT_NE(safety_checksum(g), good) << "byte " << byte << " bit " << bit;
    }
  }
  Frame moved = f;
  moved.id ^= 0x100;  // same payload on another PGN
  EXPECT_NE(safety_checksum(moved), good);
}

class CheckerTest : public ::testing::Test {
 protected:
  CheckerTest() : checker_({spec::kLiftValveCommand.id, 50 * kMs, 3}) {}

  Frame command(uint8_t counter, int64_t stamp_ns) {
    Frame f;
    encode(LiftValveCommand{0.1, true, ControlMode::kAutoLoading, counter}, f);
    f.stamp_ns = stamp_ns;
    return f;
  }

  SafetyRxChecker checker_;
};

TEST_F(CheckerTest, AcceptsSequenceIncludingWrap) {
  int64_t t = 1000 * kMs;
  for (int i = 0; i < 40; ++i, t += 5 * kMs) {
    EXPECT_EQ(checker_.check(command(static_cast<uint8_t>(i % 16), t), t), SafetyVerdict::kAccepted)
        << i;
  }
  EXPECT_EQ(checker_.counters().accepted, 40u);
  EXPECT_EQ(checker_.counters().resyncs, 1u);
  EXPECT_TRUE(checker_.fresh(t));
}

TEST_F(CheckerTest, RejectsRepeatedAndCountsIt) {
  const int64_t t = 1000 * kMs;
  ASSERT_EQ(checker_.check(command(4, t), t), SafetyVerdict::kAccepted);
  EXPECT_EQ(checker_.check(command(4, t + 5 * kMs), t + 5 * kMs), SafetyVerdict::kRepeated);
  EXPECT_EQ(checker_.counters().repeated, 1u);
  EXPECT_EQ(checker_.check(command(5, t + 10 * kMs), t + 10 * kMs), SafetyVerdict::kAccepted);
}

TEST_F(CheckerTest, AllowsSmallGapsRejectsLargeSkipThenResyncs) {
  int64_t t = 1000 * kMs;
  ASSERT_EQ(checker_.check(command(14, t), t), SafetyVerdict::kAccepted);
  t += 5 * kMs;
  EXPECT_EQ(checker_.check(command(1, t), t), SafetyVerdict::kAccepted);  // 14 → 1: step 3
  t += 5 * kMs;
  EXPECT_EQ(checker_.check(command(6, t), t), SafetyVerdict::kSkipped);  // step 5 > 3
  t += 5 * kMs;
  EXPECT_EQ(checker_.check(command(7, t), t), SafetyVerdict::kAccepted);  // follows the new 6
  EXPECT_EQ(checker_.counters().skipped, 1u);
  EXPECT_EQ(checker_.counters().accepted, 3u);
}

TEST_F(CheckerTest, RejectsCorruptFrames) {
  const int64_t t = 1000 * kMs;
  Frame f = command(0, t);
  f.data[1] ^= 0x20;
  EXPECT_EQ(checker_.check(f, t), SafetyVerdict::kCorrupt);
  EXPECT_EQ(checker_.counters().corrupt, 1u);
  EXPECT_FALSE(checker_.fresh(t));
}

TEST_F(CheckerTest, RejectsStaleFramesAndTimesOut) {
  const int64_t t = 1000 * kMs;
  // Frame stamped 60 ms before the check: older than the 50 ms timeout.
  EXPECT_EQ(checker_.check(command(0, t - 60 * kMs), t), SafetyVerdict::kStale);
  EXPECT_EQ(checker_.counters().stale, 1u);
  ASSERT_EQ(checker_.check(command(1, t), t), SafetyVerdict::kAccepted);
  EXPECT_TRUE(checker_.fresh(t + 50 * kMs));
  EXPECT_FALSE(checker_.fresh(t + 51 * kMs));
  // After a gap longer than the timeout any other counter starts a new sequence.
  const int64_t later = t + 200 * kMs;
  EXPECT_EQ(checker_.check(command(2, later), later), SafetyVerdict::kAccepted);
  EXPECT_EQ(checker_.counters().resyncs, 2u);
}

// A frozen sender repeats its last frame (same counter) at its rate: it must not come back to
// life by the resynchronisation after each timeout (issue 12: a frozen joystick read as fresh
// once per timeout).
TEST_F(CheckerTest, AFrozenSenderIsNeverReacceptedAfterTheTimeout) {
  int64_t t = 1000 * kMs;
  ASSERT_EQ(checker_.check(command(7, t), t), SafetyVerdict::kAccepted);
  for (int k = 0; k < 40; ++k) {
    t += 20 * kMs;
    EXPECT_EQ(checker_.check(command(7, t), t), SafetyVerdict::kRepeated) << k;
  }
  EXPECT_FALSE(checker_.fresh(t));
  t += 20 * kMs;
  EXPECT_EQ(checker_.check(command(8, t), t), SafetyVerdict::kAccepted);  // alive again
}

TEST_F(CheckerTest, RejectsOtherIdsAndShortFrames) {
  const int64_t t = 1000 * kMs;
  Frame f;
  encode(OperatorJoystick{}, f);
  f.stamp_ns = t;
  EXPECT_EQ(checker_.check(f, t), SafetyVerdict::kWrongFrame);
  Frame s = command(0, t);
  s.dlc = 7;
  EXPECT_EQ(checker_.check(s, t), SafetyVerdict::kWrongFrame);
  EXPECT_EQ(checker_.counters().wrong_frame, 2u);
}

// Stamps straight from the wire (a tunnel with keep_sender_stamp, or a fuzzer): any int64 must
// be judged without signed overflow (issue 13: now − stamp overflowed). The true differences
// below are far beyond the timeout; the wrapped ones would have been −2 ns and +11 ns.
TEST_F(CheckerTest, ExtremeStampsAreStaleNotWrappedAround) {
  constexpr int64_t kMin = std::numeric_limits<int64_t>::min();
  constexpr int64_t kMax = std::numeric_limits<int64_t>::max();
  EXPECT_EQ(checker_.check(command(0, kMin + 1), kMax), SafetyVerdict::kStale);
  EXPECT_EQ(checker_.check(command(1, kMax), kMin), SafetyVerdict::kStale);
  EXPECT_EQ(checker_.check(command(2, kMin), 0), SafetyVerdict::kStale);
  EXPECT_EQ(checker_.counters().stale, 3u);
  EXPECT_EQ(checker_.counters().accepted, 0u);
  // Accepted near the top of the clock; a clock read near the bottom is not "fresh".
  ASSERT_EQ(checker_.check(command(3, kMax - 10), kMax - 10), SafetyVerdict::kAccepted);
  EXPECT_TRUE(checker_.fresh(kMax));
  EXPECT_FALSE(checker_.fresh(kMin));
  // The next frame stamped at the bottom of the clock is stale, not a continuation.
  EXPECT_EQ(checker_.check(command(4, kMin), kMax - 5), SafetyVerdict::kStale);
}

TEST(RollingCounter, CountsModulo16) {
  RollingCounter c;
  for (int i = 0; i < 33; ++i) EXPECT_EQ(c.next(), i % 16);
}

}  // namespace
}  // namespace dozer::can
