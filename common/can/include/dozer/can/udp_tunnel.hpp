// UdpTunnel — dozer::can::Transport that carries CAN frames in UDP datagrams on loopback, for
// machines whose kernel has no CAN stack (DESIGN §8). Each endpoint binds 127.0.0.1:port and
// sends to 127.0.0.1:peer_port; several frames may share one datagram.
//
// Datagram format (all integers little-endian; docs/protocols.md has the table):
//   header, 12 bytes: magic "DZCN" | version u8 = 1 | flags u8 = 0 | count u16 (1..64) |
//                     sequence u32 (per sender, +1 per datagram, wraps)
//   count records, 24 bytes each: id u32 (bit 31 = extended, bit 30 = RTR, bit 29 must be 0;
//                     identifier in bits 0..28) | dlc u8 (0..8) | flags u8 = 0 | reserved u16 = 0 |
//                     data[8] (bytes past dlc are zero) | stamp_ns i64 (sender's stamp)
// A datagram is accepted only whole: its size must be exactly 12 + 24 × count and every record
// valid; anything else is rejected and counted by reason.
//
// Real-time contract: send/receive/encode_datagram/decode_datagram do not allocate or throw;
// the constructor throws std::system_error when the socket cannot be created or bound.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "dozer/can/transport.hpp"

namespace dozer::can::tunnel {

inline constexpr std::array<uint8_t, 4> kMagic{'D', 'Z', 'C', 'N'};
inline constexpr uint8_t kVersion = 1;
inline constexpr std::size_t kHeaderSize = 12;
inline constexpr std::size_t kRecordSize = 24;
inline constexpr std::size_t kMaxFramesPerDatagram = 64;
inline constexpr std::size_t kMaxDatagramSize = kHeaderSize + kRecordSize * kMaxFramesPerDatagram;
inline constexpr uint32_t kIdExtendedFlag = 0x80000000u;
inline constexpr uint32_t kIdRtrFlag = 0x40000000u;
inline constexpr uint32_t kIdReservedFlag = 0x20000000u;

enum class DatagramError : uint8_t {
  kOk,
  kTooShort,  ///< fewer than 12 bytes
  kBadMagic,
  kBadVersion,  ///< version is not 1, or header flags are not 0
  kBadCount,    ///< count is 0 or > 64, or the size is not 12 + 24 × count
  kBadFrame,    ///< a record has dlc > 8, an id too large for its format, or nonzero reserved bits
};
const char* to_string(DatagramError e);

/// Writes `frames` (1..64, each well formed) as one datagram into `out`; returns the number of
/// bytes written, 0 when `frames` is empty/too many/ill-formed or `out` is too small.
std::size_t encode_datagram(std::span<const Frame> frames,
                            uint32_t sequence,
                            std::span<uint8_t> out);

struct DecodedDatagram {
  uint32_t sequence = 0;
  std::size_t count = 0;  ///< frames written to the output span
};

/// Validates and decodes one datagram into `frames` (capacity >= 64 recommended; a datagram
/// with more frames than the capacity is rejected as kBadCount). Frame::stamp_ns is the
/// sender's stamp.
DatagramError decode_datagram(std::span<const uint8_t> bytes,
                              std::span<Frame> frames,
                              DecodedDatagram& out);

}  // namespace dozer::can::tunnel

namespace dozer::can {

struct UdpTunnelOptions {
  uint16_t bind_port = 0;  ///< 0: an ephemeral port (read it back with local_port())
  uint16_t peer_port = 0;  ///< where send() goes; 0: no peer yet (set_peer_port later)
  /// true: received frames keep the sender's stamp; false (default): stamp_ns is the local
  /// receive time (CLOCK_REALTIME), as SocketCAN stamps frames.
  bool keep_sender_stamp = false;
  /// true: datagrams from any sender but 127.0.0.1:peer_port are rejected and counted
  /// (rejected_foreign_sender). open_transport() sets it: services take their configured peer only.
  bool only_from_peer = false;
};

class UdpTunnel final : public Transport {
 public:
  explicit UdpTunnel(const UdpTunnelOptions& options);
  ~UdpTunnel() override;

  /// One frame, one datagram.
  SendStatus send(const Frame& frame) override;
  /// Up to 64 frames in one datagram (a batch larger than that is split).
  SendStatus send_batch(std::span<const Frame> frames);
  bool receive(Frame& frame) override;
  int fd() const override { return fd_; }
  const TransportStats& stats() const override { return stats_; }

  uint16_t local_port() const { return local_port_; }
  void set_peer_port(uint16_t port) { options_.peer_port = port; }

 private:
  SendStatus send_datagram(std::span<const Frame> frames);

  UdpTunnelOptions options_;
  int fd_ = -1;
  uint16_t local_port_ = 0;
  uint32_t tx_sequence_ = 0;
  bool has_rx_sequence_ = false;
  uint32_t rx_sequence_ = 0;
  TransportStats stats_;
  std::array<Frame, tunnel::kMaxFramesPerDatagram> rx_frames_{};
  std::size_t rx_count_ = 0;
  std::size_t rx_next_ = 0;
  int64_t rx_stamp_ns_ = 0;
};

}  // namespace dozer::can
