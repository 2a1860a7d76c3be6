// Rolling counter + checksum protection of safety-relevant frames (LIFT_VALVE_CMD,
// OPERATOR_JOYSTICK), and the receiver-side checker that rejects stale, repeated, out-of-sequence
// and corrupt frames (DESIGN §8).
//
// Layout (both frames): byte 6 bits 0..3 rolling counter (0..15, +1 per transmitted frame,
// wrapping 15 → 0), byte 6 bits 4..7 reserved (1s), byte 7 checksum.
// Checksum: CRC-8/SAE-J1850 (poly 0x1D, init 0xFF, no reflection, final XOR 0xFF; check value
// of "123456789" is 0x4B) over 11 bytes: the 29-bit identifier as 4 bytes little-endian (so a
// frame copied to another id fails), then data bytes 0..6 (which include the counter).
//
// Real-time contract: everything here is allocation-free, lock-free and noexcept.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>

#include "dozer/can/frame.hpp"

namespace dozer::can {

/// CRC-8/SAE-J1850 of `bytes`, continuing from `crc` (pass 0xFF to start; the final XOR is
/// applied by crc8_j1850_final).
uint8_t crc8_j1850_update(uint8_t crc, std::span<const uint8_t> bytes);
/// Complete CRC-8/SAE-J1850 of `bytes` (init 0xFF, final XOR 0xFF).
uint8_t crc8_j1850(std::span<const uint8_t> bytes);

inline constexpr uint8_t kCounterByte = 6;
inline constexpr uint8_t kChecksumByte = 7;

/// The checksum a safety frame must carry in byte 7.
uint8_t safety_checksum(const Frame& f);
/// Writes the counter (low nibble of byte 6, high nibble set to 1s) and then the checksum.
void seal_safety_frame(Frame& f, uint8_t counter);
constexpr uint8_t rolling_counter_of(const Frame& f) {
  return f.data[kCounterByte] & 0x0Fu;
}

/// a − b [ns], saturated to the int64 range. Frame stamps may come from the wire (any value), so
/// every age in the checker is taken this way: a signed overflow would be undefined behaviour,
/// and its usual wrap-around turns an absurd stamp into a fresh one.
constexpr int64_t saturating_sub_ns(int64_t a, int64_t b) {
  int64_t d = 0;
  if (__builtin_sub_overflow(a, b, &d)) {
    return b < 0 ? std::numeric_limits<int64_t>::max() : std::numeric_limits<int64_t>::min();
  }
  return d;
}

enum class SafetyVerdict : uint8_t {
  kAccepted,    ///< next in sequence (or first after start/timeout) and intact
  kWrongFrame,  ///< not an extended 8-byte data frame of the expected id
  kCorrupt,     ///< checksum mismatch
  kStale,       ///< frame stamp older than the timeout at check time (or from the future)
  kRepeated,    ///< same counter as the last accepted frame
  kSkipped,     ///< counter jumped by more than max_counter_step
};
const char* to_string(SafetyVerdict v);

struct SafetyRxConfig {
  uint32_t expected_id = 0;         ///< 29-bit id; priority bits included (exact match)
  int64_t timeout_ns = 50'000'000;  ///< a frame (or the last accepted one) older than this is stale
  uint8_t max_counter_step = 3;     ///< accepted counter increments 1..max (frames lost in between)
};

struct SafetyRxCounters {
  uint64_t accepted = 0;
  uint64_t wrong_frame = 0;
  uint64_t corrupt = 0;
  uint64_t stale = 0;
  uint64_t repeated = 0;
  uint64_t skipped = 0;
  uint64_t resyncs = 0;  ///< accepted frames that (re)started the sequence after start or timeout
};

/// Receiver side of the counter/checksum protocol. Feed every frame with the expected id in
/// arrival order; act on a frame only when check() returns kAccepted, and fall to the safe state
/// when fresh(now) turns false.
///
/// Sequence rule: with last accepted counter c, a frame with counter c' is accepted when
/// (c' − c) mod 16 ∈ [1, max_counter_step]; 0 is a repeat; a larger step is rejected as skipped
/// but becomes the new reference, so the sender is accepted again from its next frame. The first
/// frame after construction, reset() or a gap longer than the timeout starts a new sequence —
/// unless after a gap it carries the last accepted counter again (a frozen sender repeating its
/// last frame is kRepeated, never re-accepted).
class SafetyRxChecker {
 public:
  explicit SafetyRxChecker(const SafetyRxConfig& config) : config_(config) {}

  /// Judges `f` at time `now_ns` (same clock as f.stamp_ns) and counts the verdict.
  SafetyVerdict check(const Frame& f, int64_t now_ns);

  /// True while the last accepted frame is younger than the timeout (and not more than the
  /// timeout in the future of now_ns: a clock that jumped back is not fresh either).
  bool fresh(int64_t now_ns) const {
    if (!has_last_) return false;
    const int64_t age_ns = saturating_sub_ns(now_ns, last_accepted_stamp_ns_);
    return age_ns <= config_.timeout_ns && age_ns >= -config_.timeout_ns;
  }
  void reset() { has_last_ = false; }

  const SafetyRxCounters& counters() const { return counters_; }
  const SafetyRxConfig& config() const { return config_; }

 private:
  SafetyRxConfig config_;
  SafetyRxCounters counters_;
  bool has_last_ = false;
  uint8_t last_counter_ = 0;
  int64_t last_accepted_stamp_ns_ = 0;
};

/// Sender side: increments and seals. Use one per transmitted safety message.
class RollingCounter {
 public:
  /// Returns the counter for the next frame (0, 1, ..., 15, 0, ...).
  uint8_t next() {
    const uint8_t c = value_;
    value_ = static_cast<uint8_t>((value_ + 1u) & 0x0Fu);
    return c;
  }

 private:
  uint8_t value_ = 0;
};

}  // namespace dozer::can
