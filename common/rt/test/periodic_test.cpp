#include "dozer/rt/periodic.hpp"

#include <gtest/gtest.h>

#include "dozer/rt/realtime.hpp"

namespace dozer::rt {
namespace {

TEST(PeriodicTimer, DeadlinesAreAbsoluteAndNeverEarly) {
  constexpr std::int64_t kPeriod = 2'000'000;  // 2 ms
  PeriodicTimer t(kPeriod);
  const std::int64_t t0 = monotonic_ns();
  t.start_at(t0 + kPeriod);
  std::int64_t first = 0, last = 0;
  for (int i = 0; i < 20; ++i) {
    const std::int64_t deadline = t.deadline_ns();
    const std::int64_t now = t.wait();
    EXPECT_GE(now, deadline) << "woke before its deadline at cycle " << i;
    if (i == 0) first = now;
    last = now;
    t.end_cycle();
  }
  EXPECT_EQ(t.stats().cycles, 20u);
  EXPECT_EQ(t.stats().jitter.count(), 20u);
  // Absolute deadlines: cycle 19 is due 19 periods after cycle 0, whatever the work took.
  // (No timing assertion beyond "not early": wake-up latency depends on the machine.)
  EXPECT_GE(last - first, 19 * kPeriod - t.stats().jitter.max_ns());
}

TEST(PeriodicTimer, OverrunSkipsMissedDeadlines) {
  constexpr std::int64_t kPeriod = 1'000'000;
  PeriodicTimer t(kPeriod);
  // A first deadline 10 periods in the past: the "work" of that cycle ends ~10 periods late.
  const std::int64_t now = monotonic_ns();
  t.start_at(now - 10 * kPeriod);
  t.wait();  // returns at once
  t.end_cycle();
  EXPECT_EQ(t.stats().overruns, 1u);
  EXPECT_GE(t.stats().skipped, 9u);
  EXPECT_GT(t.deadline_ns(), now) << "the next deadline lies in the future, no burst";
}

TEST(Realtime, HelpersReportOutcomeWithMessage) {
  // Either outcome is legitimate here (depends on privileges); the message must say which.
  const SetupResult fifo = set_fifo_priority(10);
  if (fifo.ok) {
    EXPECT_NE(fifo.message.find("SCHED_FIFO"), std::string::npos);
    set_fifo_priority(0);
  } else {
    EXPECT_NE(fifo.message.find("WARNING"), std::string::npos);
    EXPECT_NE(fifo.message.find("CAP_SYS_NICE"), std::string::npos);
  }
  prefault_stack(64 * 1024);
}

}  // namespace
}  // namespace dozer::rt
