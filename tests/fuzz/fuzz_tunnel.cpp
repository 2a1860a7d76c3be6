// libFuzzer target: a UDP tunnel datagram (outside input) through decode_datagram. Property: an
// accepted datagram re-encodes to a datagram that decodes to the same frames.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "dozer/can/udp_tunnel.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  using namespace dozer::can;
  std::array<Frame, tunnel::kMaxFramesPerDatagram> frames{};
  tunnel::DecodedDatagram d;
  if (tunnel::decode_datagram({data, size}, frames, d) != tunnel::DatagramError::kOk) return 0;
  if (d.count == 0 || d.count > frames.size()) std::abort();
  std::array<uint8_t, tunnel::kMaxDatagramSize> buf{};
  const std::size_t n = tunnel::encode_datagram({frames.data(), d.count}, d.sequence, buf);
  if (n != size) std::abort();
  std::array<Frame, tunnel::kMaxFramesPerDatagram> again{};
  tunnel::DecodedDatagram d2;
  if (tunnel::decode_datagram({buf.data(), n}, again, d2) != tunnel::DatagramError::kOk ||
      d2.count != d.count || d2.sequence != d.sequence) {
    std::abort();
  }
  for (std::size_t i = 0; i < d.count; ++i) {
    if (!(again[i] == frames[i])) std::abort();
  }
  return 0;
}
