#include <gtest/gtest.h>
#include <poll.h>

#include "dozer/can/messages.hpp"
#include "dozer/can/safety.hpp"
#include "dozer/can/udp_tunnel.hpp"
#include "dozer/rt/alloc_hook.hpp"

namespace dozer::can {
namespace {

TEST(NoAllocation, CodecsAndSafetyChecker) {
  SafetyRxChecker checker({spec::kLiftValveCommand.id, 50'000'000, 3});
  RollingCounter counter;
  Frame f;
  int accepted = 0;
  const auto before = rt::allocation_count();
  for (int i = 0; i < 1000; ++i) {
    const int64_t t = 1'000'000'000LL + i * 5'000'000LL;
    encode(LiftValveCommand{0.001 * i, true, ControlMode::kAutoLoading, counter.next()}, f);
    f.stamp_ns = t;
    if (checker.check(f, t) == SafetyVerdict::kAccepted) {
      LiftValveCommand c;
      accepted += decode(f, c) == DecodeStatus::kOk ? 1 : 0;
    }
    encode(AngularRate{0.1, 0.2, 0.3, {}, {}, {}, 0.001}, f);
    AngularRate r;
    accepted += decode(f, r) == DecodeStatus::kOk ? 1 : 0;
    encode(HstPressure{1e7, 1e6, 2e7, 2e6}, f);
    accepted += decode_as<HstPressure>(f) ? 1 : 0;
    accepted += find_message(f) != nullptr ? 1 : 0;
  }
  EXPECT_EQ(rt::allocation_count() - before, 0u);
  EXPECT_EQ(accepted, 4000);
}

TEST(NoAllocation, UdpTunnelSendAndDrain) {
  UdpTunnel a({0, 0});
  UdpTunnel b({0, a.local_port()});
  a.set_peer_port(b.local_port());
  Frame f;
  encode(TrackSpeed{1.0, 1.0}, f);
  int received = 0;
  const auto before = rt::allocation_count();
  for (int i = 0; i < 200; ++i) {
    ASSERT_EQ(a.send(f), SendStatus::kOk);
    pollfd p{b.fd(), POLLIN, 0};
    ::poll(&p, 1, 1000);
    Frame in;
    while (b.receive(in)) ++received;
  }
  EXPECT_EQ(rt::allocation_count() - before, 0u);
  EXPECT_EQ(received, 200);
}

}  // namespace
}  // namespace dozer::can
