#include "dozer/rt/alloc_hook.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <memory>
#include <vector>

namespace dozer::rt {
namespace {

TEST(AllocHook, CountsOperatorNewAndMalloc) {
  const std::uint64_t a = allocation_count();
  auto p = std::make_unique<int>(3);
  const std::uint64_t b = allocation_count();
  EXPECT_EQ(b - a, 1u);
  std::vector<double> v(100);
  EXPECT_EQ(allocation_count() - b, 1u);
  if (counts_malloc()) {
    const std::uint64_t c = allocation_count();
    // Through a volatile pointer so the compiler cannot elide the malloc/free pair.
    void* volatile m = std::malloc(32);
    EXPECT_EQ(allocation_count() - c, 1u);
    std::free(m);
  }
}

TEST(AllocHook, ArithmeticDoesNotCount) {
  volatile double x = 1.0;
  const std::uint64_t a = allocation_count();
  for (int i = 0; i < 1000; ++i) x = x * 1.0001;
  EXPECT_EQ(allocation_count() - a, 0u);
}

}  // namespace
}  // namespace dozer::rt
