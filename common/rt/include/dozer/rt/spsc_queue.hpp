// Bounded lock-free single-producer / single-consumer queue for trivially copyable payloads.
// One thread calls try_push, one other thread calls try_pop; neither blocks nor allocates.
// Capacity N must be a power of two; the queue holds at most N elements.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <new>
#include <optional>
#include <type_traits>

namespace dozer::rt {

template <class T, std::size_t N>
class SpscQueue {
  static_assert(std::is_trivially_copyable_v<T>, "SpscQueue payloads must be trivially copyable");
  static_assert(N >= 2 && (N & (N - 1)) == 0, "SpscQueue capacity must be a power of two");

 public:
  static constexpr std::size_t capacity() { return N; }

  // Producer side. False when full (the element is not enqueued).
  bool try_push(const T& value) {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    const std::size_t tail = tail_.load(std::memory_order_acquire);
    if (head - tail >= N) return false;
    slots_[head & (N - 1)] = value;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  // Consumer side. False when empty (`out` untouched).
  bool try_pop(T& out) {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    const std::size_t head = head_.load(std::memory_order_acquire);
    if (tail == head) return false;
    out = slots_[tail & (N - 1)];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  // Consumer side: pops everything, keeps the newest in `out`. Returns how many were popped.
  std::size_t drain_latest(T& out) {
    std::size_t n = 0;
    while (try_pop(out)) ++n;
    return n;
  }

  // Approximate from either side (exact when the other side is idle).
  std::size_t size() const {
    return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire);
  }
  bool empty() const { return size() == 0; }

 private:
  static constexpr std::size_t kLine = 64;
  alignas(kLine) std::atomic<std::size_t> head_{0};  // written by the producer
  alignas(kLine) std::atomic<std::size_t> tail_{0};  // written by the consumer
  alignas(kLine) std::array<T, N> slots_{};
};

}  // namespace dozer::rt
