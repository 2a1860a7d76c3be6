// The harness itself: process capture and ending, namespaces and their cleanup, veth counters.
// Needs root (network namespaces); label "integration".
#include <gtest/gtest.h>

#include <algorithm>

#include "netns.hpp"
#include "process.hpp"

namespace dozer::itest {
namespace {

using std::chrono::milliseconds;

TEST(Harness, CapturesStdoutStderrAndExitCode) {
  Process p("sh", {"sh", "-c", "echo to-out; echo to-err >&2; exit 3"});
  const auto st = p.wait_exit(milliseconds(5000));
  ASSERT_TRUE(st.has_value());
  EXPECT_TRUE(st->exited);
  EXPECT_EQ(st->exit_code, 3);
  EXPECT_TRUE(p.wait_for_line(std::regex("^to-out$"), milliseconds(1000), Stream::kStdout));
  EXPECT_TRUE(p.wait_for_line(std::regex("^to-err$"), milliseconds(1000), Stream::kStderr));
  EXPECT_FALSE(p.wait_for_line(std::regex("^to-err$"), milliseconds(100), Stream::kStdout));
}

TEST(Harness, WaitForLineGivesUpAtItsDeadlineAndStopEndsTheProcessWithSigterm) {
  Process p("sleep", {"sleep", "30"});
  const auto before = Clock::now();
  EXPECT_FALSE(p.wait_for_line(std::regex("never"), milliseconds(300)).has_value());
  const double waited = std::chrono::duration<double>(Clock::now() - before).count();
  EXPECT_GE(waited, 0.3);
  EXPECT_LT(waited, 5.0);
  const auto st = p.stop(milliseconds(2000));
  EXPECT_FALSE(st.exited);
  EXPECT_EQ(st.term_signal, SIGTERM);
}

TEST(Harness, StopEscalatesToSigkillWhenSigtermIsIgnored) {
  // SIG_IGN survives exec, so `sleep` ignores SIGTERM here.
  Process p("stubborn", {"sh", "-c", "trap '' TERM; echo ready; exec sleep 30"});
  ASSERT_TRUE(p.wait_for_line(std::regex("^ready$"), milliseconds(5000)));
  const auto st = p.stop(milliseconds(300));
  EXPECT_FALSE(st.exited);
  EXPECT_EQ(st.term_signal, SIGKILL);
}

TEST(Harness, ReportsAnExecutableThatCannotBeStarted) {
  EXPECT_THROW(Process("missing", {"/nonexistent/dozer-nothing"}), std::runtime_error);
}

TEST(Harness, NamespaceHasOnlyLoopbackAndIsDeletedAtScopeEnd) {
  std::string name;
  {
    NetNamespace ns("self");
    name = ns.name();
    EXPECT_EQ(ns.interfaces(), std::vector<std::string>{"lo"});
    const auto names = harness_namespaces();
    EXPECT_NE(std::find(names.begin(), names.end(), name), names.end());
    // A process started in it sees that namespace, not the host's.
    SpawnOptions options = ns.spawn();
    Process p("ip", {"ip", "-o", "link", "show"}, options);
    ASSERT_TRUE(p.wait_exit(milliseconds(5000)));
    p.wait_drained(milliseconds(1000));
    EXPECT_EQ(p.line_count(), 1U) << p.text();
    EXPECT_NE(p.text().find("lo:"), std::string::npos);
  }
  const auto names = harness_namespaces();
  EXPECT_EQ(std::find(names.begin(), names.end(), name), names.end());
}

TEST(Harness, VethCountersCountAPacketSentAcrossTheLink) {
  NetNamespace a("a");
  NetNamespace b("b");
  VethLink link(a, "left0", b, "right0");
  const auto a0 = a.counters("left0");
  const auto b0 = b.counters("right0");
  // One UDP datagram from a to b (bash opens /dev/udp/<host>/<port> itself).
  Process send("send", {"bash", "-c", "echo probe > /dev/udp/" + link.address_b + "/9"},
               a.spawn());
  const auto st = send.wait_exit(milliseconds(5000));
  ASSERT_TRUE(st.has_value());
  EXPECT_EQ(st->exit_code, 0);
  const auto a1 = a.counters("left0");
  const auto b1 = b.counters("right0");
  // ARP request + the datagram at least.
  EXPECT_GE(a1.tx_packets, a0.tx_packets + 2) << a1.describe();
  EXPECT_GE(b1.rx_packets, b0.rx_packets + 2) << b1.describe();
}

}  // namespace
}  // namespace dozer::itest
