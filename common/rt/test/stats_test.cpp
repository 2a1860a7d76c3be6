#include "dozer/rt/stats.hpp"

#include <gtest/gtest.h>

namespace dozer::rt {
namespace {

TEST(DurationHistogram, EmptyReportsZero) {
  DurationHistogram h;
  EXPECT_EQ(h.count(), 0u);
  EXPECT_EQ(h.quantile_ns(0.5), 0);
  EXPECT_EQ(h.max_ns(), 0);
}

TEST(DurationHistogram, QuantilesAtBinResolution) {
  DurationHistogram h;
  // 90 samples of 2.5 µs (bin 2 -> upper edge 3 µs) and 10 of 40.2 µs (bin 40 -> 41 µs).
  for (int i = 0; i < 90; ++i) h.record(2500);
  for (int i = 0; i < 10; ++i) h.record(40200);
  EXPECT_EQ(h.count(), 100u);
  EXPECT_EQ(h.quantile_ns(0.5), 3000);
  EXPECT_EQ(h.quantile_ns(0.90), 3000);   // rank 90 is the last 2.5 µs sample
  EXPECT_EQ(h.quantile_ns(0.91), 40200);  // capped by max
  EXPECT_EQ(h.quantile_ns(0.99), 40200);
  EXPECT_EQ(h.max_ns(), 40200);
  EXPECT_EQ(h.min_ns(), 2500);
  EXPECT_DOUBLE_EQ(h.mean_ns(), (90 * 2500.0 + 10 * 40200.0) / 100.0);
}

TEST(DurationHistogram, OverflowBinReportsMaxAndNegativeIsMagnitude) {
  DurationHistogram h;
  h.record(-1500);       // |−1.5 µs| -> bin 1
  h.record(9'000'000);   // 9 ms: overflow bin
  EXPECT_EQ(h.quantile_ns(0.5), 2000);
  EXPECT_EQ(h.quantile_ns(1.0), 9'000'000);
  h.reset();
  EXPECT_EQ(h.count(), 0u);
}

}  // namespace
}  // namespace dozer::rt
