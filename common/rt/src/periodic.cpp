#include "dozer/rt/periodic.hpp"

#include <cerrno>
#include <ctime>

namespace dozer::rt {
namespace {
constexpr std::int64_t kNsPerS = 1'000'000'000;

timespec to_timespec(std::int64_t ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / kNsPerS);
  ts.tv_nsec = static_cast<long>(ns % kNsPerS);
  return ts;
}
}  // namespace

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
}

PeriodicTimer::PeriodicTimer(std::int64_t period_ns) : period_ns_(period_ns > 0 ? period_ns : 1) {}

void PeriodicTimer::start() { start_at(monotonic_ns() + period_ns_); }

void PeriodicTimer::start_at(std::int64_t first_deadline_ns) { deadline_ns_ = first_deadline_ns; }

std::int64_t PeriodicTimer::wait() {
  const timespec ts = to_timespec(deadline_ns_);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
  wake_ns_ = monotonic_ns();
  stats_.jitter.record(wake_ns_ - deadline_ns_);
  return wake_ns_;
}

void PeriodicTimer::end_cycle() {
  const std::int64_t done = monotonic_ns();
  stats_.compute.record(done - wake_ns_);
  ++stats_.cycles;
  deadline_ns_ += period_ns_;
  if (done > deadline_ns_) {
    ++stats_.overruns;
    // Skip the deadlines already missed: the next one is the first after `done`.
    const std::int64_t missed = (done - deadline_ns_) / period_ns_ + 1;
    stats_.skipped += static_cast<std::uint64_t>(missed);
    deadline_ns_ += missed * period_ns_;
  }
}

}  // namespace dozer::rt
