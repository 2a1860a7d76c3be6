// dozer::can::Transport — the one interface through which dozer-control and dozer-sim send and
// receive CAN frames, whether on a SocketCAN interface (socketcan.hpp) or through the UDP
// loopback tunnel used where the kernel has no CAN stack (udp_tunnel.hpp).
//
// Real-time contract: send() and receive() never block, allocate, lock or throw after the
// transport is constructed; construction may throw (with the reason) and may allocate.
#pragma once

#include <cstdint>

#include "dozer/can/frame.hpp"

namespace dozer::can {

enum class SendStatus : uint8_t {
  kOk,
  kWouldBlock,  ///< the socket's send buffer is full; the frame was dropped
  kInvalid,     ///< the frame is not well formed (dlc > 8, id too large)
  kError,       ///< the OS reported an error (counted; errno kept in stats)
};

/// Counters every transport keeps; read them outside the RT path (plain copies).
struct TransportStats {
  uint64_t frames_sent = 0;
  uint64_t frames_received = 0;
  uint64_t send_would_block = 0;
  uint64_t send_errors = 0;
  uint64_t receive_errors = 0;
  int last_errno = 0;
  // SocketCAN: error frames from the controller/driver (CAN_ERR_FLAG).
  uint64_t error_frames = 0;
  uint64_t bus_off = 0;
  uint64_t controller_problems = 0;  ///< CAN_ERR_CRTL (warning/passive levels, overflows)
  uint64_t protocol_violations = 0;  ///< CAN_ERR_PROT
  uint64_t tx_timeouts = 0;          ///< CAN_ERR_TX_TIMEOUT
  uint64_t no_ack = 0;               ///< CAN_ERR_ACK
  uint64_t bus_errors = 0;           ///< CAN_ERR_BUSERROR
  uint64_t restarted = 0;            ///< CAN_ERR_RESTARTED
  // UDP tunnel: rejected datagrams by reason, and sequence gaps.
  uint64_t datagrams_sent = 0;
  uint64_t datagrams_received = 0;
  uint64_t rejected_datagrams = 0;
  uint64_t rejected_too_short = 0;
  uint64_t rejected_bad_magic = 0;
  uint64_t rejected_bad_version = 0;
  uint64_t rejected_bad_count = 0;
  uint64_t rejected_bad_frame = 0;
  uint64_t rejected_foreign_sender = 0;  ///< datagram not from the configured peer
  uint64_t sequence_gaps = 0;            ///< datagrams missing between two received ones
};

class Transport {
 public:
  virtual ~Transport() = default;
  Transport() = default;
  Transport(const Transport&) = delete;
  Transport& operator=(const Transport&) = delete;

  /// Queues one frame for transmission without blocking.
  virtual SendStatus send(const Frame& frame) = 0;
  /// Takes the next received frame if one is waiting; false when none is (drain with
  /// `while (t.receive(f)) {...}`). Error frames are counted, never returned.
  virtual bool receive(Frame& frame) = 0;
  /// A file descriptor that polls readable when receive() may return a frame.
  virtual int fd() const = 0;
  virtual const TransportStats& stats() const = 0;
};

}  // namespace dozer::can
