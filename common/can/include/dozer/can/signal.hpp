// Bit-level signal packing for dozer's CAN messages, the way config/can/dozer.dbc describes them:
// Intel (little-endian) byte order as in SAE J1939, unsigned raw values, physical = raw * factor
// + offset, and the J1939 "parameter ranges" (J1939-71) that mark a raw value as valid, an error
// indicator or "not available".
//
// Real-time contract: all functions are constexpr/noexcept, allocation-free.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <string_view>

namespace dozer::can {

/// How a raw value is judged. J1939-71 reserves the top of each range:
///  - kMeasured 8 bit: 0..0xFA valid, 0xFB..0xFD reserved, 0xFE error, 0xFF not available;
///    16 bit: 0..0xFAFF valid, 0xFB00..0xFDFF reserved, 0xFExx error, 0xFFxx not available.
///  - kDiscrete (2 bit): 0, 1 valid, 2 error, 3 not available.
///  - kEnum (4 bit): 0..13 valid, 14 error, 15 not available.
///  - kRaw: every raw value is valid (rolling counters, checksums, wrapping counts).
enum class SignalKind : uint8_t { kMeasured, kDiscrete, kEnum, kRaw };

/// Why a raw value was not accepted.
enum class RawStatus : uint8_t { kValid, kError, kNotAvailable };

/// One signal of a message. Units are those of the DBC (e.g. deg/s, bar, rpm); the typed
/// codecs in messages.hpp convert to SI.
struct SignalSpec {
  std::string_view name;  ///< DBC signal name
  uint8_t start_bit;      ///< Intel: bit position of the LSB, byte k holds bits 8k..8k+7
  uint8_t length;         ///< [bits], 1..32
  double factor;          ///< physical units per raw count
  double offset;          ///< physical value of raw 0
  double min;             ///< smallest physical value (DBC [min|max]); encode clamps to it
  double max;             ///< largest physical value; encode clamps to it
  SignalKind kind;
  std::string_view unit;  ///< DBC unit string
  bool optional;          ///< a "not available" value does not reject the frame
};

/// One message of the DBC.
struct MessageSpec {
  std::string_view name;  ///< DBC message name
  uint32_t id;            ///< 29-bit J1939 identifier (priority, PGN, source address)
  uint8_t dlc;            ///< [bytes]
  uint16_t period_ms;     ///< nominal transmit period [ms]
  std::string_view sender;
  std::span<const SignalSpec> signals;
};

constexpr uint64_t raw_mask(uint8_t length) {
  return length >= 64 ? ~uint64_t{0} : ((uint64_t{1} << length) - 1u);
}

/// Writes `raw` (masked to `length` bits) at Intel `start_bit` into `data`.
constexpr void put_bits(std::array<uint8_t, 8>& data,
                        uint8_t start_bit,
                        uint8_t length,
                        uint64_t raw) {
  for (uint8_t i = 0; i < length; ++i) {
    const unsigned bit = start_bit + i;
    const auto byte_mask = static_cast<uint8_t>(1u << (bit % 8));
    if ((raw >> i) & 1u) {
      data[bit / 8] = static_cast<uint8_t>(data[bit / 8] | byte_mask);
    } else {
      data[bit / 8] = static_cast<uint8_t>(data[bit / 8] & ~byte_mask);
    }
  }
}

/// Reads `length` bits at Intel `start_bit` from `data`.
constexpr uint64_t get_bits(const std::array<uint8_t, 8>& data, uint8_t start_bit, uint8_t length) {
  uint64_t raw = 0;
  for (uint8_t i = 0; i < length; ++i) {
    const unsigned bit = start_bit + i;
    raw |= static_cast<uint64_t>((data[bit / 8] >> (bit % 8)) & 1u) << i;
  }
  return raw;
}

/// Largest raw value that carries data for a signal of this kind and length.
constexpr uint64_t max_valid_raw(SignalKind kind, uint8_t length) {
  switch (kind) {
    case SignalKind::kMeasured:
      // 0xFA, 0xFAFF, 0xFAFFFF, 0xFAFFFFFF: the top byte stops at 0xFA.
      return length < 8 ? raw_mask(length) : (raw_mask(length) - (uint64_t{0x05} << (length - 8)));
    case SignalKind::kDiscrete:
      return 1;
    case SignalKind::kEnum:
      return 13;
    case SignalKind::kRaw:
      return raw_mask(length);
  }
  return 0;
}

constexpr RawStatus classify_raw(const SignalSpec& s, uint64_t raw) {
  if (raw <= max_valid_raw(s.kind, s.length)) return RawStatus::kValid;
  switch (s.kind) {
    case SignalKind::kMeasured: {
      const uint64_t top = raw >> (s.length - 8);  // measured signals are >= 8 bits
      return top == 0xFF ? RawStatus::kNotAvailable : RawStatus::kError;
    }
    case SignalKind::kDiscrete:
      return raw == 3 ? RawStatus::kNotAvailable : RawStatus::kError;
    case SignalKind::kEnum:
      return raw == 15 ? RawStatus::kNotAvailable : RawStatus::kError;
    case SignalKind::kRaw:
      break;
  }
  return RawStatus::kValid;
}

/// Physical value → raw: clamped to [min, max], rounded to the nearest count. NaN encodes as
/// the "not available" raw value so a receiver rejects it rather than acting on a number.
inline uint64_t to_raw(const SignalSpec& s, double physical) {
  if (std::isnan(physical)) return raw_mask(s.length);
  const double clamped = std::fmin(std::fmax(physical, s.min), s.max);
  double counts = std::nearbyint((clamped - s.offset) / s.factor);
  // Rounding may step one count past the clamp limit; step back inside.
  if (counts * s.factor + s.offset > s.max + 1e-12 * std::fabs(s.max)) counts -= 1.0;
  if (counts < 0.0) counts = 0.0;
  const auto top = static_cast<double>(max_valid_raw(s.kind, s.length));
  if (counts > top) counts = top;
  return static_cast<uint64_t>(counts);
}

inline double to_physical(const SignalSpec& s, uint64_t raw) {
  return static_cast<double>(raw) * s.factor + s.offset;
}

}  // namespace dozer::can
