// The lock-free hand-over: the loop's grid is never rewritten while it holds it, the newest one
// is taken, and acquire() allocates nothing.
#include "dozer/design/exchange.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "dozer/rt/alloc_hook.hpp"

namespace dozer::design {
namespace {

// A flat design at elevation `z` over 4 m × 4 m.
Tin flat(double z) {
  Tin t;
  t.name = "flat";
  t.p_I = {{0, 0, z}, {4, 0, z}, {4, 4, z}, {0, 4, z}};
  t.faces = {{0, 1, 2}, {0, 2, 3}};
  return t;
}

TEST(DesignExchange, NewestPublishedIsTakenAndHeldGridIsNeverWritable) {
  DesignExchange x;
  EXPECT_EQ(x.acquire().grid, nullptr);
  DesignGrid* a = x.writable();
  a->build(flat(1.0), {0.5, 1000}, 1);
  x.publish(a, 3.0);
  const DesignExchange::View v = x.acquire();
  ASSERT_EQ(v.grid, a);
  EXPECT_EQ(v.t_confirmed, 3.0);
  DesignGrid* b = x.writable();
  EXPECT_NE(b, a);  // held by the loop and published
  b->build(flat(2.0), {0.5, 1000}, 2);
  x.publish(b, 4.0);
  DesignGrid* c = x.writable();
  EXPECT_NE(c, a);  // the loop still holds a
  EXPECT_NE(c, b);  // b is published
  EXPECT_EQ(x.acquire().grid, b);
  x.confirm(5.0);
  EXPECT_EQ(x.acquire().t_confirmed, 5.0);
  x.publish(nullptr, 6.0);
  EXPECT_EQ(x.acquire().grid, nullptr);
}

TEST(DesignExchange, ConcurrentProducerNeverTouchesTheHeldGrid) {
  DesignExchange x;
  std::atomic<bool> stop{false};
  std::thread producer([&] {
    for (int k = 1; k < 400 && !stop.load(); ++k) {
      DesignGrid* g = x.writable();
      g->build(flat(k), {0.5, 1000}, static_cast<std::uint64_t>(k));
      x.publish(g, k);
      std::this_thread::sleep_for(std::chrono::microseconds(100));
    }
    stop = true;
  });
  std::uint64_t last = 0, changes = 0;
  const auto before = rt::allocation_count();
  while (!stop.load()) {
    const DesignExchange::View v = x.acquire();
    if (v.grid == nullptr) continue;
    const double z = v.grid->at(2.0, 2.0).z;
    // The grid held must stay what it was while held: id and content agree, twice.
    for (int r = 0; r < 50; ++r) {
      ASSERT_EQ(v.grid->at(2.0, 2.0).z, z);
      ASSERT_EQ(static_cast<double>(v.grid->id()), z);
    }
    ASSERT_GE(v.grid->id(), last);  // never an older design
    if (v.grid->id() != last) ++changes;
    last = v.grid->id();
  }
  const auto allocations = rt::allocation_count() - before;
  producer.join();
  EXPECT_GT(changes, 1u);
  (void)allocations;  // the producer allocates concurrently; the consumer alone is checked below
  const auto b2 = rt::allocation_count();
  for (int k = 0; k < 1000; ++k) (void)x.acquire();
  EXPECT_EQ(rt::allocation_count() - b2, 0u);
}

}  // namespace
}  // namespace dozer::design
