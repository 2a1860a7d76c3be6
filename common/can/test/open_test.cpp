#include "dozer/can/open.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <poll.h>

#include <stdexcept>
#include <system_error>
#include <vector>

#include "dozer/can/messages.hpp"
#include "dozer/can/udp_tunnel.hpp"

namespace dozer::can {
namespace {

TEST(OpenTransport, UdpDescriptionMakesAWorkingTunnel) {
  UdpTunnel peer({0, 0});
  auto t = open_transport("udp:0:" + std::to_string(peer.local_port()));
  ASSERT_NE(dynamic_cast<UdpTunnel*>(t.get()), nullptr);
  Frame f;
  encode(BladeJoint{0.5, 0.0}, f);
  ASSERT_EQ(t->send(f), SendStatus::kOk);
  pollfd p{peer.fd(), POLLIN, 0};
  ASSERT_EQ(::poll(&p, 1, 1000), 1);
  Frame in;
  ASSERT_TRUE(peer.receive(in));
  EXPECT_NEAR(decode_as<BladeJoint>(in)->q_lift, 0.5, 5e-5);
}

// Issue 13 item 3: the tunnel a service opens from its config takes frames from its configured
// peer only; another local program sending to its port is dropped and counted, never decoded.
TEST(OpenTransport, UdpTunnelTakesFramesFromItsPeerOnly) {
  UdpTunnel peer({0, 0});
  UdpTunnel stranger({0, 0});
  auto t = open_transport("udp:0:" + std::to_string(peer.local_port()));
  auto* tunnel = dynamic_cast<UdpTunnel*>(t.get());
  ASSERT_NE(tunnel, nullptr);
  peer.set_peer_port(tunnel->local_port());
  stranger.set_peer_port(tunnel->local_port());
  Frame f;
  encode(BladeJoint{-0.25, 0.0}, f);
  ASSERT_EQ(stranger.send(f), SendStatus::kOk);
  encode(BladeJoint{0.5, 0.0}, f);
  ASSERT_EQ(peer.send(f), SendStatus::kOk);
  std::vector<Frame> got;
  Frame in;
  for (int spins = 0; spins < 50 && t->stats().datagrams_received < 2; ++spins) {
    pollfd p{t->fd(), POLLIN, 0};
    ::poll(&p, 1, 100);
    while (t->receive(in)) got.push_back(in);
  }
  ASSERT_EQ(got.size(), 1u) << "the stranger's frame was taken";
  EXPECT_NEAR(decode_as<BladeJoint>(got[0])->q_lift, 0.5, 5e-5);
  EXPECT_EQ(t->stats().rejected_foreign_sender, 1u);
}

TEST(OpenTransport, SocketCanFailsLoudlyHere) {
  try {
    open_transport("socketcan:vcan0");
    FAIL() << "expected no vcan0 on this machine";
  } catch (const std::system_error& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("'vcan0'"));
  }
}

TEST(OpenTransport, RejectsBadDescriptions) {
  EXPECT_THROW(open_transport("can0"), std::invalid_argument);
  EXPECT_THROW(open_transport("udp:47001"), std::invalid_argument);
  EXPECT_THROW(open_transport("udp:47001:x"), std::invalid_argument);
  EXPECT_THROW(open_transport("udp:70000:1"), std::invalid_argument);
  try {
    open_transport("udp:1:-2");
    FAIL() << "a negative port was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("bad port '-2'"));
  }
}

}  // namespace
}  // namespace dozer::can
