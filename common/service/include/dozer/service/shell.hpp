#pragma once
// The common shell of every dozer service: command line (CLI11), config file, logging, the DDS
// participant from the XML profile, Health at 2 Hz with peer tracking, systemd readiness and
// watchdog, and clean shutdown on SIGINT/SIGTERM. A service's main() is then a few lines:
//
//   int main(int argc, char** argv) {
//     dozer::service::Spec spec{"dozer-mapping", "config/mapping.yaml"};
//     return dozer::service::run<MappingConfig>(argc, argv, spec, [](Context<MappingConfig>& ctx) {
//       auto app = std::make_shared<MappingApp>(ctx);  // writers/readers, handlers on ctx.loop
//       return app;  // kept alive until the loop ends, destroyed before the participant
//     });
//   }
//
// Exit codes: 0 after SIGINT/SIGTERM, 2 for bad input (missing or malformed config, unknown
// profile, missing XML, bad arguments) with a one-line message on stderr, 1 for a runtime failure.

#include <chrono>
#include <cstdio>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "dozer/config/config.hpp"
#include "dozer/dds/participant.hpp"
#include "dozer/dds/wait_loop.hpp"
#include "dozer/service/health.hpp"

namespace dozer::service {

// `dds:` section of every service config.
struct DdsConfig {
  int domain = 42;                           // DDS domain id
  std::string profile_file;                  // empty: $DOZER_FASTDDS_PROFILE or deploy/fastdds/loopback.xml
  std::string profile = "dozer_participant"; // participant profile name in that file
};
void read(const config::Node& n, DdsConfig& c);

// `log:` section.
struct LogConfig {
  std::string level = "info";  // trace | debug | info | warn | error
};
void read(const config::Node& n, LogConfig& c);

// `health:` section.
struct HealthConfig {
  double period_s = 0.5;  // [s] Health publication period (2 Hz)
};
void read(const config::Node& n, HealthConfig& c);

// The sections every service has. A service config derives from it and reads them with
// read_common() before its own keys.
struct CommonConfig {
  DdsConfig dds;
  LogConfig log;
  HealthConfig health;
};
void read_common(const config::Node& n, CommonConfig& c);

struct Spec {
  std::string service;         // "dozer-mapping"
  std::string default_config;  // "config/mapping.yaml" (found as dozer/service/paths.hpp says)
  std::string description;     // one line for --help
};

// What the service's setup function gets. Everything lives until run() returns.
class HealthPublisher;
template <typename Config>
struct Context {
  Config config;
  std::string config_path;
  dds::Participant& participant;
  dds::WaitLoop& loop;
  HealthPublisher& health;
};

// Own Health contents; the setup function may keep a reference and update counters from the
// loop thread (not thread-safe by design: only the loop thread touches it).
class HealthPublisher {
 public:
  void set_state(uint8_t state) { state_ = state; }
  void set_counter(const std::string& name, int64_t value);
  void set_gauge(const std::string& name, double value);
  void set_faults(std::vector<std::string> faults) { faults_ = std::move(faults); }
  const PeerMonitor& peers() const { return *monitor_; }

 private:
  friend class ShellImpl;
  uint8_t state_ = 1;  // OK
  std::vector<std::pair<std::string, int64_t>> counters_;
  std::vector<std::pair<std::string, double>> gauges_;
  std::vector<std::string> faults_;
  PeerMonitor* monitor_ = nullptr;
};

namespace detail {
struct Parsed {
  int exit_code = -1;  // >= 0: exit now with it
  std::string config_path;
  std::string profile_file;
  std::string profile;
  int domain = -1;
  std::string log_level;
  bool print_config = false;
  std::vector<std::string> overlays;  // --overlay FILE: extra YAML merged over the config
  std::vector<std::string> sets;      // --set key.path=value
};
Parsed parse_command_line(int argc, char** argv, const Spec& spec);
// Applies the command line over the config's common sections.
void apply_overrides(const Parsed& p, CommonConfig& c);
// Runs the shell with an already loaded config; `setup` wires the service in.
using Holder = std::shared_ptr<void>;
int run_shell(const Spec& spec, CommonConfig& common, const std::string& config_path,
              const std::function<Holder(dds::Participant&, dds::WaitLoop&, HealthPublisher&)>& setup);
// "<service>: error: <message>" on stderr; returns exit_code (2: bad input, 1: runtime failure).
int report_error(const Spec& spec, const std::string& message, int exit_code = 2);
}  // namespace detail

template <typename Config>
int run(int argc, char** argv, const Spec& spec,
        const std::function<std::shared_ptr<void>(Context<Config>&)>& setup) {
  const auto parsed = detail::parse_command_line(argc, argv, spec);
  if (parsed.exit_code >= 0) return parsed.exit_code;
  Config cfg;
  try {
    config::Overrides overrides;
    for (const auto& f : parsed.overlays) overrides.files.emplace_back(f);
    overrides.set = parsed.sets;
    cfg = config::load_file<Config>(parsed.config_path, overrides);
  } catch (const config::Error& e) {
    return detail::report_error(spec, e.what());
  }
  detail::apply_overrides(parsed, cfg);
  if (parsed.print_config) {
    std::fputs(config::to_yaml(cfg).c_str(), stdout);
    std::fputs("\n", stdout);
    return 0;
  }
  return detail::run_shell(spec, cfg, parsed.config_path,
                           [&](dds::Participant& p, dds::WaitLoop& loop, HealthPublisher& health) {
                             Context<Config> ctx{cfg, parsed.config_path, p, loop, health};
                             return setup(ctx);
                           });
}

}  // namespace dozer::service
