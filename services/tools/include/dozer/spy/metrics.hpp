#pragma once
// dozer-spy metrics: every service's Health (rt/dozer/health) as Prometheus text exposition
// format 0.0.4 over HTTP (GET /metrics), for the monitoring a site already runs (Prometheus,
// Grafana Agent, VictoriaMetrics...). Not real-time; one thread; see docs/spy.md "metrics".
//
// What is exported, each sample labelled {service="dozer-control",host="rtbox"}:
//   dozer_up                  gauge   1 while the service's Health arrives (last one < stale_after)
//   dozer_state               gauge   Health_Constants (0 starting, 1 ok, 2 degraded, 3 fault, 4 stopping)
//   dozer_uptime_seconds      gauge   [s] as the service reports it
//   dozer_faults              gauge   active faults [count]
//   dozer_health_age_seconds  gauge   [s] since the spy received the service's last Health
//   dozer_<counter>_total     counter each Health counter (name sanitized to [a-zA-Z0-9_])
//   dozer_<gauge>             gauge   each Health gauge (the unit stays in the name, e.g. _s, _us)
// and the spy's own dozer_spy_health_samples_total, dozer_spy_services_dropped_total.
// A service silent for `forget_after` is no longer exported. At most kMaxServices are kept.

#include <chrono>
#include <cstdint>
#include <map>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "dozer/spy/session.hpp"
#include "dozer_msgs/msg/Health.h"

namespace dozer::spy {

// The newest Health of each (service, host) and its Prometheus text. Pure: time comes in.
class HealthTable {
 public:
  static constexpr std::size_t kMaxServices = 64;
  using Clock = std::chrono::steady_clock;

  explicit HealthTable(std::chrono::milliseconds stale_after = std::chrono::milliseconds(2000),
                       std::chrono::milliseconds forget_after = std::chrono::minutes(5))
      : stale_after_(stale_after), forget_after_(forget_after) {}

  void update(const dozer_msgs::msg::Health& h, Clock::time_point received);
  // The exposition text at `now` (drops services silent for forget_after first).
  std::string prometheus(Clock::time_point now);

  std::size_t services() const { return entries_.size(); }

 private:
  struct Entry {
    dozer_msgs::msg::Health health;
    Clock::time_point received;
  };
  std::chrono::milliseconds stale_after_, forget_after_;
  std::map<std::pair<std::string, std::string>, Entry> entries_;  // (service, host)
  std::uint64_t samples_ = 0, dropped_ = 0;
};

// A metric name from a Health counter or gauge name: characters outside [a-zA-Z0-9_] become
// '_', and a leading digit gets a '_' before it.
std::string metric_name(const std::string& name);
// A label value escaped for the text format (backslash, double quote, newline).
std::string label_value(const std::string& value);

struct MetricsOptions {
  std::string listen_host = "127.0.0.1";  // an IPv4 address of this computer
  int listen_port = 9464;
  std::chrono::milliseconds stale_after{2000};
  // Stop after this long (0: until SIGINT/SIGTERM), for scripts and tests.
  std::chrono::milliseconds duration{0};
};

// A minimal HTTP/1.0-style server on one listening TCP socket: one request per connection,
// GET /metrics → 200 text/plain; version=0.0.4, GET / → a one-line pointer, others 404, anything
// not a GET 405. Requests are read with a deadline (a slow client cannot hold the thread long)
// and at most 8 KiB of them are read.
class MetricsHttp {
 public:
  // Binds and listens; throws std::runtime_error naming host:port and the reason.
  MetricsHttp(const std::string& host, int port);
  ~MetricsHttp();
  MetricsHttp(const MetricsHttp&) = delete;
  MetricsHttp& operator=(const MetricsHttp&) = delete;

  int port() const { return port_; }  // the bound port (useful with port 0)
  // Waits up to `timeout` for a connection and answers it with `body()` for /metrics.
  // Returns true when a request was served.
  template <class Body>
  bool serve_once(std::chrono::milliseconds timeout, Body&& body) {
    const int fd = accept_within(timeout);
    if (fd < 0) return false;
    answer(fd, body);
    return true;
  }
  std::uint64_t requests() const { return requests_; }

 private:
  int accept_within(std::chrono::milliseconds timeout);
  template <class Body>
  void answer(int fd, Body& body) {
    const std::string path = read_request_path(fd);
    respond(fd, path, path == "/metrics" ? body() : std::string());
  }
  std::string read_request_path(int fd);  // "" when not a GET; "?" when unreadable
  void respond(int fd, const std::string& path, const std::string& metrics);

  int fd_ = -1;
  int port_ = 0;
  std::uint64_t requests_ = 0;
};

// dozer-spy metrics: a Health reader on `participant` options' domain and the HTTP server, until
// stopped (signal) or options.duration. Returns the exit code (0; 2 when the address cannot be
// bound, with the reason on `err`).
int run_metrics(const SessionOptions& session, const MetricsOptions& options, std::ostream& out,
                std::ostream& err);

}  // namespace dozer::spy
