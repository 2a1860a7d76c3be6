// Reading what dozer-spy prints in tests: one JSON line per sample, {"_topic": ..., "data":
// {...}} (docs/spy.md), and the fields the integration and fault tests look at. Missing
// numbers read NaN and missing booleans false, so a test's comparison fails instead of the
// reader throwing.
#pragma once

#include <string_view>
#include <vector>

#include "json.hpp"
#include "process.hpp"

namespace dozer::itest {

// A sample's "data" member, or the value itself when it has none.
const JsonValue& sample_data(const JsonValue& line);
// The number `key` of an object (NaN when absent or when `v` is null).
double number(const JsonValue& v, std::string_view key);
double number(const JsonValue* v, std::string_view key);
// The boolean `key` of an object (false when absent).
bool flag(const JsonValue& v, std::string_view key);
// A named entry of Health's `counters` or `gauges` (`list`), NaN when absent.
double named(const JsonValue& health, std::string_view list, std::string_view name);

// Every sample the spy printed on stdout so far (at or after `after`), with the time its line
// arrived.
struct SpySample {
  Clock::time_point arrived;
  JsonValue data;
};
std::vector<SpySample> spy_samples(const Process& spy, Clock::time_point after = {});

// ControlStatus MODE_* as text ("?" outside), and whether it is one of the AUTO modes.
const char* mode_name(int mode);
inline bool is_auto(int mode) { return mode == 2 || mode == 3; }

// [ms] from a to b.
inline double ms_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

}  // namespace dozer::itest
