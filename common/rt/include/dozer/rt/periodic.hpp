// A periodic loop on absolute deadlines: clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME), so
// the period does not drift with the work's duration. Each cycle records the wake-up jitter
// (|wake - deadline|), the compute time (wake to end of work) and overruns (work ending after
// the next deadline; the loop then skips the missed deadlines instead of bursting).
//
//   PeriodicTimer timer(5'000'000);           // 5 ms
//   timer.start();
//   while (!stop) {
//     const std::int64_t now_ns = timer.wait();  // sleeps until the next deadline
//     step(now_ns);
//     timer.end_cycle();                         // compute time, overrun check
//   }
//
// wait() and end_cycle() are real-time safe (no allocation, lock or exception). Times are
// CLOCK_MONOTONIC nanoseconds.
#pragma once

#include <atomic>
#include <cstdint>

#include "dozer/rt/stats.hpp"

namespace dozer::rt {

// CLOCK_MONOTONIC now [ns].
std::int64_t monotonic_ns();

class PeriodicTimer {
 public:
  explicit PeriodicTimer(std::int64_t period_ns);

  // First deadline = now + period.
  void start();
  void start_at(std::int64_t first_deadline_ns);
  // Sleeps until the current deadline (returns at once when it has passed), records the jitter,
  // and returns the wake-up time [ns].
  std::int64_t wait();
  // Records the compute time since the last wake-up; when the work ran past the next deadline,
  // counts an overrun and moves the next deadline forward by whole periods past now.
  void end_cycle();

  std::int64_t period_ns() const { return period_ns_; }
  std::int64_t deadline_ns() const { return deadline_ns_; }
  const LoopStats& stats() const { return stats_; }
  LoopStats& stats() { return stats_; }

 private:
  std::int64_t period_ns_;
  std::int64_t deadline_ns_ = 0;
  std::int64_t wake_ns_ = 0;
  LoopStats stats_;
};

// Runs step(now_ns) every period until `stop` becomes true. Returns the loop's statistics.
template <class Step>
LoopStats run_periodic(std::int64_t period_ns, const std::atomic<bool>& stop, Step&& step) {
  PeriodicTimer timer(period_ns);
  timer.start();
  while (!stop.load(std::memory_order_relaxed)) {
    const std::int64_t now = timer.wait();
    step(now);
    timer.end_cycle();
  }
  return timer.stats();
}

}  // namespace dozer::rt
