#include "dozer/can/safety.hpp"

#include <array>

namespace dozer::can {
namespace {

constexpr std::array<uint8_t, 256> make_crc8_table() {
  std::array<uint8_t, 256> table{};
  for (unsigned i = 0; i < 256; ++i) {
    auto crc = static_cast<uint8_t>(i);
    for (int b = 0; b < 8; ++b) {
      crc =
          (crc & 0x80u) ? static_cast<uint8_t>((crc << 1) ^ 0x1Du) : static_cast<uint8_t>(crc << 1);
    }
    table[i] = crc;
  }
  return table;
}
constexpr std::array<uint8_t, 256> kCrc8Table = make_crc8_table();

}  // namespace

uint8_t crc8_j1850_update(uint8_t crc, std::span<const uint8_t> bytes) {
  for (const uint8_t b : bytes) crc = kCrc8Table[crc ^ b];
  return crc;
}

uint8_t crc8_j1850(std::span<const uint8_t> bytes) {
  return static_cast<uint8_t>(crc8_j1850_update(0xFF, bytes) ^ 0xFFu);
}

uint8_t safety_checksum(const Frame& f) {
  const std::array<uint8_t, 4> id_le{static_cast<uint8_t>(f.id), static_cast<uint8_t>(f.id >> 8),
                                     static_cast<uint8_t>(f.id >> 16),
                                     static_cast<uint8_t>(f.id >> 24)};
  uint8_t crc = crc8_j1850_update(0xFF, id_le);
  crc = crc8_j1850_update(crc, std::span<const uint8_t>(f.data.data(), kChecksumByte));
  return static_cast<uint8_t>(crc ^ 0xFFu);
}

void seal_safety_frame(Frame& f, uint8_t counter) {
  f.data[kCounterByte] = static_cast<uint8_t>(0xF0u | (counter & 0x0Fu));
  f.data[kChecksumByte] = safety_checksum(f);
}

const char* to_string(SafetyVerdict v) {
  switch (v) {
    case SafetyVerdict::kAccepted:
      return "accepted";
    case SafetyVerdict::kWrongFrame:
      return "wrong frame";
    case SafetyVerdict::kCorrupt:
      return "corrupt";
    case SafetyVerdict::kStale:
      return "stale";
    case SafetyVerdict::kRepeated:
      return "repeated";
    case SafetyVerdict::kSkipped:
      return "skipped";
  }
  return "?";
}

SafetyVerdict SafetyRxChecker::check(const Frame& f, int64_t now_ns) {
  if (!f.extended || f.rtr || f.dlc != 8 || f.id != config_.expected_id) {
    ++counters_.wrong_frame;
    return SafetyVerdict::kWrongFrame;
  }
  if (f.data[kChecksumByte] != safety_checksum(f)) {
    ++counters_.corrupt;
    return SafetyVerdict::kCorrupt;
  }
  const int64_t age_ns = saturating_sub_ns(now_ns, f.stamp_ns);
  if (age_ns > config_.timeout_ns || age_ns < -config_.timeout_ns) {
    ++counters_.stale;
    return SafetyVerdict::kStale;
  }
  const uint8_t counter = rolling_counter_of(f);
  const bool new_sequence =
      !has_last_ || saturating_sub_ns(f.stamp_ns, last_accepted_stamp_ns_) > config_.timeout_ns;
  if (!new_sequence) {
    const auto step = static_cast<uint8_t>((counter - last_counter_) & 0x0Fu);
    if (step == 0) {
      ++counters_.repeated;
      return SafetyVerdict::kRepeated;
    }
    if (step > config_.max_counter_step) {
      ++counters_.skipped;
      last_counter_ = counter;  // resynchronise on the sender's sequence
      return SafetyVerdict::kSkipped;
    }
  } else if (has_last_ && counter == last_counter_) {
    // The last accepted frame again after a gap: a frozen sender, not a restart (a sender's
    // counter moves with every frame; 1 in 16 restarts waits one frame longer).
    ++counters_.repeated;
    return SafetyVerdict::kRepeated;
  } else {
    ++counters_.resyncs;
  }
  has_last_ = true;
  last_counter_ = counter;
  last_accepted_stamp_ns_ = f.stamp_ns;
  ++counters_.accepted;
  return SafetyVerdict::kAccepted;
}

}  // namespace dozer::can
