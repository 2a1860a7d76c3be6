#include "dozer/rt/spsc_queue.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <thread>

namespace dozer::rt {
namespace {

struct Sample {
  std::uint64_t seq;
  double value;
};

TEST(SpscQueue, FifoOrderAndBounds) {
  SpscQueue<Sample, 4> q;
  EXPECT_TRUE(q.empty());
  for (std::uint64_t i = 0; i < 4; ++i) EXPECT_TRUE(q.try_push({i, 0.5 * static_cast<double>(i)}));
  EXPECT_FALSE(q.try_push({99, 0.0})) << "full at capacity 4";
  Sample s{};
  for (std::uint64_t i = 0; i < 4; ++i) {
    ASSERT_TRUE(q.try_pop(s));
    EXPECT_EQ(s.seq, i);
  }
  EXPECT_FALSE(q.try_pop(s));
}

TEST(SpscQueue, DrainLatestKeepsNewest) {
  SpscQueue<Sample, 8> q;
  for (std::uint64_t i = 0; i < 5; ++i) q.try_push({i, 0.0});
  Sample s{};
  EXPECT_EQ(q.drain_latest(s), 5u);
  EXPECT_EQ(s.seq, 4u);
  EXPECT_TRUE(q.empty());
}

TEST(SpscQueue, TwoThreadsTransferEverythingInOrder) {
  SpscQueue<Sample, 64> q;
  constexpr std::uint64_t kN = 200000;
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kN;) {
      if (q.try_push({i, 0.0})) ++i;
    }
  });
  std::uint64_t expected = 0;
  bool in_order = true;
  Sample s{};
  while (expected < kN) {
    if (q.try_pop(s)) {
      in_order = in_order && (s.seq == expected);
      ++expected;
    }
  }
  producer.join();
  EXPECT_TRUE(in_order);
  EXPECT_EQ(expected, kN);
}

}  // namespace
}  // namespace dozer::rt
