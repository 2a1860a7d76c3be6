// dozer::can::Frame — one classic CAN 2.0 frame as every transport and codec sees it, plus the
// SAE J1939 29-bit identifier helpers (priority, PGN, source address).
//
// Real-time contract: everything here is constexpr or trivially copyable; nothing allocates.
#pragma once

#include <array>
#include <cstdint>

namespace dozer::can {

/// A classic CAN frame (no CAN FD). `data` bytes beyond `dlc` are unspecified.
struct Frame {
  uint32_t id = 0;        ///< 11-bit (standard) or 29-bit (extended) identifier, no flag bits
  bool extended = false;  ///< true: 29-bit identifier (J1939 always uses these)
  bool rtr = false;       ///< remote transmission request (never used by dozer's messages)
  uint8_t dlc = 0;        ///< data length code 0..8 [bytes]
  std::array<uint8_t, 8> data{};
  int64_t stamp_ns =
      0;  ///< receive (or, for a frame about to be sent, creation) time [ns since Unix epoch]
};

inline constexpr uint32_t kStandardIdMask = 0x7FFu;
inline constexpr uint32_t kExtendedIdMask = 0x1FFFFFFFu;

/// True when the identifier fits its format and dlc <= 8.
constexpr bool is_well_formed(const Frame& f) {
  return f.dlc <= 8 && f.id <= (f.extended ? kExtendedIdMask : kStandardIdMask);
}

constexpr bool operator==(const Frame& a, const Frame& b) {
  if (a.id != b.id || a.extended != b.extended || a.rtr != b.rtr || a.dlc != b.dlc ||
      a.stamp_ns != b.stamp_ns) {
    return false;
  }
  for (uint8_t i = 0; i < a.dlc && i < 8; ++i) {
    if (a.data[i] != b.data[i]) return false;
  }
  return true;
}

// --- SAE J1939 identifier layout (J1939-21) -----------------------------------------------
// bits 28..26 priority (0 highest), 25 EDP (always 0 here), 24 DP, 23..16 PDU format (PF),
// 15..8 PDU specific (PS: destination address when PF < 240, group extension otherwise),
// 7..0 source address.

/// Parameter group number (18 bits: EDP, DP, PF, PS). For PDU1 (PF < 240) the PS byte is a
/// destination address and is not part of the PGN.
constexpr uint32_t pgn_of(uint32_t id) {
  const uint32_t pf = (id >> 16) & 0xFFu;
  const uint32_t pgn = (id >> 8) & 0x3FFFFu;
  return pf < 240u ? (pgn & 0x3FF00u) : pgn;
}
constexpr uint8_t source_address_of(uint32_t id) {
  return static_cast<uint8_t>(id & 0xFFu);
}
constexpr uint8_t priority_of(uint32_t id) {
  return static_cast<uint8_t>((id >> 26) & 0x7u);
}

/// 29-bit identifier for a PDU2 (broadcast, PF >= 240) PGN. `destination` is used only for
/// PDU1 PGNs (PF < 240).
constexpr uint32_t j1939_id(uint8_t priority,
                            uint32_t pgn,
                            uint8_t source_address,
                            uint8_t destination = 0xFF) {
  const uint32_t pf = (pgn >> 8) & 0xFFu;
  uint32_t pgn_bits = pgn & 0x3FFFFu;
  if (pf < 240u) pgn_bits = (pgn_bits & 0x3FF00u) | destination;
  return (static_cast<uint32_t>(priority & 0x7u) << 26) | (pgn_bits << 8) | source_address;
}

}  // namespace dozer::can
