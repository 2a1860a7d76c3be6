// Shared between the codec's version 1/2 part (codec.cpp) and version 3 (codec_v3.cpp).
#pragma once

#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <span>
#include <string>
#include <vector>

#include "dozer/maptile/codec.hpp"

namespace dozer::maptile::internal {

inline constexpr std::uint8_t kMagic[4] = {'D', 'Z', 'M', 'T'};
inline constexpr double kZMax = 2e6;  // [m] |z| accepted by the encoder
inline constexpr std::int64_t kZMaxMm = 2'000'000'000;

__attribute__((format(printf, 1, 2))) inline std::string format(const char* fmt, ...) {
  char buf[200];
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, args);
  va_end(args);
  return buf;
}

inline Result fail(Error e, std::string detail) { return Result{e, std::move(detail)}; }

inline void put_u16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
inline void put_u32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline std::uint16_t get_u16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
inline std::uint32_t get_u32(const std::uint8_t* p) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(p[i]) << (8 * i);
  return v;
}

// A validated, quantized tile (what every encoder version starts from).
struct Quantized {
  std::size_t nx = 0, ny = 0, n = 0;
  std::uint32_t observed = 0;
  std::int64_t base_mm = 0;            // round(1000·min observed z)
  std::int64_t age_base = 0;           // smallest observed age code (0 when none observed)
  unsigned var_codes_per_octave = 16;
  std::vector<std::uint8_t> seen;      // 1 = observed, per cell
  std::vector<std::int64_t> z;         // [mm] above base_mm (observed cells; 0 elsewhere)
  std::vector<std::int64_t> var;       // variance codes
  std::vector<std::int64_t> age;       // age codes − age_base
};

// Checks `tile` and fills `q` (kBadInput naming the cell and value on failure).
Result quantize(const TileLayers& tile, unsigned var_codes_per_octave, Quantized& q);

// The variance code → float table of one precision (8 or 16 codes per octave).
const std::vector<float>& variance_table(unsigned codes_per_octave);

// Version 3 (range coder with context modelling): encode after quantize(); decode after the
// common checks of size, checksum, magic and version.
Result encode_v3(const Quantized& q, std::vector<std::uint8_t>& data, EncodeStats* stats);
Result decode_v3(std::span<const std::uint8_t> data, TileLayers& out, std::uint16_t expected_x,
                 std::uint16_t expected_y);

}  // namespace dozer::maptile::internal
