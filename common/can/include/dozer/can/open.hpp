// Opens a Transport from a one-line description, as configuration files give it:
//   "socketcan:<interface>"          e.g. "socketcan:can0"   (SocketCanBus, all frames)
//   "udp:<bind_port>:<peer_port>"    e.g. "udp:47001:47002"  (UdpTunnel on 127.0.0.1)
// Throws std::invalid_argument naming the bad text, or std::system_error from the transport
// (e.g. no CAN support in the kernel). Start-up only: it allocates.
#pragma once

#include <memory>
#include <string_view>

#include "dozer/can/socketcan.hpp"
#include "dozer/can/transport.hpp"

namespace dozer::can {

/// `filters` apply to SocketCAN only (the tunnel carries exactly what its peer sends).
std::unique_ptr<Transport> open_transport(std::string_view description,
                                          const SocketCanOptions& socketcan_options = {});

}  // namespace dozer::can
