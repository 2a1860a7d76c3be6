// PeerMonitor: the peer events a service reports from Health samples and liveliness.
#include <gtest/gtest.h>

#include "dozer/service/health.hpp"

namespace {

using dozer::service::PeerEvent;
using dozer::service::PeerMonitor;

dozer_msgs::msg::Health health(const std::string& service, uint8_t state) {
  dozer_msgs::msg::Health h;
  h.service(service);
  h.state(state);
  return h;
}

TEST(PeerMonitor, ReportsFirstSightingOnceThenStateChanges) {
  PeerMonitor m("dozer-mapping");
  auto e = m.on_sample("w1", health("dozer-control", 1), 1'000'000'000);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, PeerEvent::Kind::kSeen);
  EXPECT_EQ(e->service, "dozer-control");
  EXPECT_FALSE(m.on_sample("w1", health("dozer-control", 1), 1'500'000'000));
  e = m.on_sample("w1", health("dozer-control", 2), 2'000'000'000);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, PeerEvent::Kind::kStateChanged);
  EXPECT_EQ(e->state, 2);
  EXPECT_TRUE(m.sees("dozer-control"));
}

TEST(PeerMonitor, IgnoresItsOwnSamples) {
  PeerMonitor m("dozer-mapping");
  EXPECT_FALSE(m.on_sample("w0", health("dozer-mapping", 1), 0));
  EXPECT_TRUE(m.peers(0).empty());
}

TEST(PeerMonitor, LostOnceAndSeenAgainAfterReturn) {
  PeerMonitor m("dozer-mapping");
  m.on_sample("w1", health("dozer-control", 1), 0);
  auto lost = m.on_writer_lost("w1", "liveliness lost");
  ASSERT_TRUE(lost);
  EXPECT_EQ(lost->kind, PeerEvent::Kind::kLost);
  EXPECT_EQ(lost->reason, "liveliness lost");
  EXPECT_FALSE(m.on_writer_lost("w1", "left the domain")) << "reported once";
  EXPECT_FALSE(m.sees("dozer-control"));
  EXPECT_FALSE(m.on_writer_lost("unknown", "liveliness lost"));
  auto back = m.on_sample("w1", health("dozer-control", 1), 3'000'000'000);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->kind, PeerEvent::Kind::kSeen);
}

TEST(PeerMonitor, PeersCarryAgeAndAliveness) {
  PeerMonitor m("dozer-mapping");
  m.on_sample("w1", health("dozer-control", 1), 1'000'000'000);
  m.on_sample("w2", health("dozer-sim", 1), 1'000'000'000);
  m.on_writer_lost("w2", "liveliness lost");
  const auto peers = m.peers(1'250'000'000);
  ASSERT_EQ(peers.size(), 2u);
  EXPECT_EQ(peers[0].service(), "dozer-control");
  EXPECT_DOUBLE_EQ(peers[0].age_s(), 0.25);
  EXPECT_TRUE(peers[0].alive());
  EXPECT_EQ(peers[1].service(), "dozer-sim");
  EXPECT_FALSE(peers[1].alive());
}

}  // namespace
