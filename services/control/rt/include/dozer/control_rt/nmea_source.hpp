// Where dozer-control's GNSS sentences come from (`rt.nmea`, docs/control.md "Service"):
//   udp:PORT:FROM_PORT  datagrams on 127.0.0.1:PORT from 127.0.0.1:FROM_PORT only (dozer-sim
//                       sends from its fixed sim.nmea.bind_port); datagrams from any other
//                       sender are dropped before parsing and counted (rejected_foreign_sender).
//                       One datagram ends a pending sentence;
//   tcp:HOST:PORT       a TCP client of a receiver's NMEA port (or an NTRIP caster's NMEA relay):
//                       non-blocking connect, reconnect with exponential backoff after the
//                       peer closes or an error;
//   serial:DEVICE:BAUD  a tty in raw mode (8N1, no flow control, termios) at BAUD, non-blocking;
//                       reopened with the same backoff if the device goes away.
// TCP and serial are byte streams: a sentence split across reads stays in the caller's
// nmea::LineSplitter until its CR/LF arrives.
//
// Real-time contract: after construction, poll() does not allocate, lock, log or throw. Host
// names are resolved once, in the constructor (a name that does not resolve fails start-up).
#pragma once

#include <netinet/in.h>

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

namespace dozer::control_rt {

enum class NmeaKind : std::uint8_t { kUdp, kTcp, kSerial };

// A parsed `rt.nmea` description. parse_nmea throws std::invalid_argument naming the value.
struct NmeaEndpoint {
  NmeaKind kind = NmeaKind::kUdp;
  std::string host;          // tcp: host name or address
  std::string device;        // serial: device path
  std::uint16_t port = 0;    // udp: local port; tcp: remote port
  std::uint16_t from_port = 0;  // udp: the only sender port taken (on 127.0.0.1)
  unsigned baud = 0;         // serial: one of the termios rates 1200 … 921600
};
NmeaEndpoint parse_nmea(const std::string& description);

// Connection counters (monotonic since start).
struct NmeaLinkCounters {
  std::uint64_t connects = 0;     // TCP connections established / serial device opened
  std::uint64_t disconnects = 0;  // peer closed, read error, device gone
  std::uint64_t connect_failures = 0;  // refused, timed out, open() failed
  std::uint64_t bytes = 0;
  std::uint64_t reads = 0;  // datagrams (udp) or successful reads (tcp, serial)
  std::uint64_t rejected_foreign_sender = 0;  // udp: datagrams not from 127.0.0.1:FROM_PORT, dropped
};

class NmeaSource {
 public:
  // Reconnect backoff: first retry after `backoff_min`, doubling up to `backoff_max` [s]; a
  // TCP connect still pending after `connect_timeout` [s] is abandoned and retried.
  struct Options {
    double backoff_min = 0.1;
    double backoff_max = 5.0;
    double connect_timeout = 2.0;
  };

  // UDP binds at once (throws on failure); TCP resolves HOST and starts connecting; serial
  // opens and configures the device (throws when it does not exist or is not a tty).
  explicit NmeaSource(const std::string& description);
  NmeaSource(const std::string& description, const Options& options);
  ~NmeaSource();
  NmeaSource(const NmeaSource&) = delete;
  NmeaSource& operator=(const NmeaSource&) = delete;

  // Reads at most one chunk of what has arrived into `buf` without blocking; `mono_ns` is the
  // cycle time (CLOCK_MONOTONIC) for connect and backoff deadlines. Returns the bytes read (0:
  // nothing now). For UDP a chunk is one datagram from the configured sender (`datagram` true).
  std::size_t poll(std::span<char> buf, std::int64_t mono_ns, bool& datagram);

  NmeaKind kind() const { return ep_.kind; }
  bool connected() const { return fd_ >= 0 && !connecting_; }
  std::uint16_t udp_port() const { return udp_port_; }  // udp: the bound port
  const NmeaLinkCounters& counters() const { return counters_; }
  const NmeaEndpoint& endpoint() const { return ep_; }

 private:
  void open_udp();
  void start_connect(std::int64_t mono_ns);
  void check_connect(std::int64_t mono_ns);
  bool open_serial(bool throw_on_error);
  void drop(std::int64_t mono_ns, bool was_connected);
  std::size_t receive_datagram(std::span<char> buf);

  NmeaEndpoint ep_;
  Options opt_;
  int fd_ = -1;
  bool connecting_ = false;
  std::int64_t connect_deadline_ns_ = 0;
  std::int64_t retry_at_ns_ = 0;
  double backoff_ = 0.0;  // [s] next retry delay
  sockaddr_in remote_{};
  std::uint16_t udp_port_ = 0;
  NmeaLinkCounters counters_;
};

}  // namespace dozer::control_rt
