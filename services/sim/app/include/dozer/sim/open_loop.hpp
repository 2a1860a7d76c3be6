// dozer::sim open-loop valve script: the valve commands of a run without a controller
// (dozer-sim --open-loop FILE, RunnerOptions::open_loop).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace dozer::sim {

// Open-loop valve script (--open-loop FILE): CSV with a header line `t,u` or `distance,u`, then
// rows of increasing t [s] (plant time) or distance [m] (travelled) and spool command u in
// [-1, 1]. From each row's key on, u holds until the next row (like scenario open_loop_valve);
// before the first row the valve gets no command (neutral). Lines starting with '#' and blank
// lines are ignored.
struct OpenLoopScript {
  enum class Key : std::uint8_t { kTime, kDistance };
  Key key = Key::kTime;
  std::vector<std::array<double, 2>> rows;  // (key, u), keys strictly increasing
  // The command in force at (t, distance), if any.
  std::optional<double> command(double t, double distance) const;
};
// Throws std::invalid_argument "FILE:LINE: what" on a bad header, number, range or order.
OpenLoopScript load_open_loop(const std::filesystem::path& file);
OpenLoopScript parse_open_loop(std::string_view csv, const std::string& name = "<string>");

}  // namespace dozer::sim
