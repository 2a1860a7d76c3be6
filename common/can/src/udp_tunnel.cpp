#include "dozer/can/udp_tunnel.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <string>
#include <system_error>

namespace dozer::can::tunnel {
namespace {

void put_u16(uint8_t* p, uint16_t v) {
  p[0] = static_cast<uint8_t>(v);
  p[1] = static_cast<uint8_t>(v >> 8);
}
void put_u32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}
void put_u64(uint8_t* p, uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}
uint16_t get_u16(const uint8_t* p) {
  return static_cast<uint16_t>(p[0] | (p[1] << 8));
}
uint32_t get_u32(const uint8_t* p) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(p[i]) << (8 * i);
  return v;
}
uint64_t get_u64(const uint8_t* p) {
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<uint64_t>(p[i]) << (8 * i);
  return v;
}

}  // namespace

const char* to_string(DatagramError e) {
  switch (e) {
    case DatagramError::kOk:
      return "ok";
    case DatagramError::kTooShort:
      return "too short";
    case DatagramError::kBadMagic:
      return "bad magic";
    case DatagramError::kBadVersion:
      return "bad version";
    case DatagramError::kBadCount:
      return "bad count";
    case DatagramError::kBadFrame:
      return "bad frame";
  }
  return "?";
}

std::size_t encode_datagram(std::span<const Frame> frames,
                            uint32_t sequence,
                            std::span<uint8_t> out) {
  if (frames.empty() || frames.size() > kMaxFramesPerDatagram) return 0;
  const std::size_t size = kHeaderSize + kRecordSize * frames.size();
  if (out.size() < size) return 0;
  for (const Frame& f : frames) {
    if (!is_well_formed(f)) return 0;
  }
  uint8_t* p = out.data();
  std::memcpy(p, kMagic.data(), 4);
  p[4] = kVersion;
  p[5] = 0;
  put_u16(p + 6, static_cast<uint16_t>(frames.size()));
  put_u32(p + 8, sequence);
  p += kHeaderSize;
  for (const Frame& f : frames) {
    uint32_t id = f.id;
    if (f.extended) id |= kIdExtendedFlag;
    if (f.rtr) id |= kIdRtrFlag;
    put_u32(p, id);
    p[4] = f.dlc;
    p[5] = 0;
    put_u16(p + 6, 0);
    std::memset(p + 8, 0, 8);
    std::memcpy(p + 8, f.data.data(), f.dlc);
    put_u64(p + 16, static_cast<uint64_t>(f.stamp_ns));
    p += kRecordSize;
  }
  return size;
}

DatagramError decode_datagram(std::span<const uint8_t> bytes,
                              std::span<Frame> frames,
                              DecodedDatagram& out) {
  if (bytes.size() < kHeaderSize) return DatagramError::kTooShort;
  const uint8_t* p = bytes.data();
  if (std::memcmp(p, kMagic.data(), 4) != 0) return DatagramError::kBadMagic;
  if (p[4] != kVersion || p[5] != 0) return DatagramError::kBadVersion;
  const std::size_t count = get_u16(p + 6);
  if (count == 0 || count > kMaxFramesPerDatagram || count > frames.size() ||
      bytes.size() != kHeaderSize + kRecordSize * count) {
    return DatagramError::kBadCount;
  }
  const uint32_t sequence = get_u32(p + 8);
  p += kHeaderSize;
  for (std::size_t i = 0; i < count; ++i, p += kRecordSize) {
    const uint32_t raw_id = get_u32(p);
    const uint8_t dlc = p[4];
    const bool extended = (raw_id & kIdExtendedFlag) != 0;
    const uint32_t id = raw_id & ~(kIdExtendedFlag | kIdRtrFlag);
    if ((raw_id & kIdReservedFlag) != 0 || dlc > 8 || p[5] != 0 || get_u16(p + 6) != 0 ||
        id > (extended ? kExtendedIdMask : kStandardIdMask)) {
      return DatagramError::kBadFrame;
    }
    Frame& f = frames[i];
    f.id = id;
    f.extended = extended;
    f.rtr = (raw_id & kIdRtrFlag) != 0;
    f.dlc = dlc;
    std::memcpy(f.data.data(), p + 8, 8);
    f.stamp_ns = static_cast<int64_t>(get_u64(p + 16));
  }
  out.sequence = sequence;
  out.count = count;
  return DatagramError::kOk;
}

}  // namespace dozer::can::tunnel

namespace dozer::can {
namespace {

[[noreturn]] void throw_errno(int err, const std::string& what) {
  throw std::system_error(err, std::generic_category(), "UdpTunnel: " + what);
}

sockaddr_in loopback(uint16_t port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  return a;
}

int64_t realtime_now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace

UdpTunnel::UdpTunnel(const UdpTunnelOptions& options) : options_(options) {
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw_errno(errno, "socket(AF_INET, SOCK_DGRAM) failed");
  sockaddr_in addr = loopback(options.bind_port);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) < 0) {
    const int err = errno;
    ::close(fd_);
    throw_errno(err, "bind 127.0.0.1:" + std::to_string(options.bind_port) + " failed");
  }
  socklen_t len = sizeof(addr);
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len);
  local_port_ = ntohs(addr.sin_port);
}

UdpTunnel::~UdpTunnel() {
  if (fd_ >= 0) ::close(fd_);
}

SendStatus UdpTunnel::send(const Frame& frame) {
  return send_datagram({&frame, 1});
}

SendStatus UdpTunnel::send_batch(std::span<const Frame> frames) {
  SendStatus worst = SendStatus::kOk;
  while (!frames.empty()) {
    const std::size_t n = std::min(frames.size(), tunnel::kMaxFramesPerDatagram);
    const SendStatus s = send_datagram(frames.first(n));
    if (s != SendStatus::kOk) worst = s;
    frames = frames.subspan(n);
  }
  return worst;
}

SendStatus UdpTunnel::send_datagram(std::span<const Frame> frames) {
  std::array<uint8_t, tunnel::kMaxDatagramSize> buffer;
  const std::size_t size = tunnel::encode_datagram(frames, tx_sequence_, buffer);
  if (size == 0) return SendStatus::kInvalid;
  if (options_.peer_port == 0) {
    ++stats_.send_errors;
    stats_.last_errno = EDESTADDRREQ;
    return SendStatus::kError;
  }
  const sockaddr_in peer = loopback(options_.peer_port);
  const ssize_t n = ::sendto(fd_, buffer.data(), size, MSG_DONTWAIT,
                             reinterpret_cast<const sockaddr*>(&peer), sizeof(peer));
  if (n == static_cast<ssize_t>(size)) {
    ++tx_sequence_;
    ++stats_.datagrams_sent;
    stats_.frames_sent += frames.size();
    return SendStatus::kOk;
  }
  if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS)) {
    ++stats_.send_would_block;
    return SendStatus::kWouldBlock;
  }
  // ECONNREFUSED from a previous datagram (no peer listening yet) is reported here too.
  ++stats_.send_errors;
  stats_.last_errno = n < 0 ? errno : EIO;
  return SendStatus::kError;
}

bool UdpTunnel::receive(Frame& frame) {
  while (rx_next_ >= rx_count_) {
    std::array<uint8_t, tunnel::kMaxDatagramSize + 1> buffer;  // +1 detects oversize datagrams
    sockaddr_in from{};
    socklen_t from_len = sizeof(from);
    const ssize_t n = ::recvfrom(fd_, buffer.data(), buffer.size(), MSG_DONTWAIT,
                                 reinterpret_cast<sockaddr*>(&from), &from_len);
    if (n < 0) {
      if (errno != EAGAIN && errno != EWOULDBLOCK && errno != ECONNREFUSED) {
        ++stats_.receive_errors;
        stats_.last_errno = errno;
      }
      return false;
    }
    ++stats_.datagrams_received;
    if (options_.only_from_peer &&
        (ntohs(from.sin_port) != options_.peer_port || from.sin_addr.s_addr != htonl(INADDR_LOOPBACK))) {
      ++stats_.rejected_datagrams;
      ++stats_.rejected_foreign_sender;
      continue;
    }
    tunnel::DecodedDatagram d;
    const tunnel::DatagramError e = tunnel::decode_datagram(
        std::span<const uint8_t>(buffer.data(), static_cast<std::size_t>(n)), rx_frames_, d);
    if (e != tunnel::DatagramError::kOk) {
      ++stats_.rejected_datagrams;
      switch (e) {
        case tunnel::DatagramError::kTooShort:
          ++stats_.rejected_too_short;
          break;
        case tunnel::DatagramError::kBadMagic:
          ++stats_.rejected_bad_magic;
          break;
        case tunnel::DatagramError::kBadVersion:
          ++stats_.rejected_bad_version;
          break;
        case tunnel::DatagramError::kBadCount:
          ++stats_.rejected_bad_count;
          break;
        case tunnel::DatagramError::kBadFrame:
          ++stats_.rejected_bad_frame;
          break;
        case tunnel::DatagramError::kOk:
          break;
      }
      continue;
    }
    if (has_rx_sequence_) {
      const uint32_t gap = d.sequence - rx_sequence_ - 1u;  // wraps; reordering shows as huge
      if (gap != 0 && gap < 0x80000000u) stats_.sequence_gaps += gap;
    }
    has_rx_sequence_ = true;
    rx_sequence_ = d.sequence;
    rx_count_ = d.count;
    rx_next_ = 0;
    rx_stamp_ns_ = realtime_now_ns();
  }
  frame = rx_frames_[rx_next_++];
  if (!options_.keep_sender_stamp) frame.stamp_ns = rx_stamp_ns_;
  ++stats_.frames_received;
  return true;
}

}  // namespace dozer::can
