#include "dozer/control_rt/nmea_source.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <stdexcept>
#include <string_view>
#include <system_error>

namespace dozer::control_rt {

namespace {

bool parse_u16(std::string_view s, std::uint16_t& out, bool allow_zero) {
  unsigned v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || r.ec != std::errc() || r.ptr != s.data() + s.size() || v > 65535 ||
      (v == 0 && !allow_zero)) {
    return false;
  }
  out = static_cast<std::uint16_t>(v);
  return true;
}

// termios speed of a baud rate; B0 when it is not one.
speed_t speed_of(unsigned baud) {
  switch (baud) {
    case 1200: return B1200;
    case 2400: return B2400;
    case 4800: return B4800;
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    case 460800: return B460800;
    case 921600: return B921600;
    default: return B0;
  }
}

std::invalid_argument bad(const std::string& d, const std::string& why) {
  return std::invalid_argument("'" + d + "' " + why);
}

constexpr const char* kForms = "is not udp:PORT:FROM_PORT, tcp:HOST:PORT or serial:DEVICE:BAUD";

}  // namespace

NmeaEndpoint parse_nmea(const std::string& d) {
  const std::string_view s(d);
  NmeaEndpoint e;
  if (s.starts_with("udp:")) {
    e.kind = NmeaKind::kUdp;
    const auto rest = s.substr(4);
    const auto colon = rest.find(':');
    if (colon == std::string_view::npos) {
      throw bad(d, "names no sender: use udp:PORT:FROM_PORT (datagrams to 127.0.0.1:PORT are taken from "
                   "127.0.0.1:FROM_PORT only, e.g. udp:29520:29519 for dozer-sim)");
    }
    if (!parse_u16(rest.substr(0, colon), e.port, false) || !parse_u16(rest.substr(colon + 1), e.from_port, false)) {
      throw bad(d, kForms);
    }
    return e;
  }
  if (s.starts_with("tcp:")) {
    e.kind = NmeaKind::kTcp;
    const auto colon = s.rfind(':');
    if (colon <= 4 || !parse_u16(s.substr(colon + 1), e.port, false)) throw bad(d, kForms);
    e.host = std::string(s.substr(4, colon - 4));
    return e;
  }
  if (s.starts_with("serial:")) {
    e.kind = NmeaKind::kSerial;
    const auto colon = s.rfind(':');
    const auto b = s.substr(colon + 1);
    const auto r = std::from_chars(b.data(), b.data() + b.size(), e.baud);
    if (colon <= 7 || b.empty() || r.ec != std::errc() || r.ptr != b.data() + b.size() || e.baud == 0) {
      throw bad(d, kForms);
    }
    if (speed_of(e.baud) == B0) {
      throw bad(d, "has baud rate " + std::string(b) +
                       ": use 1200, 2400, 4800, 9600, 19200, 38400, 57600, 115200, 230400, 460800 or 921600");
    }
    e.device = std::string(s.substr(7, colon - 7));
    return e;
  }
  throw bad(d, kForms);
}

NmeaSource::NmeaSource(const std::string& description) : NmeaSource(description, Options{}) {}

NmeaSource::NmeaSource(const std::string& description, const Options& options)
    : ep_(parse_nmea(description)), opt_(options), backoff_(options.backoff_min) {
  switch (ep_.kind) {
    case NmeaKind::kUdp: open_udp(); break;
    case NmeaKind::kTcp: {
      addrinfo hints{};
      hints.ai_family = AF_INET;
      hints.ai_socktype = SOCK_STREAM;
      addrinfo* res = nullptr;
      const int rc = ::getaddrinfo(ep_.host.c_str(), nullptr, &hints, &res);
      if (rc != 0 || res == nullptr) {
        throw std::runtime_error("nmea 'tcp:" + ep_.host + ":" + std::to_string(ep_.port) +
                                 "': cannot resolve host '" + ep_.host + "' (" + ::gai_strerror(rc) + ")");
      }
      std::memcpy(&remote_, res->ai_addr, sizeof remote_);
      ::freeaddrinfo(res);
      remote_.sin_port = htons(ep_.port);
      start_connect(0);  // the first attempt at once; poll() finishes it
      break;
    }
    case NmeaKind::kSerial: open_serial(true); break;
  }
}

NmeaSource::~NmeaSource() {
  if (fd_ >= 0) ::close(fd_);
}

void NmeaSource::open_udp() {
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw std::system_error(errno, std::generic_category(), "nmea socket");
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(ep_.port);
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    const int e = errno;
    ::close(fd_);
    fd_ = -1;
    throw std::system_error(e, std::generic_category(), "nmea: bind 127.0.0.1:" + std::to_string(ep_.port));
  }
  socklen_t len = sizeof a;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
  udp_port_ = ntohs(a.sin_port);
}

// Non-blocking connect; the result is picked up by check_connect() in later polls.
void NmeaSource::start_connect(std::int64_t mono_ns) {
  fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) {
    ++counters_.connect_failures;
    retry_at_ns_ = mono_ns + static_cast<std::int64_t>(backoff_ * 1e9);
    return;
  }
  const int rc = ::connect(fd_, reinterpret_cast<const sockaddr*>(&remote_), sizeof remote_);
  if (rc == 0) {
    connecting_ = false;
    ++counters_.connects;
    backoff_ = opt_.backoff_min;
    return;
  }
  if (errno == EINPROGRESS) {
    connecting_ = true;
    // From the constructor (no cycle time yet) the deadline starts at the first poll.
    connect_deadline_ns_ = mono_ns == 0 ? -1 : mono_ns + static_cast<std::int64_t>(opt_.connect_timeout * 1e9);
    return;
  }
  ++counters_.connect_failures;
  drop(mono_ns, false);
}

void NmeaSource::check_connect(std::int64_t mono_ns) {
  pollfd p{fd_, POLLOUT, 0};
  const int n = ::poll(&p, 1, 0);
  if (n == 0) {
    if (connect_deadline_ns_ < 0) {
      connect_deadline_ns_ = mono_ns + static_cast<std::int64_t>(opt_.connect_timeout * 1e9);
    }
    if (mono_ns >= connect_deadline_ns_) {
      ++counters_.connect_failures;
      drop(mono_ns, false);
    }
    return;
  }
  int err = 0;
  socklen_t len = sizeof err;
  if (n < 0 || ::getsockopt(fd_, SOL_SOCKET, SO_ERROR, &err, &len) != 0 || err != 0) {
    ++counters_.connect_failures;
    drop(mono_ns, false);
    return;
  }
  connecting_ = false;
  ++counters_.connects;
  backoff_ = opt_.backoff_min;
}

bool NmeaSource::open_serial(bool throw_on_error) {
  const int fd = ::open(ep_.device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  const auto fail = [&](const char* what) {
    const int e = errno;
    if (fd >= 0) ::close(fd);
    ++counters_.connect_failures;
    if (throw_on_error) {
      throw std::system_error(e, std::generic_category(), std::string("nmea serial ") + ep_.device + ": " + what);
    }
    return false;
  };
  if (fd < 0) return fail("open");
  termios t{};
  if (::tcgetattr(fd, &t) != 0) return fail("not a terminal (tcgetattr)");
  ::cfmakeraw(&t);  // 8 data bits, no parity, no echo, no line editing or translation
  t.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | CRTSCTS);
  t.c_cflag |= CLOCAL | CREAD;
  t.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  t.c_cc[VMIN] = 0;
  t.c_cc[VTIME] = 0;
  if (::cfsetispeed(&t, speed_of(ep_.baud)) != 0 || ::cfsetospeed(&t, speed_of(ep_.baud)) != 0) {
    return fail("cfsetspeed");
  }
  if (::tcsetattr(fd, TCSANOW, &t) != 0) return fail("tcsetattr");
  ::tcflush(fd, TCIFLUSH);  // what queued before we configured the line is at the wrong rate
  fd_ = fd;
  ++counters_.connects;
  backoff_ = opt_.backoff_min;
  return true;
}

void NmeaSource::drop(std::int64_t mono_ns, bool was_connected) {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  connecting_ = false;
  if (was_connected) ++counters_.disconnects;
  retry_at_ns_ = mono_ns + static_cast<std::int64_t>(backoff_ * 1e9);
  backoff_ = std::min(backoff_ * 2.0, opt_.backoff_max);
}

std::size_t NmeaSource::poll(std::span<char> buf, std::int64_t mono_ns, bool& datagram) {
  datagram = ep_.kind == NmeaKind::kUdp;
  if (fd_ < 0) {
    if (ep_.kind == NmeaKind::kUdp || mono_ns < retry_at_ns_) return 0;
    if (ep_.kind == NmeaKind::kTcp) {
      start_connect(mono_ns);
    } else if (!open_serial(false)) {
      drop(mono_ns, false);
    }
    if (fd_ < 0) return 0;
  }
  if (connecting_) {
    check_connect(mono_ns);
    if (fd_ < 0 || connecting_) return 0;
  }
  if (ep_.kind == NmeaKind::kSerial) {
    const ssize_t n = ::read(fd_, buf.data(), buf.size());
    if (n > 0) {
      ++counters_.reads;
      counters_.bytes += static_cast<std::uint64_t>(n);
      return static_cast<std::size_t>(n);
    }
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
      drop(mono_ns, true);  // EIO: the device went away (USB adapter unplugged)
      return 0;
    }
    // 0 is "nothing now" (VMIN = 0) but also what a hung-up line returns (pty master closed,
    // modem hang-up): poll tells them apart.
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, 0) > 0 && (p.revents & (POLLHUP | POLLERR | POLLNVAL)) != 0) drop(mono_ns, true);
    return 0;
  }
  if (ep_.kind == NmeaKind::kUdp) return receive_datagram(buf);
  const ssize_t n = ::recv(fd_, buf.data(), buf.size(), MSG_DONTWAIT);
  if (n > 0) {
    ++counters_.reads;
    counters_.bytes += static_cast<std::uint64_t>(n);
    return static_cast<std::size_t>(n);
  }
  if (n == 0 || (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)) {
    drop(mono_ns, true);  // the receiver closed the connection or it broke: reconnect later
  }
  return 0;
}

// The next datagram from 127.0.0.1:from_port. Datagrams from any other sender are read off the
// socket, counted and dropped before the parser sees a byte; after kForeignPerPoll + 1 of them
// in a row the call returns 0 (nothing now), which ends the cycle's NMEA drain: a flood cannot
// keep the RT cycle here.
std::size_t NmeaSource::receive_datagram(std::span<char> buf) {
  constexpr int kForeignPerPoll = 64;
  for (int k = 0; k <= kForeignPerPoll; ++k) {
    sockaddr_in from{};
    socklen_t len = sizeof from;
    const ssize_t n = ::recvfrom(fd_, buf.data(), buf.size(), MSG_DONTWAIT, reinterpret_cast<sockaddr*>(&from), &len);
    if (n < 0) return 0;  // nothing now (a UDP socket has no connection to lose)
    if (from.sin_family != AF_INET || from.sin_addr.s_addr != htonl(INADDR_LOOPBACK) ||
        ntohs(from.sin_port) != ep_.from_port) {
      ++counters_.rejected_foreign_sender;
      continue;
    }
    if (n == 0) return 0;
    ++counters_.reads;
    counters_.bytes += static_cast<std::uint64_t>(n);
    return static_cast<std::size_t>(n);
  }
  return 0;
}

}  // namespace dozer::control_rt
