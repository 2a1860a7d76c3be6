// Both services discover each other's Health: on one computer over the loopback profile, and
// as two computers (two namespaces joined by a veth pair) over deploy/fastdds/machine.xml.
#include <gtest/gtest.h>

#include <iostream>

#include "dozer_itest.hpp"

namespace dozer::itest {
namespace {

using std::chrono::milliseconds;

// DESIGN §5 / issue 2: each service sees the other's health within 3 s of both running.
constexpr milliseconds kDiscoveryBound{3000};

// Waits for `observer` to report `peer`'s health, at most kDiscoveryBound after `since`.
// Returns the measured time [s] or fails the test.
double expect_sees(Process& observer, const std::string& peer, Clock::time_point since) {
  const auto left = std::chrono::duration_cast<milliseconds>(since + kDiscoveryBound - Clock::now());
  const auto line = observer.wait_for_line(peer_seen(peer), std::max(left, milliseconds(0)));
  EXPECT_TRUE(line.has_value()) << observer.label() << " did not report '" << peer
                                << "' within " << kDiscoveryBound.count() << " ms";
  return line ? seconds(line->arrived - since) : -1.0;
}

void expect_clean_exit(Process& p) {
  // Contract: exit 0 on SIGTERM within 1 s (0.5 s slack for a loaded CI machine).
  const auto st = p.stop(milliseconds(1500));
  EXPECT_TRUE(st.exited) << p.label() << ": " << st.describe();
  EXPECT_EQ(st.exit_code, 0) << p.label() << ": " << st.describe();
}

TEST(Discovery, LoopbackServicesSeeEachOthersHealthWithin3s) {
  NetNamespace ns("loop");
  Process mapping("mapping", service_command(kMapping), in_namespace(ns));
  Process control("control", service_command(kControl), in_namespace(ns));
  const auto both_started = control.started();
  const double m = expect_sees(mapping, kControl.name, both_started);
  const double c = expect_sees(control, kMapping.name, both_started);
  std::cout << "loopback discovery: mapping saw control after " << m << " s, control saw mapping after "
            << c << " s\n";
  expect_clean_exit(control);
  expect_clean_exit(mapping);
}

TEST(Discovery, TwoHostServicesSeeEachOthersHealthAcrossTheLink) {
  NetNamespace perception("perception");
  NetNamespace rtbox("rtbox");
  VethLink link(perception, "perc0", rtbox, "rt0");
  const auto perc_before = perception.counters("perc0");
  const auto rt_before = rtbox.counters("rt0");

  // The two-computer profile as the systemd units select it (machine_profile_env).
  Process mapping("mapping", service_command(kMapping),
                  in_namespace(perception, machine_profile_env(link, true)));
  Process control("control", service_command(kControl),
                  in_namespace(rtbox, machine_profile_env(link, false)));
  const auto both_started = control.started();
  const double m = expect_sees(mapping, kControl.name, both_started);
  const double c = expect_sees(control, kMapping.name, both_started);
  std::cout << "two-host discovery: mapping saw control after " << m << " s, control saw mapping after "
            << c << " s\n";

  // The samples crossed the link: the namespaces share nothing else (no SHM in machine.xml,
  // and each namespace has its own lo).
  const auto perc_after = perception.counters("perc0");
  const auto rt_after = rtbox.counters("rt0");
  std::cout << "perc0 " << perc_after.describe() << "\nrt0   " << rt_after.describe() << "\n";
  EXPECT_GT(perc_after.tx_packets, perc_before.tx_packets);
  EXPECT_GT(perc_after.rx_packets, perc_before.rx_packets);
  EXPECT_GT(rt_after.tx_packets, rt_before.tx_packets);
  EXPECT_GT(rt_after.rx_packets, rt_before.rx_packets);
  expect_clean_exit(control);
  expect_clean_exit(mapping);
}

TEST(Discovery, TwoHostLinkDownIsReportedAsPeerLostOnBothSides) {
  // If anything but the link carried the traffic, pulling the link would go unnoticed.
  NetNamespace perception("perception");
  NetNamespace rtbox("rtbox");
  VethLink link(perception, "perc0", rtbox, "rt0");
  Process mapping("mapping", service_command(kMapping),
                  in_namespace(perception, machine_profile_env(link, true)));
  Process control("control", service_command(kControl),
                  in_namespace(rtbox, machine_profile_env(link, false)));
  expect_sees(mapping, kControl.name, control.started());
  expect_sees(control, kMapping.name, control.started());
  ASSERT_FALSE(testing::Test::HasFailure());

  const auto cut = Clock::now();
  perception.run({"ip", "link", "set", "perc0", "down"});
  const auto lost_m = mapping.wait_for_line(peer_lost(kControl.name), milliseconds(5000));
  const auto lost_c = control.wait_for_line(peer_lost(kMapping.name), milliseconds(5000));
  ASSERT_TRUE(lost_m.has_value()) << "mapping did not report control lost after the link went down";
  ASSERT_TRUE(lost_c.has_value()) << "control did not report mapping lost after the link went down";
  std::cout << "link down: mapping reported control lost after " << seconds(lost_m->arrived - cut)
            << " s, control reported mapping lost after " << seconds(lost_c->arrived - cut) << " s\n";
  // Liveliness lease 1 s; 2.5 s allows for the last assertion's phase and scheduling.
  EXPECT_LT(seconds(lost_m->arrived - cut), 2.5);
  EXPECT_LT(seconds(lost_c->arrived - cut), 2.5);
}

}  // namespace
}  // namespace dozer::itest
