#include "dozer/rt/usage.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <memory>

namespace dozer::rt {
namespace {

TEST(Usage, ThreadCpuTimeGrowsWithWorkAndIsWithinTheProcesss) {
  const double t0 = thread_cpu_seconds();
  const double p0 = process_cpu_seconds();
  volatile double sink = 0.0;
  while (thread_cpu_seconds() - t0 < 0.02) sink = sink + 1.0;
  const double dt = thread_cpu_seconds() - t0;
  EXPECT_GE(dt, 0.02);
  EXPECT_LT(dt, 1.0);
  EXPECT_GE(process_cpu_seconds() - p0, 0.9 * dt);
}

TEST(Usage, ResidentSetGrowsWhenPagesAreTouched) {
  const std::size_t before = resident_bytes();
  ASSERT_GT(before, 0U);
  constexpr std::size_t kBytes = 32 << 20;  // 32 MiB, every page written
  std::unique_ptr<char[]> block(new char[kBytes]);
  std::memset(block.get(), 1, kBytes);
  const std::size_t after = resident_bytes();
  EXPECT_GE(after, before + kBytes / 2);
  EXPECT_GE(peak_resident_bytes(), after / 2);
  EXPECT_EQ(block[kBytes - 1], 1);
}

}  // namespace
}  // namespace dozer::rt
