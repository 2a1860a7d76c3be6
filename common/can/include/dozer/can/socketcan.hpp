// SocketCanBus — dozer::can::Transport on a Linux SocketCAN interface (PF_CAN, SOCK_RAW,
// CAN_RAW) with kernel receive filters (CAN_RAW_FILTER) and error frames (CAN_RAW_ERR_FILTER)
// that are counted by class in TransportStats.
//
// The constructor throws std::system_error naming the interface and the errno text when the
// kernel has no CAN support (EAFNOSUPPORT), the interface does not exist (ENODEV) or bind fails.
// There is no fallback: use UdpTunnel explicitly where there is no CAN stack.
//
// The pure conversion helpers (to/from struct can_frame, filter construction, error-frame
// classification) are exposed so they can be unit-tested on machines without CAN.
#pragma once

#include <linux/can.h>
#include <linux/can/error.h>

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "dozer/can/transport.hpp"

namespace dozer::can {

/// A receive filter: a frame passes when (frame.id & mask) == (id & mask) and its format
/// (standard/extended) matches.
struct RxFilter {
  uint32_t id = 0;
  uint32_t mask = 0;
  bool extended = true;
};

/// Passes every extended frame of `pgn` from any source address (for PDU1 PGNs, to any
/// destination), whatever its priority.
RxFilter pgn_filter(uint32_t pgn);
/// Passes exactly this 29-bit id except for its priority bits.
RxFilter id_filter_any_priority(uint32_t id);

struct can_filter to_kernel_filter(const RxFilter& f);
struct can_frame to_can_frame(const Frame& f);
/// Converts a received data frame; `stamp_ns` becomes Frame::stamp_ns.
Frame from_can_frame(const struct can_frame& cf, int64_t stamp_ns);

/// Error classes present in an error frame (can_id has CAN_ERR_FLAG), as bits of can_id.
struct ErrorFrameInfo {
  bool tx_timeout = false;
  bool lost_arbitration = false;
  bool controller = false;
  bool protocol = false;
  bool transceiver = false;
  bool no_ack = false;
  bool bus_off = false;
  bool bus_error = false;
  bool restarted = false;
};
ErrorFrameInfo classify_error_frame(const struct can_frame& cf);
/// Adds one error frame's classes to the stats counters.
void count_error_frame(const ErrorFrameInfo& e, TransportStats& stats);

struct SocketCanOptions {
  std::vector<RxFilter> filters;  ///< empty: receive everything
  /// CAN_ERR_* classes to receive as error frames (CAN_RAW_ERR_FILTER).
  uint32_t error_mask = CAN_ERR_TX_TIMEOUT | CAN_ERR_CRTL | CAN_ERR_PROT | CAN_ERR_ACK |
                        CAN_ERR_BUSOFF | CAN_ERR_BUSERROR | CAN_ERR_RESTARTED;
  bool receive_own_messages = false;  ///< CAN_RAW_RECV_OWN_MSGS
};

class SocketCanBus final : public Transport {
 public:
  /// Opens `interface_name` (e.g. "can0", "vcan0"). Throws std::system_error (see above).
  explicit SocketCanBus(const std::string& interface_name, const SocketCanOptions& options = {});
  ~SocketCanBus() override;

  SendStatus send(const Frame& frame) override;
  /// Frame::stamp_ns is the kernel receive timestamp (SO_TIMESTAMPNS, CLOCK_REALTIME).
  bool receive(Frame& frame) override;
  int fd() const override { return fd_; }
  const TransportStats& stats() const override { return stats_; }
  const std::string& interface_name() const { return name_; }

 private:
  std::string name_;
  int fd_ = -1;
  TransportStats stats_;
};

}  // namespace dozer::can
