// CAN traffic as a candump log (the format of can-utils `candump -l`, which canplayer, python-can's
// CanutilsLogReader, SavvyCAN and most CAN tools read):
//   (1700000000.123456) can0 18FEF100#0102030405060708
// One frame per line: its stamp [s since the Unix epoch, µs resolution], the interface name, the
// identifier in hex (3 digits standard, 8 digits extended), '#', the data bytes in hex ("R" for a
// remote frame). Decode the signals with config/can/dozer.dbc. dozer-sim writes one with
// --candump (docs/simulator.md "CAN log"); tests/sim/candump_test.py reads it with python-can.
#pragma once

#include <cstddef>
#include <cstdint>
#include <fstream>
#include <optional>
#include <string>
#include <string_view>

#include "dozer/can/frame.hpp"

namespace dozer::can {

// Longest line format_candump writes (without a terminating NUL), for a 15-character interface.
inline constexpr std::size_t kCandumpLineMax = 64;

// Writes the line of `f` (with its '\n') into `out` [cap bytes]; returns its length, or 0 when
// it does not fit, the frame is not well formed or its stamp is before the epoch. No allocation.
std::size_t format_candump(const Frame& f, std::string_view iface, char* out, std::size_t cap);

// One line back into a frame (stamp_ns from the line, µs resolution) and its interface; nullopt
// when the line is not of this format.
std::optional<Frame> parse_candump(std::string_view line, std::string* iface = nullptr);

// A candump log file, written through a buffer. Not for the 5 ms loop (file I/O).
class CandumpWriter {
 public:
  // Throws std::runtime_error naming the file when it cannot be created.
  explicit CandumpWriter(const std::string& path);
  void write(const Frame& f, std::string_view iface);
  void flush() { file_.flush(); }
  std::uint64_t frames() const { return frames_; }

 private:
  std::ofstream file_;
  std::uint64_t frames_ = 0;
};

}  // namespace dozer::can
