#include "netns.hpp"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace dozer::itest {
namespace {

constexpr std::string_view kPrefix = "dzt-";
std::atomic<int> g_sequence{0};

// Deletes harness namespaces whose creating process is gone (a test killed by a timeout).
void sweep_stale_namespaces() {
  for (const auto& name : harness_namespaces()) {
    // dzt-<pid>-<seq>-<role>
    const auto dash = name.find('-', kPrefix.size());
    if (dash == std::string::npos) {
      continue;
    }
    pid_t owner = 0;
    try {
      owner = static_cast<pid_t>(std::stol(name.substr(kPrefix.size(), dash - kPrefix.size())));
    } catch (const std::exception&) {
      continue;
    }
    if (owner > 0 && owner != ::getpid() && ::kill(owner, 0) != 0 && errno == ESRCH) {
      run_command({"ip", "netns", "del", name}, Duration(5000));
    }
  }
}

void wait_until_up(const NetNamespace& ns, const std::string& dev) {
  const auto deadline = Clock::now() + Duration(3000);
  while (Clock::now() < deadline) {
    const auto r = run_command({"ip", "-n", ns.name(), "-o", "link", "show", "dev", dev});
    if (r.ok() && r.out.find("LOWER_UP") != std::string::npos) {
      return;
    }
    std::this_thread::sleep_for(Duration(20));
  }
  throw std::runtime_error("interface " + dev + " in " + ns.name() + " did not come up");
}

}  // namespace

std::string InterfaceCounters::describe() const {
  std::ostringstream out;
  out << "rx " << rx_packets << " pkt / " << rx_bytes << " B, tx " << tx_packets << " pkt / "
      << tx_bytes << " B";
  return out.str();
}

std::vector<std::string> harness_namespaces() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/run/netns", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.starts_with(kPrefix)) {
      names.push_back(name);
    }
  }
  return names;
}

NetNamespace::NetNamespace(std::string_view role) {
  sweep_stale_namespaces();
  name_ = std::string(kPrefix) + std::to_string(::getpid()) + "-" +
          std::to_string(g_sequence++) + "-" + std::string(role);
  run_checked({"ip", "netns", "add", name_});
  try {
    // IPv6 off before any interface other than lo exists: new interfaces inherit "default".
    run({"sysctl", "-q", "-w", "net.ipv6.conf.all.disable_ipv6=1",
         "net.ipv6.conf.default.disable_ipv6=1"});
    run_checked({"ip", "-n", name_, "link", "set", "lo", "up"});
  } catch (...) {
    run_command({"ip", "netns", "del", name_});
    throw;
  }
}

NetNamespace::~NetNamespace() {
  const auto r = run_command({"ip", "netns", "del", name_}, Duration(10000));
  if (!r.ok()) {
    std::cerr << "warning: could not delete network namespace " << name_ << ": " << r.err;
  }
}

SpawnOptions NetNamespace::spawn(std::vector<std::string> env) const {
  SpawnOptions options;
  options.netns = name_;
  options.env = std::move(env);
  return options;
}

std::string NetNamespace::run(std::vector<std::string> argv) const {
  SpawnOptions options;
  options.netns = name_;
  return run_checked(std::move(argv), Duration(10000), options);
}

InterfaceCounters NetNamespace::counters(const std::string& dev) const {
  // `ip netns exec` mounts a sysfs of the namespace, so /sys/class/net shows its interfaces.
  const std::string dir = "/sys/class/net/" + dev + "/statistics/";
  const std::string out = run_checked({"ip", "netns", "exec", name_, "cat", dir + "rx_packets",
                                       dir + "rx_bytes", dir + "tx_packets", dir + "tx_bytes"});
  std::istringstream in(out);
  InterfaceCounters c;
  if (!(in >> c.rx_packets >> c.rx_bytes >> c.tx_packets >> c.tx_bytes)) {
    throw std::runtime_error("cannot parse counters of " + dev + " in " + name_ + ": " + out);
  }
  return c;
}

std::vector<std::string> NetNamespace::interfaces() const {
  const std::string out = run_checked({"ip", "-n", name_, "-o", "link", "show"});
  std::vector<std::string> names;
  std::istringstream in(out);
  std::string line;
  while (std::getline(in, line)) {
    // "2: veth0@if3: <...>" -> "veth0"
    const auto colon = line.find(": ");
    if (colon == std::string::npos) {
      continue;
    }
    auto name = line.substr(colon + 2, line.find(':', colon + 2) - colon - 2);
    names.push_back(name.substr(0, name.find('@')));
  }
  return names;
}

VethLink::VethLink(const NetNamespace& a, std::string dev_a_name, const NetNamespace& b,
                   std::string dev_b_name)
    : ns_a(a), ns_b(b), dev_a(std::move(dev_a_name)), dev_b(std::move(dev_b_name)) {
  const int subnet = (static_cast<int>(::getpid()) + g_sequence++) % 250;
  const std::string base = "10.77." + std::to_string(subnet) + ".";
  address_a = base + "1";
  address_b = base + "2";
  // Both ends are created directly inside their namespaces: nothing appears in the host's.
  run_checked({"ip", "link", "add", dev_a, "netns", a.name(), "type", "veth", "peer", "name",
               dev_b, "netns", b.name()});
  run_checked({"ip", "-n", a.name(), "addr", "add", address_a + "/30", "dev", dev_a});
  run_checked({"ip", "-n", b.name(), "addr", "add", address_b + "/30", "dev", dev_b});
  run_checked({"ip", "-n", a.name(), "link", "set", dev_a, "up"});
  run_checked({"ip", "-n", b.name(), "link", "set", dev_b, "up"});
  wait_until_up(a, dev_a);
  wait_until_up(b, dev_b);
}

}  // namespace dozer::itest
