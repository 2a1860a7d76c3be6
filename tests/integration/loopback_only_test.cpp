// Nothing leaves loopback (issue 2, item 9): the default configuration of every executable
// sends no packet on any interface but `lo`.
//
// Each run happens in a namespace "mon" that has lo plus a monitored veth "mon0" (up, IPv4
// address, multicast-capable, and a default route through it, so multicast and any other
// destination would really be sent there). Its other end "sink0" sits in a second namespace.
// IPv6 is disabled in both, so the link is silent on its own; a baseline window checks that.
// The counters of mon0 must not move while the executables run and discover each other.
// Two controls show the monitor would catch a leak: a raw multicast datagram, and a service
// started on the two-computer profile pointed at the link.
#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>
#include <memory>
#include <thread>

#include "dozer_itest.hpp"

namespace dozer::itest {
namespace {

using std::chrono::milliseconds;

// Every executable we ship, started with its default configuration. Adding one (dozer-sim)
// is one line here. `ready` is a stdout/stderr line it prints once it has discovered the
// others when all of them run together.
struct Executable {
  std::string name;
  std::vector<std::string> args;
  std::string ready;
  bool exits_by_itself = false;  // tools that finish on their own (spy list --wait)
};

const std::vector<Executable>& executables() {
  static const std::vector<Executable> all = {
      {"dozer-mapping", {"--config", source_path("config/mapping.yaml")}, "peer seen: dozer-control"},
      {"dozer-control", {"--config", source_path("config/control.yaml")}, "peer seen: dozer-mapping"},
      {"dozer-spy", {"list", "--wait", "3"}, "dozer-control", true},
      {"dozer-sim", {"--config", source_path("config/sim.yaml")}, "peer seen: dozer-control"},
  };
  return all;
}

// How long each executable runs before the counters are read again.
constexpr milliseconds kRunWindow{4000};

class MonitoredLink {
 public:
  MonitoredLink() {
    mon.run({"ip", "route", "add", "default", "via", link.address_b, "dev", "mon0"});
  }
  // The link must be silent with nothing running, or the test would measure noise.
  void expect_quiet_baseline() {
    const auto before = mon.counters("mon0");
    std::this_thread::sleep_for(milliseconds(1000));  // a measurement window, not a wait
    const auto after = mon.counters("mon0");
    ASSERT_EQ(after.tx_packets, before.tx_packets) << "monitored link is noisy: " << after.describe();
    baseline = after;
    sink_baseline = sink.counters("sink0");
  }
  void expect_unchanged(const std::string& what) {
    const auto now = mon.counters("mon0");
    const auto sink_now = sink.counters("sink0");
    std::cout << what << ": mon0 " << now.describe() << " (baseline " << baseline.describe()
              << ")\n";
    EXPECT_EQ(now.tx_packets, baseline.tx_packets) << what << " sent packets on mon0";
    EXPECT_EQ(now.tx_bytes, baseline.tx_bytes) << what << " sent bytes on mon0";
    EXPECT_EQ(sink_now.rx_packets, sink_baseline.rx_packets) << what << ": sink received packets";
  }

  NetNamespace mon{"mon"};
  NetNamespace sink{"sink"};
  VethLink link{mon, "mon0", sink, "sink0"};
  InterfaceCounters baseline;
  InterfaceCounters sink_baseline;
};

Process start(const Executable& e, const NetNamespace& ns) {
  std::vector<std::string> argv{binary(e.name)};
  argv.insert(argv.end(), e.args.begin(), e.args.end());
  return Process(e.name, argv, in_namespace(ns));
}

// Runs for the window; a tool may end by itself (exit 0), a service must still be running.
void run_window(Process& p, const Executable& e, Clock::time_point started) {
  const auto left = std::chrono::duration_cast<milliseconds>(started + kRunWindow - Clock::now());
  const auto st = p.wait_exit(std::max(left, milliseconds(0)));
  if (e.exits_by_itself) {
    ASSERT_TRUE(st.has_value() || p.wait_exit(milliseconds(5000)).has_value())
        << e.name << " did not finish";
    EXPECT_EQ(p.exit_status()->exit_code, 0) << p.exit_status()->describe();
  } else {
    EXPECT_FALSE(st.has_value()) << e.name << " ended early: " << st->describe();
    const auto end = p.stop(milliseconds(1500));
    EXPECT_EQ(end.exit_code, 0) << end.describe();
  }
}

class NothingLeavesLoopback : public testing::TestWithParam<std::size_t> {};

TEST_P(NothingLeavesLoopback, ExecutableAloneSendsNothingOnTheMonitoredLink) {
  const Executable& e = executables()[GetParam()];
  MonitoredLink net;
  net.expect_quiet_baseline();
  {
    Process p = start(e, net.mon);
    run_window(p, e, p.started());
  }
  net.expect_unchanged(e.name);
}

INSTANTIATE_TEST_SUITE_P(Executables, NothingLeavesLoopback,
                         testing::Range<std::size_t>(0, executables().size()),
                         [](const testing::TestParamInfo<std::size_t>& param_info) {
                           std::string n = executables()[param_info.param].name;
                           std::replace(n.begin(), n.end(), '-', '_');
                           return n;
                         });

TEST(NothingLeavesLoopbackAll, AllExecutablesTogetherDiscoverEachOtherAndSendNothingOnTheLink) {
  MonitoredLink net;
  net.expect_quiet_baseline();
  {
    std::vector<std::unique_ptr<Process>> running;
    const auto started = Clock::now();
    for (const auto& e : executables()) {
      std::vector<std::string> argv{binary(e.name)};
      argv.insert(argv.end(), e.args.begin(), e.args.end());
      running.push_back(std::make_unique<Process>(e.name, argv, in_namespace(net.mon)));
    }
    // Discovery happened over loopback: each one saw the others.
    for (std::size_t i = 0; i < running.size(); ++i) {
      EXPECT_TRUE(running[i]->wait_for_line(std::regex(executables()[i].ready), milliseconds(6000)))
          << executables()[i].name << " did not print '" << executables()[i].ready << "'";
    }
    for (std::size_t i = 0; i < running.size(); ++i) {
      run_window(*running[i], executables()[i], started);
    }
  }
  net.expect_unchanged("all executables together");
}

// ---- Controls: the monitor sees a leak when there is one. ----

TEST(NothingLeavesLoopbackControl, MonitorCountsAMulticastDatagram) {
  MonitoredLink net;
  net.expect_quiet_baseline();
  // What Fast DDS's default discovery would send: SPDP multicast to 239.255.0.1:7400.
  Process send("send", {"bash", "-c", "echo probe > /dev/udp/239.255.0.1/7400"}, net.mon.spawn());
  ASSERT_TRUE(send.wait_exit(milliseconds(5000)).has_value());
  const auto now = net.mon.counters("mon0");
  EXPECT_GE(now.tx_packets, net.baseline.tx_packets + 1) << now.describe();
}

TEST(NothingLeavesLoopbackControl, MonitorCountsAServiceOnTheLinkProfile) {
  MonitoredLink net;
  net.expect_quiet_baseline();
  {
    Process p("mapping", service_command(kMapping),
              in_namespace(net.mon, {"DOZER_FASTDDS_PROFILE=" + source_path("deploy/fastdds/machine.xml"),
                                     "DOZER_LOCAL_ADDRESS=" + net.link.address_a,
                                     "DOZER_PEER_ADDRESS=" + net.link.address_b}));
    // Discovery announcements to the peer start at once; 5 at 100 ms, then every second.
    const auto deadline = Clock::now() + milliseconds(3000);
    while (Clock::now() < deadline && net.mon.counters("mon0").tx_packets == net.baseline.tx_packets) {
      std::this_thread::sleep_for(milliseconds(50));
    }
  }
  const auto now = net.mon.counters("mon0");
  std::cout << "mapping on machine.xml: mon0 " << now.describe() << "\n";
  EXPECT_GT(now.tx_packets, net.baseline.tx_packets);
}

}  // namespace
}  // namespace dozer::itest
