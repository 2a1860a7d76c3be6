#include "dozer/service/shell.hpp"

#include <spdlog/spdlog.h>
#include <systemd/sd-daemon.h>
#include <sched.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cstdlib>
#include <fastdds/dds/core/status/StatusMask.hpp>
#include <sstream>

#include "dozer/dds/endpoint.hpp"
#include "dozer/dds/profile.hpp"
#include "dozer/dds/signals.hpp"
#include "dozer/dds/time.hpp"
#include "dozer/log/log.hpp"
#include "dozer/service/paths.hpp"
#include "dozer_msgs/msg/HealthPubSubTypes.h"

namespace dozer::service {

using namespace eprosima::fastdds::dds;

void read(const config::Node& n, DdsConfig& c) {
  n.get("domain", c.domain, config::Range{0, 232});
  n.get("profile_file", c.profile_file);
  n.get("profile", c.profile, config::non_empty());
}

void read(const config::Node& n, LogConfig& c) {
  n.get("level", c.level, config::OneOf{"trace", "debug", "info", "warn", "error"});
}

void read(const config::Node& n, HealthConfig& c) {
  n.get("period_s", c.period_s, config::Range{0.05, 10.0});
}

void read_common(const config::Node& n, CommonConfig& c) {
  n.get("dds", c.dds);
  n.get("log", c.log);
  n.get("health", c.health);
}

void HealthPublisher::set_counter(const std::string& name, int64_t value) {
  for (auto& [n, v] : counters_) {
    if (n == name) {
      v = value;
      return;
    }
  }
  counters_.emplace_back(name, value);
}

void HealthPublisher::set_gauge(const std::string& name, double value) {
  for (auto& [n, v] : gauges_) {
    if (n == name) {
      v = value;
      return;
    }
  }
  gauges_.emplace_back(name, value);
}

void Supervisor::fail(const std::string& who, const std::string& what) {
  std::lock_guard lock(mutex_);
  spdlog::error("{} failed: {}", who, what);
  if (failed_.load()) return;
  failure_ = who + " failed: " + what;
  failed_.store(true);
}

std::string Supervisor::failure() const {
  std::lock_guard lock(mutex_);
  return failure_;
}

void Supervisor::watch(std::string name, const std::atomic<std::uint64_t>& counter, std::chrono::milliseconds stall) {
  watches_.push_back(Watch{std::move(name), &counter, stall, counter.load(), std::chrono::steady_clock::now()});
}

bool Supervisor::progressing(std::chrono::steady_clock::time_point now, std::vector<std::string>& stalled) {
  stalled.clear();
  for (Watch& w : watches_) {
    const std::uint64_t v = w.counter->load(std::memory_order_relaxed);
    if (v != w.last) {
      w.last = v;
      w.changed = now;
    } else if (now - w.changed > w.stall) {
      stalled.push_back(w.name);
    }
  }
  return stalled.empty();
}

namespace detail {

int report_error(const Spec& spec, const std::string& message, int exit_code) {
  std::fprintf(stderr, "%s: error: %s\n", spec.service.c_str(), message.c_str());
  return exit_code;
}

Parsed parse_command_line(int argc, char** argv, const Spec& spec) {
  Parsed p;
  p.config_path = spec.default_config;
  CLI::App app{spec.description, spec.service};
  app.set_version_flag("--version", std::string(spec.service) + " " + DOZER_VERSION);
  auto* config_option =
      app.add_option("-c,--config", p.config_path,
                     "YAML config file (default: " + spec.default_config +
                         " in the working directory or the source tree, else the installed "
                         "copy in " + sysconfdir() + ")");
  app.add_option("--profile-file", p.profile_file,
                 "Fast DDS XML profile file (default: config dds.profile_file, $DOZER_FASTDDS_PROFILE, "
                 "deploy/fastdds/loopback.xml)");
  app.add_option("--profile", p.profile, "participant profile name in that file (default: config dds.profile)");
  app.add_option("--domain", p.domain, "DDS domain id (default: config dds.domain)")
      ->check(CLI::Range(0, 232));
  app.add_option("--log-level", p.log_level, "trace|debug|info|warn|error")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}));
  app.add_option("--overlay", p.overlays, "YAML file merged over the config (repeatable)");
  app.add_option("--set", p.sets, "override one config key: key.path=value (repeatable)");
  app.add_flag("--print-config", p.print_config, "print the effective config as YAML and exit");
  try {
    app.parse(argc, argv);
    // Not given: the default may live in the source tree or in /etc/dozer (dozer/service/paths.hpp).
    if (config_option->count() == 0) p.config_path = find_data_file(spec.default_config).string();
  } catch (const CLI::CallForHelp& e) {
    p.exit_code = app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    p.exit_code = app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "%s: error: %s (see --help)\n", spec.service.c_str(), e.what());
    p.exit_code = 2;
  }
  return p;
}

void apply_overrides(const Parsed& p, CommonConfig& c) {
  if (!p.profile_file.empty()) c.dds.profile_file = p.profile_file;
  if (!p.profile.empty()) c.dds.profile = p.profile;
  if (p.domain >= 0) c.dds.domain = p.domain;
  if (!p.log_level.empty()) c.log.level = p.log_level;
}

}  // namespace detail

// The running shell: participant, Health writer/reader, peer events, watchdog.
class ShellImpl {
 public:
  ShellImpl(const Spec& spec, const CommonConfig& /*cfg*/, dds::Participant& participant,
            HealthPublisher& health)
      : spec_(spec),
        health_(health),
        monitor_(spec.service),
        writer_(participant, "rt/dozer/health", "health"),
        reader_(participant, "rt/dozer/health", "health"),
        start_ns_(dds::now_ns()) {
    health_.monitor_ = &monitor_;
    char host[256] = {};
    gethostname(host, sizeof(host) - 1);
    host_ = host;
  }

  void attach(dds::WaitLoop& loop) {
    StatusMask mask = StatusMask::data_available();
    mask << StatusMask::liveliness_changed() << StatusMask::subscription_matched();
    loop.add(reader_.condition(mask),
             [this] { on_reader_status(); });
  }

  // MANUAL_BY_TOPIC liveliness (see the health profile): asserted every shell tick.
  void assert_liveliness() { writer_.get().assert_liveliness(); }

  // The Health state and faults the shell itself imposes (a worker failure, a stalled
  // progress counter) over the service's own; empty: the service's.
  void override_faults(std::vector<std::string> faults) { shell_faults_ = std::move(faults); }

  void publish() {
    dozer_msgs::msg::Health h;
    const int64_t now = dds::now_ns();
    h.stamp(dds::to_msg(now));
    h.service(spec_.service);
    h.host(host_.substr(0, 64));
    h.pid(static_cast<uint32_t>(getpid()));
    h.version(DOZER_VERSION);
    h.state(shell_faults_.empty() ? health_.state_ : dozer_msgs::msg::Health_Constants::FAULT);
    h.uptime_s(static_cast<double>(now - start_ns_) * 1e-9);
    for (const auto& f : shell_faults_) h.faults().push_back(f.substr(0, 128));
    for (const auto& f : health_.faults_) {
      if (h.faults().size() < 32) h.faults().push_back(f.substr(0, 128));
    }
    namespace hc = dozer_msgs::msg::Health_Constants;
    // Samples of any topic whose bytes did not decode (dds::malformed_samples): refused before
    // the service saw them; every service reports its own.
    health_.set_counter("dds_malformed_samples", static_cast<std::int64_t>(dds::malformed_samples()));
    if (!overflow_logged_ && (health_.counters_.size() > hc::MAX_COUNTERS || health_.gauges_.size() > hc::MAX_GAUGES)) {
      overflow_logged_ = true;  // a service that outgrows the type must not lose counters silently
      spdlog::error("health: {} counters / {} gauges set, the Health type holds {} / {}: the rest are not published",
                    health_.counters_.size(), health_.gauges_.size(), hc::MAX_COUNTERS, hc::MAX_GAUGES);
    }
    for (const auto& [name, value] : health_.counters_) {
      if (h.counters().size() >= hc::MAX_COUNTERS) break;
      dozer_msgs::msg::Counter c;
      c.name(name.substr(0, 48));
      c.value(value);
      h.counters().push_back(c);
    }
    for (const auto& [name, value] : health_.gauges_) {
      if (h.gauges().size() >= hc::MAX_GAUGES) break;
      dozer_msgs::msg::Gauge g;
      g.name(name.substr(0, 48));
      g.value(value);
      h.gauges().push_back(g);
    }
    h.peers(monitor_.peers(now));
    writer_.write(h);
  }

 private:
  static std::string handle_id(const InstanceHandle_t& handle) {
    std::ostringstream s;
    for (std::size_t i = 0; i < 16; ++i) s << std::hex << static_cast<int>(handle.value[i]);
    return s.str();
  }

  void report(const std::optional<PeerEvent>& e) {
    if (!e) return;
    switch (e->kind) {
      case PeerEvent::Kind::kSeen:
        spdlog::info("peer seen: {} state={}", e->service, state_name(e->state));
        break;
      case PeerEvent::Kind::kStateChanged:
        spdlog::info("peer state: {} state={}", e->service, state_name(e->state));
        break;
      case PeerEvent::Kind::kLost:
        spdlog::warn("peer lost: {} ({})", e->service, e->reason);
        break;
    }
  }

  void on_reader_status() {
    auto& r = reader_.get();
    const StatusMask changes = r.get_status_changes();
    if (changes.is_active(StatusMask::liveliness_changed())) {
      LivelinessChangedStatus s;
      r.get_liveliness_changed_status(s);
      if (s.not_alive_count_change > 0) {
        report(monitor_.on_writer_lost(handle_id(s.last_publication_handle), "liveliness lost"));
      }
    }
    if (changes.is_active(StatusMask::subscription_matched())) {
      SubscriptionMatchedStatus s;
      r.get_subscription_matched_status(s);
      if (s.current_count_change < 0) {
        report(monitor_.on_writer_lost(handle_id(s.last_publication_handle), "left the domain"));
      }
    }
    dozer_msgs::msg::Health h;
    SampleInfo info;
    while (reader_.take(h, &info)) {
      report(monitor_.on_sample(handle_id(info.publication_handle), h, dds::now_ns()));
    }
  }

  const Spec& spec_;
  HealthPublisher& health_;
  PeerMonitor monitor_;
  dds::Writer<dozer_msgs::msg::HealthPubSubType> writer_;
  dds::Reader<dozer_msgs::msg::HealthPubSubType> reader_;
  int64_t start_ns_;
  bool overflow_logged_ = false;
  std::string host_;
  std::vector<std::string> shell_faults_;
};

namespace detail {

int run_shell(const Spec& spec, CommonConfig& common, const std::string& config_path,
              const std::function<Holder(dds::Participant&, dds::WaitLoop&, HealthPublisher&, Supervisor&)>& setup) {
  log::init(spec.service, log::parse_level(common.log.level));
  // Only a thread that asks for it runs real-time (dozer-control's 5 ms loop raises itself): a
  // policy inherited from the launcher (e.g. a unit with CPUSchedulingPolicy=fifo) would make
  // every DDS and worker thread created from here FIFO too, so it is dropped first.
  if (const int policy = sched_getscheduler(0); policy == SCHED_FIFO || policy == SCHED_RR) {
    sched_param normal{};
    normal.sched_priority = 0;
    if (sched_setscheduler(0, SCHED_OTHER, &normal) == 0) {
      spdlog::warn("started with a real-time scheduling policy: the shell and its threads run SCHED_OTHER");
    } else {
      spdlog::warn("started with a real-time scheduling policy and could not drop it");
    }
  }

  dds::WaitLoop loop;
  std::atomic<bool> signalled{false};
  // Before any other thread exists, so SIGINT/SIGTERM reach only the waiter.
  dds::StopSignal stop_signal([&](int sig) {
    signalled = true;
    spdlog::info("signal {}: stopping", sig);
    loop.stop();
  });

  std::unique_ptr<dds::Participant> participant;
  HealthPublisher health;
  Supervisor supervisor;
  std::unique_ptr<ShellImpl> shell;
  Holder app;
  try {
    dds::ParticipantOptions opts;
    opts.domain = common.dds.domain;
    opts.profile_file = common.dds.profile_file;
    opts.profile = common.dds.profile;
    opts.name = spec.service;
    participant = std::make_unique<dds::Participant>(opts);
    shell = std::make_unique<ShellImpl>(spec, common, *participant, health);
    app = setup(*participant, loop, health, supervisor);
  } catch (const dds::ProfileError& e) {
    return report_error(spec, e.what());
  } catch (const config::Error& e) {
    return report_error(spec, e.what());
  } catch (const std::exception& e) {  // a runtime failure while starting (documented exit 1)
    return report_error(spec, e.what(), 1);
  }
  shell->attach(loop);

  uint64_t watchdog_usec = 0;
  const bool watchdog = sd_watchdog_enabled(0, &watchdog_usec) > 0;
  const auto period = std::chrono::milliseconds(static_cast<int64_t>(common.health.period_s * 1000));
  // 250 ms: a quarter of the Health liveliness lease (1 s).
  auto tick = std::chrono::milliseconds(250);
  if (watchdog) {
    tick = std::min(tick, std::chrono::milliseconds(static_cast<int64_t>(watchdog_usec / 2000)));
  }
  auto next_health = std::chrono::steady_clock::now();
  std::vector<std::string> stalled;
  std::vector<std::string> reported_stall;
  bool failed = false;
  // A failure (worker or handler): FAULT with its text in one last Health, then stop.
  const auto on_failure = [&] {
    failed = true;
    shell->override_faults({supervisor.failure()});
    shell->publish();
    loop.stop();
  };
  loop.every(tick, [&] {
    if (supervisor.failed()) {
      on_failure();
      return;
    }
    const auto now = std::chrono::steady_clock::now();
    // The watchdog is fed only while the service's threads make progress: a stalled thread
    // ends in systemd's kill and restart, not in a live process that does nothing.
    const bool progress = supervisor.progressing(now, stalled);
    if (stalled != reported_stall) {
      for (const auto& name : stalled) spdlog::error("{} makes no progress: systemd watchdog not fed", name);
      if (stalled.empty()) spdlog::info("all threads progress again");
      reported_stall = stalled;
      std::vector<std::string> faults;
      for (const auto& name : stalled) faults.push_back(name + " makes no progress (watchdog not fed)");
      shell->override_faults(std::move(faults));
      next_health = now;
    }
    if (watchdog && progress) sd_notify(0, "WATCHDOG=1");
    shell->assert_liveliness();
    if (now >= next_health) {
      shell->publish();
      next_health = now + period;
    }
  });

  spdlog::info("started (config {}, domain {}, profile {})", config_path, common.dds.domain,
               common.dds.profile);
  sd_notify(0, "READY=1");
  try {
    loop.run();
  } catch (const std::exception& e) {  // a wait-set handler threw
    supervisor.fail("wait-set handler", e.what());
    on_failure();
  } catch (...) {
    supervisor.fail("wait-set handler", "unknown exception");
    on_failure();
  }
  if (supervisor.failed() && !failed) on_failure();  // failed while stopping
  sd_notify(0, "STOPPING=1");
  loop.clear();  // the conditions belong to the app and the shell, destroyed next
  app.reset();
  shell.reset();
  participant.reset();
  if (failed) {
    spdlog::error("stopped after a failure: {}", supervisor.failure());
    return 1;
  }
  spdlog::info("stopped");
  return signalled ? 0 : 1;
}

}  // namespace detail

}  // namespace dozer::service
