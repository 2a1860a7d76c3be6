// dozer::log::RateLimit — at most one log line per interval for one kind of event (a refused
// frame, a rejected tile), so a flood of bad input cannot flood the journal; the lines in between
// are counted and the next line says how many were left out. The totals belong in Health
// counters, which this does not replace. Not thread-safe: one instance per thread and kind.
// Steady clock; not for the real-time loop (it formats and logs).
#pragma once

#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdint>
#include <utility>

namespace dozer::log {

class RateLimit {
 public:
  using Clock = std::chrono::steady_clock;
  explicit RateLimit(Clock::duration interval = std::chrono::seconds(1)) : interval_(interval) {}

  // True when a line may be written at `now` (then the suppressed count restarts at 0); false
  // counts one more suppressed line.
  bool allow(Clock::time_point now = Clock::now()) {
    if (logged_ && now - last_ < interval_) {
      ++suppressed_;
      return false;
    }
    logged_ = true;
    last_ = now;
    last_suppressed_ = std::exchange(suppressed_, 0);
    return true;
  }
  // Lines left out before the one allow() just allowed.
  std::uint64_t suppressed() const { return last_suppressed_; }

  // spdlog::warn(f, args...) with " [N more since the last line]" appended when lines were left
  // out, if allowed now.
  template <typename... Args>
  void warn(spdlog::format_string_t<Args...> f, Args&&... args) {
    if (!allow()) return;
    if (last_suppressed_ == 0) {
      spdlog::warn(f, std::forward<Args>(args)...);
    } else {
      spdlog::warn("{} [{} more like it since the last line]",
                   fmt::format(f, std::forward<Args>(args)...), last_suppressed_);
    }
  }

 private:
  Clock::duration interval_;
  Clock::time_point last_{};
  bool logged_ = false;
  std::uint64_t suppressed_ = 0, last_suppressed_ = 0;
};

}  // namespace dozer::log
