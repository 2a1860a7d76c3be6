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
// profile, missing XML, bad arguments) with a one-line message on stderr, 1 for a runtime failure
// (while starting, or later: an exception in a wait-set handler or in a worker thread the service
// runs through Supervisor::guard — see Supervisor).
//
// Process robustness (docs/operations.md "Restart behaviour"): a worker's failure is logged,
// published in one last Health (state FAULT, the failure as fault text), the service is
// destroyed normally (dozer-mapping writes its store there) and the process exits 1, so
// systemd's Restart=on-failure brings it back. The systemd watchdog (WATCHDOG=1) is fed by the
// shell's tick only while every progress counter the service registered (Supervisor::watch)
// keeps advancing; a stalled one is logged, shown in Health (FAULT) and starves the watchdog,
// so systemd kills and restarts the process.

#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <mutex>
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

// Worker-thread failures and progress, for the shell (thread-safe unless noted).
class Supervisor {
 public:
  // A thread of the service failed: logs "<who> failed: <what>" (error), and makes the shell put
  // Health in FAULT with that text, publish it, stop the loop and exit 1 after destroying the
  // service. The first failure wins; later ones are logged only.
  void fail(const std::string& who, const std::string& what);
  // Runs `body`, turning any exception it lets out into fail(who, what()). For thread bodies.
  template <class F>
  void guard(const std::string& who, F&& body) noexcept {
    try {
      body();
    } catch (const std::exception& e) {
      fail(who, e.what());
    } catch (...) {
      fail(who, "unknown exception");
    }
  }
  bool failed() const { return failed_.load(); }
  // "<who> failed: <what>" of the first failure ("" before any).
  std::string failure() const;

  // Registers a progress counter (before the loop runs; setup thread only): the shell feeds the
  // systemd watchdog only while `counter` has changed within the last `stall`. `counter` must
  // outlive the loop. Without any registration the watchdog is fed by the loop alone.
  void watch(std::string name, const std::atomic<std::uint64_t>& counter, std::chrono::milliseconds stall);
  // The shell's side (loop thread only): true when every watched counter changed within its
  // stall time before `now`; the stalled ones' names go to `stalled` (cleared first).
  bool progressing(std::chrono::steady_clock::time_point now, std::vector<std::string>& stalled);

 private:
  struct Watch {
    std::string name;
    const std::atomic<std::uint64_t>* counter;
    std::chrono::milliseconds stall;
    std::uint64_t last = 0;
    std::chrono::steady_clock::time_point changed{};
  };
  std::atomic<bool> failed_{false};
  mutable std::mutex mutex_;
  std::string failure_;
  std::vector<Watch> watches_;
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
  Supervisor& supervisor;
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
              const std::function<Holder(dds::Participant&, dds::WaitLoop&, HealthPublisher&, Supervisor&)>& setup);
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
                           [&](dds::Participant& p, dds::WaitLoop& loop, HealthPublisher& health,
                               Supervisor& supervisor) {
                             Context<Config> ctx{cfg, parsed.config_path, p, loop, health, supervisor};
                             return setup(ctx);
                           });
}

}  // namespace dozer::service
