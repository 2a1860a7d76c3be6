#include "dozer/can/udp_tunnel.hpp"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstring>
#include <vector>

#include "dozer/can/messages.hpp"

namespace dozer::can {
namespace {

using tunnel::DatagramError;

Frame sample_frame(uint8_t seed) {
  Frame f;
  encode(BladeJoint{0.01 * seed, -0.02 * seed}, f);
  f.stamp_ns = 1'700'000'000'000'000'000 + seed;
  return f;
}

TEST(Datagram, LayoutByteByByte) {
  Frame f;
  f.id = 0x0CF02A80;
  f.extended = true;
  f.dlc = 3;
  f.data = {0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77, 0x88};
  f.stamp_ns = 0x0102030405060708;
  std::array<uint8_t, tunnel::kMaxDatagramSize> buf{};
  const std::size_t n = tunnel::encode_datagram({&f, 1}, 0xA1B2C3D4, buf);
  ASSERT_EQ(n, 36u);
  const std::vector<uint8_t> expected{
      'D',  'Z',  'C',  'N',  1,    0,    1,    0,   0xD4, 0xC3, 0xB2, 0xA1,  // header
      0x80, 0x2A, 0xF0, 0x8C,                       // id 0x0CF02A80 | bit 31 (extended)
      3,    0,    0,    0,                          // dlc, flags, reserved
      0x11, 0x22, 0x33, 0,    0,    0,    0,    0,  // data, zero past dlc
      0x08, 0x07, 0x06, 0x05, 0x04, 0x03, 0x02, 0x01};
  EXPECT_EQ(std::vector<uint8_t>(buf.begin(), buf.begin() + 36), expected);
}

TEST(Datagram, RoundTripsSeveralFrames) {
  std::vector<Frame> in;
  for (uint8_t i = 0; i < 5; ++i) in.push_back(sample_frame(i));
  in[2].extended = false;
  in[2].id = 0x7FF;
  in[2].dlc = 0;
  in[3].rtr = true;
  std::array<uint8_t, tunnel::kMaxDatagramSize> buf{};
  const std::size_t n = tunnel::encode_datagram(in, 42, buf);
  ASSERT_EQ(n, 12u + 5u * 24u);
  std::array<Frame, tunnel::kMaxFramesPerDatagram> out{};
  tunnel::DecodedDatagram d;
  ASSERT_EQ(tunnel::decode_datagram({buf.data(), n}, out, d), DatagramError::kOk);
  EXPECT_EQ(d.sequence, 42u);
  ASSERT_EQ(d.count, 5u);
  for (std::size_t i = 0; i < 5; ++i) EXPECT_EQ(out[i], in[i]) << i;
}

TEST(Datagram, EncodeRefusesBadInput) {
  std::array<uint8_t, tunnel::kMaxDatagramSize> buf{};
  Frame bad = sample_frame(1);
  bad.dlc = 9;
  EXPECT_EQ(tunnel::encode_datagram({&bad, 1}, 0, buf), 0u);
  EXPECT_EQ(tunnel::encode_datagram({}, 0, buf), 0u);
  std::vector<Frame> too_many(65, sample_frame(1));
  EXPECT_EQ(tunnel::encode_datagram(too_many, 0, buf), 0u);
  const Frame ok = sample_frame(1);
  std::array<uint8_t, 20> small{};
  EXPECT_EQ(tunnel::encode_datagram({&ok, 1}, 0, small), 0u);
}

class MalformedDatagram : public ::testing::Test {
 protected:
  void SetUp() override {
    const Frame f = sample_frame(3);
    size_ = tunnel::encode_datagram({&f, 1}, 7, buf_);
    ASSERT_EQ(size_, 36u);
  }
  DatagramError decode(std::size_t size) {
    tunnel::DecodedDatagram d;
    return tunnel::decode_datagram({buf_.data(), size}, out_, d);
  }
  std::array<uint8_t, tunnel::kMaxDatagramSize + 24> buf_{};
  std::array<Frame, tunnel::kMaxFramesPerDatagram> out_{};
  std::size_t size_ = 0;
};

TEST_F(MalformedDatagram, EachReason) {
  EXPECT_EQ(decode(size_), DatagramError::kOk);
  EXPECT_EQ(decode(11), DatagramError::kTooShort);
  EXPECT_EQ(decode(35), DatagramError::kBadCount);  // truncated record
  EXPECT_EQ(decode(37), DatagramError::kBadCount);  // trailing byte
  auto with = [&](std::size_t at, uint8_t v, std::size_t size) {
    const uint8_t old = buf_[at];
    buf_[at] = v;
    const DatagramError e = decode(size);
    buf_[at] = old;
    return e;
  };
  EXPECT_EQ(with(0, 'X', size_), DatagramError::kBadMagic);
  EXPECT_EQ(with(4, 2, size_), DatagramError::kBadVersion);
  EXPECT_EQ(with(5, 1, size_), DatagramError::kBadVersion);  // header flags must be 0
  EXPECT_EQ(with(6, 0, size_), DatagramError::kBadCount);    // count 0
  EXPECT_EQ(with(6, 2, size_), DatagramError::kBadCount);    // count 2 but one record
  EXPECT_EQ(with(6, 65, 12 + 65 * 24), DatagramError::kBadCount);
  EXPECT_EQ(with(16, 9, size_), DatagramError::kBadFrame);     // dlc 9
  EXPECT_EQ(with(17, 1, size_), DatagramError::kBadFrame);     // record flags
  EXPECT_EQ(with(15, 0xAC, size_), DatagramError::kBadFrame);  // reserved id bit 29
  EXPECT_EQ(with(15, 0x00, size_), DatagramError::kBadFrame);  // 29-bit id as standard
  // More frames than the caller's span can hold.
  tunnel::DecodedDatagram d;
  std::array<Frame, 0> none{};
  EXPECT_EQ(tunnel::decode_datagram({buf_.data(), size_}, none, d), DatagramError::kBadCount);
}

bool wait_readable(int fd, int timeout_ms = 1000) {
  pollfd p{fd, POLLIN, 0};
  return ::poll(&p, 1, timeout_ms) == 1;
}

struct TunnelPair {
  TunnelPair() : a({0, 0}), b({0, 0}) {
    a.set_peer_port(b.local_port());
    b.set_peer_port(a.local_port());
  }
  UdpTunnel a;
  UdpTunnel b;
};

TEST(UdpTunnel, TwoEndpointsRoundTripFramesBothWays) {
  TunnelPair t;
  ASSERT_NE(t.a.local_port(), 0);
  ASSERT_NE(t.a.local_port(), t.b.local_port());
  Frame f;
  EXPECT_FALSE(t.b.receive(f));  // nothing yet, and it does not block

  const Frame sent = sample_frame(9);
  ASSERT_EQ(t.a.send(sent), SendStatus::kOk);
  ASSERT_TRUE(wait_readable(t.b.fd()));
  ASSERT_TRUE(t.b.receive(f));
  EXPECT_EQ(f.id, sent.id);
  EXPECT_EQ(f.data, sent.data);
  EXPECT_NE(f.stamp_ns, sent.stamp_ns);  // local receive time, not the sender's
  EXPECT_GT(f.stamp_ns, 1'600'000'000'000'000'000);
  EXPECT_FALSE(t.b.receive(f));

  LiftValveCommand cmd{0.2, true, ControlMode::kAutoLoading, 5};
  Frame reply;
  encode(cmd, reply);
  ASSERT_EQ(t.b.send(reply), SendStatus::kOk);
  ASSERT_TRUE(wait_readable(t.a.fd()));
  ASSERT_TRUE(t.a.receive(f));
  const auto back = decode_as<LiftValveCommand>(f);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->counter, 5);
  EXPECT_EQ(t.a.stats().frames_sent, 1u);
  EXPECT_EQ(t.a.stats().frames_received, 1u);
}

TEST(UdpTunnel, BatchArrivesInOrderAndCountsSequenceGaps) {
  UdpTunnel a({0, 0});
  UdpTunnel b({0, a.local_port(), /*keep_sender_stamp=*/true});
  a.set_peer_port(b.local_port());
  std::vector<Frame> batch;
  for (uint8_t i = 0; i < 70; ++i) batch.push_back(sample_frame(i));  // splits into 64 + 6
  ASSERT_EQ(a.send_batch(batch), SendStatus::kOk);
  EXPECT_EQ(a.stats().datagrams_sent, 2u);
  std::vector<Frame> got;
  Frame f;
  while (got.size() < batch.size() && wait_readable(b.fd())) {
    while (b.receive(f)) got.push_back(f);
  }
  ASSERT_EQ(got.size(), batch.size());
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i], batch[i]) << i;
  EXPECT_EQ(b.stats().sequence_gaps, 0u);
}

TEST(UdpTunnel, MalformedDatagramsAreRejectedAndCounted) {
  UdpTunnel b({0, 0});
  const int raw = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(raw, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(b.local_port());
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  auto send_bytes = [&](const std::vector<uint8_t>& bytes) {
    ASSERT_EQ(
        ::sendto(raw, bytes.data(), bytes.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof(to)),
        static_cast<ssize_t>(bytes.size()));
  };
  std::array<uint8_t, tunnel::kMaxDatagramSize> buf{};
  const Frame good = sample_frame(4);
  const std::size_t n = tunnel::encode_datagram({&good, 1}, 0, buf);
  std::vector<uint8_t> ok(buf.begin(), buf.begin() + static_cast<long>(n));
  send_bytes({'D', 'Z'});  // too short
  std::vector<uint8_t> magic = ok;
  magic[1] = 'X';
  send_bytes(magic);  // bad magic
  std::vector<uint8_t> version = ok;
  version[4] = 9;
  send_bytes(version);  // bad version
  std::vector<uint8_t> count = ok;
  count.push_back(0);
  send_bytes(count);  // size does not match count
  std::vector<uint8_t> frame = ok;
  frame[16] = 12;
  send_bytes(frame);  // dlc 12
  // A valid datagram with sequence 5 after sequence 0 was skipped: 4 datagrams missing.
  std::vector<uint8_t> seq5(buf.begin(), buf.begin() + static_cast<long>(n));
  seq5[8] = 5;
  send_bytes(ok);
  send_bytes(seq5);
  ::close(raw);

  std::vector<Frame> got;
  Frame f;
  for (int spins = 0; spins < 50 && b.stats().datagrams_received < 7; ++spins) {
    wait_readable(b.fd(), 100);
    while (b.receive(f)) got.push_back(f);
  }
  EXPECT_EQ(got.size(), 2u);
  const TransportStats& s = b.stats();
  EXPECT_EQ(s.datagrams_received, 7u);
  EXPECT_EQ(s.rejected_datagrams, 5u);
  EXPECT_EQ(s.rejected_too_short, 1u);
  EXPECT_EQ(s.rejected_bad_magic, 1u);
  EXPECT_EQ(s.rejected_bad_version, 1u);
  EXPECT_EQ(s.rejected_bad_count, 1u);
  EXPECT_EQ(s.rejected_bad_frame, 1u);
  EXPECT_EQ(s.sequence_gaps, 4u);
}

TEST(UdpTunnel, OnlyFromPeerRejectsOtherSenders) {
  UdpTunnel peer({0, 0});
  UdpTunnel stranger({0, 0});
  UdpTunnel b({0, peer.local_port(), false, /*only_from_peer=*/true});
  peer.set_peer_port(b.local_port());
  stranger.set_peer_port(b.local_port());
  ASSERT_EQ(stranger.send(sample_frame(1)), SendStatus::kOk);
  ASSERT_EQ(peer.send(sample_frame(2)), SendStatus::kOk);
  std::vector<Frame> got;
  Frame f;
  for (int spins = 0; spins < 50 && b.stats().datagrams_received < 2; ++spins) {
    wait_readable(b.fd(), 100);
    while (b.receive(f)) got.push_back(f);
  }
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].data, sample_frame(2).data);
  EXPECT_EQ(b.stats().rejected_foreign_sender, 1u);
}

TEST(UdpTunnel, SendWithoutPeerIsAnError) {
  UdpTunnel a({0, 0});
  EXPECT_EQ(a.send(sample_frame(1)), SendStatus::kError);
  Frame bad = sample_frame(1);
  bad.dlc = 10;
  EXPECT_EQ(a.send(bad), SendStatus::kInvalid);
}

TEST(UdpTunnel, BindingATakenPortThrows) {
  UdpTunnel a({0, 0});
  EXPECT_THROW(UdpTunnel({a.local_port(), 0}), std::system_error);
}

}  // namespace
}  // namespace dozer::can
