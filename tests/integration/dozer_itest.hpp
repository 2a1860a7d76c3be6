// What the integration tests know about dozer's executables: where they are, how each is
// started with its default configuration, and the log lines the services promise.
#pragma once

#include <filesystem>
#include <regex>
#include <string>
#include <vector>

#include "netns.hpp"
#include "process.hpp"

namespace dozer::itest {

// build/bin/<name> (DOZER_BINARY_DIR is the build tree the test was built in).
inline std::string binary(const std::string& name) {
  return std::string(DOZER_BINARY_DIR) + "/bin/" + name;
}
// <repo>/<relative>
inline std::string source_path(const std::string& relative) {
  return std::string(DOZER_SOURCE_DIR) + "/" + relative;
}

struct Service {
  std::string name;    // executable and service name, e.g. "dozer-mapping"
  std::string config;  // its default config file, relative to the repository
};
inline const Service kMapping{"dozer-mapping", "config/mapping.yaml"};
inline const Service kControl{"dozer-control", "config/control.yaml"};

// argv for a service with its default config, plus `extra` arguments.
inline std::vector<std::string> service_command(const Service& s,
                                                std::vector<std::string> extra = {}) {
  std::vector<std::string> argv{binary(s.name), "--config", source_path(s.config)};
  argv.insert(argv.end(), extra.begin(), extra.end());
  return argv;
}

// Children run from the repository root, with a clean environment plus `extra` variables.
inline SpawnOptions in_namespace(const NetNamespace& ns, std::vector<std::string> extra = {}) {
  auto env = minimal_environment();
  env.insert(env.end(), extra.begin(), extra.end());
  SpawnOptions options = ns.spawn(std::move(env));
  options.working_directory = DOZER_SOURCE_DIR;
  return options;
}

// The services' log contract: one line when the peer's health is first seen, one when its
// liveliness is lost.
// The two-computer environment (deploy/fastdds/machine.xml, as /etc/default/dozer sets it for the
// systemd units) of the host on side A of `link` (`side_a`) or on side B.
inline std::vector<std::string> machine_profile_env(const VethLink& link, bool side_a) {
  const std::string& local = side_a ? link.address_a : link.address_b;
  const std::string& peer = side_a ? link.address_b : link.address_a;
  return {"DOZER_FASTDDS_PROFILE=" + source_path("deploy/fastdds/machine.xml"), "DOZER_LOCAL_ADDRESS=" + local,
          "DOZER_PEER_ADDRESS=" + peer};
}

inline std::regex peer_seen(const std::string& peer) {
  return std::regex("peer seen: " + peer + " state=OK");
}
inline std::regex peer_lost(const std::string& peer) { return std::regex("peer lost: " + peer); }

inline double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

// argv of `dozer-spy echo TOPIC` for `timeout_s` [s], ending after `count` samples (0: no count);
// `max_inline_bytes` > 0 prints byte sequences longer than that as their length only (map tiles).
inline std::vector<std::string> spy_echo(const std::string& topic, int timeout_s, int count = 0,
                                         int max_inline_bytes = 0) {
  std::vector<std::string> argv{binary("dozer-spy"), "echo", topic, "--timeout", std::to_string(timeout_s)};
  if (max_inline_bytes > 0) argv.insert(argv.end(), {"--max-inline-bytes", std::to_string(max_inline_bytes)});
  if (count > 0) argv.insert(argv.end(), {"--count", std::to_string(count)});
  return argv;
}

}  // namespace dozer::itest
