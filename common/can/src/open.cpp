#include "dozer/can/open.hpp"

#include <charconv>
#include <stdexcept>
#include <string>

#include "dozer/can/udp_tunnel.hpp"

namespace dozer::can {
namespace {

uint16_t parse_port(std::string_view s, std::string_view whole) {
  unsigned v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || r.ec != std::errc() || r.ptr != s.data() + s.size() || v > 65535) {
    throw std::invalid_argument("CAN transport '" + std::string(whole) + "': bad port '" +
                                std::string(s) + "'");
  }
  return static_cast<uint16_t>(v);
}

}  // namespace

std::unique_ptr<Transport> open_transport(std::string_view description,
                                          const SocketCanOptions& socketcan_options) {
  constexpr std::string_view kSocketCan = "socketcan:";
  constexpr std::string_view kUdp = "udp:";
  if (description.starts_with(kSocketCan)) {
    const std::string ifname(description.substr(kSocketCan.size()));
    return std::make_unique<SocketCanBus>(ifname, socketcan_options);
  }
  if (description.starts_with(kUdp)) {
    const std::string_view rest = description.substr(kUdp.size());
    const std::size_t colon = rest.find(':');
    if (colon == std::string_view::npos) {
      throw std::invalid_argument("CAN transport '" + std::string(description) +
                                  "': expected udp:<bind_port>:<peer_port>");
    }
    UdpTunnelOptions o;
    o.bind_port = parse_port(rest.substr(0, colon), description);
    o.peer_port = parse_port(rest.substr(colon + 1), description);
    o.only_from_peer = true;  // a service takes frames from its configured peer only
    return std::make_unique<UdpTunnel>(o);
  }
  throw std::invalid_argument("CAN transport '" + std::string(description) +
                              "': expected socketcan:<interface> or udp:<bind_port>:<peer_port>");
}

}  // namespace dozer::can
