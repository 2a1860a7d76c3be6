// Private network namespaces and veth links for integration tests (needs root, iproute2).
//
// A NetNamespace is created with a name unique to this test process and run
// ("dzt-<pid>-<seq>-<role>"), has only `lo` (up) and IPv6 disabled (so no link-local
// autoconfiguration, DAD or router solicitation ever puts a packet on a test link), and is
// deleted when the object goes away — deleting it also destroys any veth end inside it.
// Namespaces left behind by a test process that was killed (its PID no longer alive) are
// swept the next time a harness process creates one.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "process.hpp"

namespace dozer::itest {

// Packet and byte counters of one interface, from /sys/class/net/<dev>/statistics.
struct InterfaceCounters {
  std::uint64_t rx_packets = 0;
  std::uint64_t rx_bytes = 0;
  std::uint64_t tx_packets = 0;
  std::uint64_t tx_bytes = 0;
  std::string describe() const;
};

class NetNamespace {
 public:
  explicit NetNamespace(std::string_view role);
  ~NetNamespace();
  NetNamespace(const NetNamespace&) = delete;
  NetNamespace& operator=(const NetNamespace&) = delete;

  const std::string& name() const { return name_; }
  // Spawn options that place a process in this namespace with the given environment.
  SpawnOptions spawn(std::vector<std::string> env = minimal_environment()) const;
  // Runs a short command inside the namespace; throws unless it exits 0.
  std::string run(std::vector<std::string> argv) const;
  InterfaceCounters counters(const std::string& dev) const;
  // Names of all interfaces in the namespace.
  std::vector<std::string> interfaces() const;

 private:
  std::string name_;
};

// A veth pair with one end in each namespace, both up, with /30 IPv4 addresses. The subnet
// 10.77.<n>.0/30 is chosen from this process's PID (the namespaces are private, so this only
// keeps transcripts of parallel runs apart).
struct VethLink {
  VethLink(const NetNamespace& a, std::string dev_a, const NetNamespace& b, std::string dev_b);
  const NetNamespace& ns_a;
  const NetNamespace& ns_b;
  std::string dev_a;
  std::string dev_b;
  std::string address_a;  // e.g. "10.77.12.1"
  std::string address_b;  // e.g. "10.77.12.2"
};

// Lists namespaces created by the harness (name prefix "dzt-"), for cleanup checks.
std::vector<std::string> harness_namespaces();

}  // namespace dozer::itest
