// rt.nmea over TCP and serial through the RT loop: a listening socket on 127.0.0.1 plays a GNSS
// receiver's NMEA port (sentences cut mid-line across sends, a bad checksum, the receiver closing
// the connection → reconnect after the backoff), a pty pair plays a serial receiver (raw mode,
// the master side closing → the device is gone). Decoded GGA/HDT/GST land in the loop's inputs,
// bad sentences are counted, and after start-up nothing allocates — also not a reconnect.
#include "dozer/control_rt/nmea_source.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <pty.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <string_view>
#include <thread>

#include "dozer/control_rt/rt_loop.hpp"
#include "dozer/rt/alloc_hook.hpp"

namespace dozer::control_rt {
namespace {

using std::chrono::milliseconds;

// One GNSS epoch (GGA + GST + HDT) at `north_m` north of the configured origin, heading east,
// at UTC time of fix `tod` [s] (a repeated time is a frozen receiver: refused).
std::size_t epoch(std::span<char> out, double north_m, double tod = 3600.0) {
  const RtConfig defaults;
  nmea::Gga g;
  g.time_of_day_s = tod;
  g.has_position = true;
  g.lat_deg = defaults.origin.lat_deg + north_m / 111'200.0;  // ≈ m per degree of latitude at 61.5°
  g.lon_deg = defaults.origin.lon_deg;
  g.quality = nmea::FixQuality::kRtkFixed;
  g.satellites = 14;
  g.hdop = 0.7;
  g.altitude_msl_m = defaults.origin.h - 18.0;
  g.geoid_separation_m = 18.0;
  nmea::Gst s;
  s.time_of_day_s = tod;
  s.sigma_lat_m = s.sigma_lon_m = 0.01;
  s.sigma_alt_m = 0.02;
  nmea::Hdt h;
  h.heading_rad = 1.5707963267948966;  // east: yaw 0 in I
  std::size_t len = nmea::write(g, out);
  len += nmea::write(s, out.subspan(len));
  len += nmea::write(h, out.subspan(len));
  return len;
}

constexpr std::string_view kBadChecksum = "$GNHDT,123.456,T*00\r\n";

RtConfig config_with(const std::string& nmea) {
  RtConfig c;
  c.can = "udp:0:9";  // an ephemeral port; OFF mode sends nothing
  c.nmea = nmea;
  return c;
}

// Cycles the loop (1 ms apart) until `done()` or `limit`; true if done.
template <class F>
bool cycle_until(RtLoop& loop, F done, milliseconds limit = milliseconds(3000)) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < end) {
    loop.cycle(rt::monotonic_ns());
    Snapshot s;
    loop.snapshot_queue().drain_latest(s);
    if (done()) return true;
    std::this_thread::sleep_for(milliseconds(1));
  }
  return false;
}

TEST(NmeaEndpoint, ParsesTheThreeFormsAndNamesBadValues) {
  auto e = parse_nmea("tcp:gnss.local:2101");
  EXPECT_EQ(e.kind, NmeaKind::kTcp);
  EXPECT_EQ(e.host, "gnss.local");
  EXPECT_EQ(e.port, 2101);
  e = parse_nmea("serial:/dev/ttyUSB0:115200");
  EXPECT_EQ(e.kind, NmeaKind::kSerial);
  EXPECT_EQ(e.device, "/dev/ttyUSB0");
  EXPECT_EQ(e.baud, 115200U);
  e = parse_nmea("udp:29520:29519");
  EXPECT_EQ(e.kind, NmeaKind::kUdp);
  EXPECT_EQ(e.port, 29520);
  EXPECT_EQ(e.from_port, 29519);
  try {
    parse_nmea("udp:29520");  // no sender: anyone on the computer could send fixes
    FAIL() << "udp:PORT without the sender's port accepted";
  } catch (const std::invalid_argument& x) {
    EXPECT_NE(std::string(x.what()).find("FROM_PORT"), std::string::npos) << x.what();
  }
  EXPECT_THROW(parse_nmea("udp:29520:0"), std::invalid_argument);  // an ephemeral sender cannot be pinned
  EXPECT_THROW(parse_nmea("udp:29520:70000"), std::invalid_argument);
  EXPECT_THROW(parse_nmea("tcp::2101"), std::invalid_argument);
  EXPECT_THROW(parse_nmea("tcp:host:0"), std::invalid_argument);
  EXPECT_THROW(parse_nmea("serial:/dev/ttyS0:abc"), std::invalid_argument);
  try {
    parse_nmea("serial:/dev/ttyS0:12345");
    FAIL() << "12345 baud accepted";
  } catch (const std::invalid_argument& x) {
    EXPECT_NE(std::string(x.what()).find("12345"), std::string::npos) << x.what();
  }
  EXPECT_THROW(NmeaSource("serial:/nonexistent/tty:9600"), std::system_error);
}

// A UDP socket on 127.0.0.1 (port 0: ephemeral) that sends to 127.0.0.1:`to`.
class Sender {
 public:
  explicit Sender(std::uint16_t port = 0) {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    EXPECT_EQ(::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a), 0);
    socklen_t len = sizeof a;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
  }
  ~Sender() { ::close(fd_); }
  std::uint16_t port() const { return port_; }
  void send(std::uint16_t to, std::string_view bytes) const {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(to);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ASSERT_EQ(::sendto(fd_, bytes.data(), bytes.size(), 0, reinterpret_cast<const sockaddr*>(&a), sizeof a),
              static_cast<ssize_t>(bytes.size()));
  }

 private:
  int fd_ = -1;
  std::uint16_t port_ = 0;
};

// Issue 13 item 3: another program on the computer sending valid sentences to the NMEA port is
// not a GNSS receiver. Its datagrams are dropped before the parser and counted; the configured
// sender's are taken. Both send a valid epoch; only the peer's position arrives.
TEST(NmeaOverUdp, TakesDatagramsFromTheConfiguredSenderOnly) {
  Sender receiver;  // the GNSS receiver stand-in (dozer-sim's fixed NMEA port in the real set-up)
  Sender stranger;  // any other local program
  std::uint16_t port = 0;  // a free port: bind one and close it
  { port = Sender().port(); }
  RtLoop loop(config_with("udp:" + std::to_string(port) + ":" + std::to_string(receiver.port())),
              control::ControlParams{});
  ASSERT_EQ(loop.nmea().kind(), NmeaKind::kUdp);
  std::array<char, 512> buf{};
  std::size_t n = epoch(buf, -50.0, 3600.0);
  stranger.send(loop.nmea_port(), std::string_view(buf.data(), n));
  ASSERT_TRUE(cycle_until(loop, [&] { return loop.counters().nmea_rejected_foreign_sender == 1; }))
      << "the stranger's datagram was not refused";
  EXPECT_EQ(loop.counters().intake.nmea_accepted, 0U) << "a stranger's sentences reached the parser";
  EXPECT_EQ(loop.counters().intake.gga, 0U);

  n = epoch(buf, 11.12, 3600.1);
  receiver.send(loop.nmea_port(), std::string_view(buf.data(), n));
  ASSERT_TRUE(cycle_until(loop, [&] { return loop.counters().intake.gga == 1; }));
  EXPECT_EQ(loop.counters().intake.nmea_accepted, 3U);
  EXPECT_NEAR(loop.last_inputs().gnss.p_IA_I.y(), 11.12, 0.1);  // the receiver's fix, not the stranger's
  EXPECT_EQ(loop.counters().nmea_rejected_foreign_sender, 1U);
  EXPECT_EQ(loop.nmea().counters().rejected_foreign_sender, 1U);
}

// A flood of foreign datagrams cannot hold the RT cycle in the NMEA read: one poll() reads at
// most 65 of them and returns "nothing now"; the configured sender's datagram behind them is
// taken by a later poll.
TEST(NmeaOverUdp, AFloodOfForeignDatagramsEndsOnePollAfter65) {
  Sender receiver;
  Sender stranger;
  std::uint16_t port = 0;
  { port = Sender().port(); }
  NmeaSource src("udp:" + std::to_string(port) + ":" + std::to_string(receiver.port()));
  for (int i = 0; i < 100; ++i) stranger.send(port, kBadChecksum);
  std::array<char, 512> buf{};
  const std::size_t n = epoch(buf, 1.0);
  receiver.send(port, std::string_view(buf.data(), n));
  bool datagram = false;
  std::array<char, 2048> in{};
  EXPECT_EQ(src.poll(in, 0, datagram), 0U);
  EXPECT_EQ(src.counters().rejected_foreign_sender, 65U);
  EXPECT_EQ(src.poll(in, 0, datagram), n);  // the other 35, then the receiver's epoch
  EXPECT_TRUE(datagram);
  EXPECT_EQ(src.counters().rejected_foreign_sender, 100U);
  EXPECT_EQ(std::string_view(in.data(), n), std::string_view(buf.data(), n));
  EXPECT_EQ(src.counters().reads, 1U);
}

class Listener {
 public:
  Listener() {
    fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    const int one = 1;
    ::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    EXPECT_EQ(::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a), 0);
    EXPECT_EQ(::listen(fd_, 4), 0);
    socklen_t len = sizeof a;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
  }
  ~Listener() {
    close_client();
    ::close(fd_);
  }
  std::uint16_t port() const { return port_; }
  bool try_accept() {
    if (client_ < 0) client_ = ::accept4(fd_, nullptr, nullptr, SOCK_CLOEXEC);
    return client_ >= 0;
  }
  void send(std::string_view bytes) const {
    ASSERT_EQ(::send(client_, bytes.data(), bytes.size(), MSG_NOSIGNAL), static_cast<ssize_t>(bytes.size()));
  }
  void close_client() {
    if (client_ >= 0) ::close(client_);
    client_ = -1;
  }

 private:
  int fd_ = -1;
  int client_ = -1;
  std::uint16_t port_ = 0;
};

TEST(NmeaOverTcp, DecodesAcrossCutReadsCountsBadSentencesReconnectsWithoutAllocating) {
  Listener server;
  RtLoop loop(config_with("tcp:127.0.0.1:" + std::to_string(server.port())), control::ControlParams{});
  EXPECT_EQ(loop.nmea().kind(), NmeaKind::kTcp);
  ASSERT_TRUE(cycle_until(loop, [&] { return server.try_accept() && loop.nmea().connected(); }));
  EXPECT_EQ(loop.counters().nmea_connects, 1U);

  std::array<char, 512> buf{};
  const std::size_t n = epoch(buf, 11.12);
  const std::string_view e(buf.data(), n);
  const std::uint64_t before = rt::allocation_count();

  // The epoch in three pieces, each cut mid-sentence, with cycles in between; then a bad one.
  server.send(e.substr(0, 20));
  ASSERT_FALSE(cycle_until(loop, [&] { return loop.counters().intake.nmea_accepted > 0; }, milliseconds(30)));
  server.send(e.substr(20, 70));
  server.send(e.substr(90));
  server.send(kBadChecksum);
  ASSERT_TRUE(cycle_until(loop, [&] { return loop.counters().intake.nmea_rejected == 1 && loop.counters().intake.hdt == 1; }));
  EXPECT_EQ(loop.counters().intake.gga, 1U);
  EXPECT_EQ(loop.counters().intake.gst, 1U);
  EXPECT_EQ(loop.counters().intake.nmea_accepted, 3U);
  const control::ControlInputs& in = loop.last_inputs();
  EXPECT_EQ(in.gnss.quality, control::FixQuality::kRtkFixed);
  EXPECT_NEAR(in.gnss.p_IA_I.y(), 11.12, 0.1);  // north in ENU
  EXPECT_NEAR(in.gnss.p_IA_I.x(), 0.0, 0.01);
  EXPECT_NEAR(in.gnss.p_IA_I.z(), 0.0, 0.05);
  EXPECT_NEAR(in.heading.yaw_I, 0.0, 1e-6);

  // The receiver closes the connection: counted, and the loop reconnects after the backoff.
  server.close_client();
  ASSERT_TRUE(cycle_until(loop, [&] { return loop.counters().nmea_disconnects == 1; }));
  ASSERT_TRUE(cycle_until(loop, [&] { return server.try_accept() && loop.counters().nmea_connects == 2; }));
  std::array<char, 512> buf2{};
  const std::size_t n2 = epoch(buf2, 11.12, 3600.1);  // the next epoch
  server.send(std::string_view(buf2.data(), n2));
  ASSERT_TRUE(cycle_until(loop, [&] { return loop.counters().intake.gga == 2 && loop.counters().intake.hdt == 2; }));
  EXPECT_EQ(rt::allocation_count() - before, 0U) << "the RT loop allocated on the TCP path";
  // The GST of an epoch goes with the next GGA (dozer-sim sends GGA, GST, HDT).
  EXPECT_NEAR(loop.last_inputs().gnss.sigma_enu.z(), 0.02, 1e-9);
  EXPECT_NEAR(loop.last_inputs().gnss.sigma_enu.x(), 0.01, 1e-9);
  EXPECT_EQ(loop.counters().intake.nmea_rejected, 1U);
}

TEST(NmeaOverTcp, NoReceiverYetRetriesWithBackoffUntilOneListens) {
  // A port nobody listens on: find one by binding and closing a listener.
  std::uint16_t port = 0;
  { port = Listener().port(); }
  RtLoop loop(config_with("tcp:127.0.0.1:" + std::to_string(port)), control::ControlParams{});
  ASSERT_TRUE(cycle_until(loop, [&] { return loop.counters().nmea_connect_failures >= 3; }));
  // 0.1 s, 0.2 s, 0.4 s, ...: a handful of attempts in a second, not one per cycle.
  cycle_until(loop, [] { return false; }, milliseconds(1000));
  EXPECT_LE(loop.counters().nmea_connect_failures, 8U);
  EXPECT_EQ(loop.counters().nmea_connects, 0U);
}

TEST(NmeaOverSerial, RawPtyDecodesCountsBadSentencesAndNoticesTheDeviceGoing) {
  int master = -1, slave = -1;
  char name[128] = {};
  ASSERT_EQ(::openpty(&master, &slave, name, nullptr, nullptr), 0);
  ::close(slave);  // the loop opens the device by name, as it would /dev/ttyUSB0
  RtLoop loop(config_with(std::string("serial:") + name + ":115200"), control::ControlParams{});
  EXPECT_EQ(loop.nmea().kind(), NmeaKind::kSerial);
  EXPECT_TRUE(loop.nmea().connected());

  std::array<char, 512> buf{};
  const std::size_t n = epoch(buf, -5.56);
  const std::string_view e(buf.data(), n);
  const std::uint64_t before = rt::allocation_count();
  ASSERT_EQ(::write(master, e.data(), 50), 50);
  ASSERT_FALSE(cycle_until(loop, [&] { return loop.counters().intake.nmea_accepted > 0; }, milliseconds(30)));
  ASSERT_EQ(::write(master, e.data() + 50, n - 50), static_cast<ssize_t>(n - 50));
  ASSERT_EQ(::write(master, kBadChecksum.data(), kBadChecksum.size()), static_cast<ssize_t>(kBadChecksum.size()));
  ASSERT_TRUE(cycle_until(loop, [&] { return loop.counters().intake.nmea_rejected == 1 && loop.counters().intake.hdt == 1; }));
  EXPECT_EQ(rt::allocation_count() - before, 0U) << "the RT loop allocated on the serial path";
  EXPECT_EQ(loop.counters().intake.gga, 1U);
  EXPECT_EQ(loop.counters().intake.gst, 1U);
  EXPECT_NEAR(loop.last_inputs().gnss.p_IA_I.y(), -5.56, 0.1);
  EXPECT_NEAR(loop.last_inputs().heading.yaw_I, 0.0, 1e-6);
  // Raw mode: CR LF reach the splitter untranslated, so no sentence was merged or split.
  EXPECT_EQ(loop.counters().intake.nmea_accepted, 3U);

  // The other end goes away (a USB receiver unplugged): the read fails, the loop drops the
  // device and retries it with backoff.
  ::close(master);
  ASSERT_TRUE(cycle_until(loop, [&] { return loop.counters().nmea_disconnects == 1; }));
  EXPECT_FALSE(loop.nmea().connected());
  ASSERT_TRUE(cycle_until(loop, [&] { return loop.counters().nmea_connect_failures >= 1; }));
  EXPECT_EQ(loop.counters().nmea_connects, 1U);
}

}  // namespace
}  // namespace dozer::control_rt
