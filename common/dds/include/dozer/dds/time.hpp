#pragma once
// Conversions between interface time (int64 ns since the Unix epoch, DESIGN §4) and
// builtin_interfaces::msg::Time, and the wall clock used by service shells (never by cores).

#include <chrono>
#include <cstdint>

#include "builtin_interfaces/msg/Time.h"

namespace dozer::dds {

inline builtin_interfaces::msg::Time to_msg(int64_t ns) {
  builtin_interfaces::msg::Time t;
  int64_t sec = ns / 1'000'000'000;
  int64_t rem = ns % 1'000'000'000;
  if (rem < 0) {
    rem += 1'000'000'000;
    --sec;
  }
  t.sec(static_cast<int32_t>(sec));
  t.nanosec(static_cast<uint32_t>(rem));
  return t;
}

inline int64_t to_ns(const builtin_interfaces::msg::Time& t) {
  return static_cast<int64_t>(t.sec()) * 1'000'000'000 + static_cast<int64_t>(t.nanosec());
}

// [s] since the Unix epoch, as a double (for ages and differences, not for exact stamps).
inline double to_seconds(const builtin_interfaces::msg::Time& t) { return t.sec() + 1e-9 * t.nanosec(); }

// Wall-clock now [ns since the Unix epoch]; for shells only, cores take time as input.
inline int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace dozer::dds
