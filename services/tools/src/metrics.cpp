#include "dozer/spy/metrics.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "dozer/dds/endpoint.hpp"
#include "dozer/dds/participant.hpp"
#include "dozer_msgs/msg/HealthPubSubTypes.h"

namespace dozer::spy {

namespace {

using Clock = HealthTable::Clock;

// One metric family: its TYPE, HELP and sample lines (a family's samples stay together).
struct Family {
  const char* type = "gauge";
  std::string help;
  std::vector<std::string> lines;
};

std::string number(double v) {
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "+Inf" : "-Inf";
  std::ostringstream o;
  o.precision(17);
  o << v;
  return o.str();
}

}  // namespace

std::string metric_name(const std::string& name) {
  std::string out;
  out.reserve(name.size() + 1);
  for (const char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
    out.push_back(ok ? c : '_');
  }
  if (out.empty() || (out[0] >= '0' && out[0] <= '9')) out.insert(out.begin(), '_');
  return out;
}

std::string label_value(const std::string& value) {
  std::string out;
  out.reserve(value.size());
  for (const char c : value) {
    if (c == '\\') {
      out += "\\\\";
    } else if (c == '"') {
      out += "\\\"";
    } else if (c == '\n') {
      out += "\\n";
    } else {
      out.push_back(c);
    }
  }
  return out;
}

void HealthTable::update(const dozer_msgs::msg::Health& h, Clock::time_point received) {
  ++samples_;
  const auto key = std::make_pair(h.service().to_string(), h.host().to_string());
  auto it = entries_.find(key);
  if (it == entries_.end()) {
    if (entries_.size() >= kMaxServices) {
      ++dropped_;
      return;
    }
    it = entries_.emplace(key, Entry{}).first;
  }
  it->second.health = h;
  it->second.received = received;
}

std::string HealthTable::prometheus(Clock::time_point now) {
  for (auto it = entries_.begin(); it != entries_.end();) {
    it = now - it->second.received > forget_after_ ? entries_.erase(it) : std::next(it);
  }
  std::map<std::string, Family> families;
  const auto add = [&](const std::string& name, const char* type, const std::string& help,
                       const std::string& labels, double v) {
    Family& f = families[name];
    f.type = type;
    if (f.help.empty()) f.help = help;
    f.lines.push_back(name + labels + " " + number(v));
  };
  for (const auto& [key, e] : entries_) {
    const auto& h = e.health;
    const std::string labels =
        "{service=\"" + label_value(key.first) + "\",host=\"" + label_value(key.second) + "\"}";
    const double age = std::chrono::duration<double>(now - e.received).count();
    add("dozer_up", "gauge", "1 while the service's Health arrives", labels, now - e.received <= stale_after_ ? 1 : 0);
    add("dozer_state", "gauge", "Health state: 0 starting, 1 ok, 2 degraded, 3 fault, 4 stopping", labels, h.state());
    add("dozer_uptime_seconds", "gauge", "uptime the service reports [s]", labels, h.uptime_s());
    add("dozer_faults", "gauge", "active faults [count]", labels, static_cast<double>(h.faults().size()));
    add("dozer_health_age_seconds", "gauge", "time since the spy received the last Health [s]", labels, age);
    std::set<std::string> seen;  // a repeated name in one sample: the first wins
    for (const auto& c : h.counters()) {
      const std::string name = c.name().to_string();
      const std::string n = "dozer_" + metric_name(name) + "_total";
      if (!seen.insert(n).second) continue;
      add(n, "counter", "Health counter " + name, labels, static_cast<double>(c.value()));
    }
    for (const auto& g : h.gauges()) {
      const std::string name = g.name().to_string();
      const std::string n = "dozer_" + metric_name(name);
      if (!seen.insert(n).second) continue;
      add(n, "gauge", "Health gauge " + name, labels, g.value());
    }
  }
  add("dozer_spy_health_samples_total", "counter", "Health samples the spy received", "",
      static_cast<double>(samples_));
  add("dozer_spy_services_dropped_total", "counter", "Health samples of services beyond the table's bound", "",
      static_cast<double>(dropped_));
  std::string out;
  for (const auto& [name, f] : families) {
    // A name used as a counter by one service and a gauge by another keeps the first type.
    out += "# HELP " + name + " " + f.help + "\n# TYPE " + name + " " + f.type + "\n";
    for (const auto& l : f.lines) out += l + "\n";
  }
  return out;
}

// ---- HTTP ----

MetricsHttp::MetricsHttp(const std::string& host, int port) {
  const std::string where = host + ":" + std::to_string(port);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  if (port < 0 || port > 65535 || inet_pton(AF_INET, host.c_str(), &a.sin_addr) != 1) {
    throw std::runtime_error("metrics: --listen " + where + " is not an IPv4 address and port");
  }
  fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd_ < 0) throw std::runtime_error("metrics: socket: " + std::string(std::strerror(errno)));
  const int one = 1;
  ::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0 || ::listen(fd_, 16) != 0) {
    const std::string why = std::strerror(errno);
    ::close(fd_);
    throw std::runtime_error("metrics: cannot listen on " + where + ": " + why);
  }
  socklen_t len = sizeof a;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
  port_ = ntohs(a.sin_port);
}

MetricsHttp::~MetricsHttp() {
  if (fd_ >= 0) ::close(fd_);
}

int MetricsHttp::accept_within(std::chrono::milliseconds timeout) {
  pollfd p{fd_, POLLIN, 0};
  if (::poll(&p, 1, static_cast<int>(timeout.count())) <= 0) return -1;
  return ::accept4(fd_, nullptr, nullptr, SOCK_CLOEXEC);
}

std::string MetricsHttp::read_request_path(int fd) {
  // The request line and headers, up to the blank line, within 1 s and 8 KiB.
  std::string req;
  const auto deadline = Clock::now() + std::chrono::seconds(1);
  char buf[1024];
  while (req.find("\r\n\r\n") == std::string::npos && req.find("\n\n") == std::string::npos &&
         req.size() < 8192) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0) break;
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) break;
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) break;
    req.append(buf, static_cast<std::size_t>(n));
  }
  const auto eol = req.find_first_of("\r\n");
  const std::string line = req.substr(0, eol);
  if (line.rfind("GET ", 0) != 0) return line.empty() ? "?" : "";
  const auto sp = line.find(' ', 4);
  std::string path = line.substr(4, sp == std::string::npos ? std::string::npos : sp - 4);
  const auto q = path.find('?');
  if (q != std::string::npos) path.resize(q);
  return path;
}

void MetricsHttp::respond(int fd, const std::string& path, const std::string& metrics) {
  ++requests_;
  std::string status = "200 OK", type = "text/plain; version=0.0.4; charset=utf-8", body;
  if (path == "/metrics") {
    body = metrics;
  } else if (path == "/") {
    type = "text/plain; charset=utf-8";
    body = "dozer-spy metrics: GET /metrics\n";
  } else if (path.empty()) {
    status = "405 Method Not Allowed";
    body = "only GET\n";
  } else if (path == "?") {
    status = "400 Bad Request";
    body = "no request line\n";
  } else {
    status = "404 Not Found";
    body = "not found; GET /metrics\n";
  }
  const std::string head = "HTTP/1.1 " + status + "\r\nContent-Type: " + type +
                           "\r\nContent-Length: " + std::to_string(body.size()) +
                           "\r\nConnection: close\r\n\r\n";
  const std::string all = head + body;
  std::size_t sent = 0;
  const auto deadline = Clock::now() + std::chrono::seconds(2);
  while (sent < all.size() && Clock::now() < deadline) {
    const ssize_t n = ::send(fd, all.data() + sent, all.size() - sent, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n > 0) {
      sent += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) break;
    pollfd p{fd, POLLOUT, 0};
    ::poll(&p, 1, 100);
  }
  ::shutdown(fd, SHUT_WR);
  ::close(fd);
}

// ---- the command ----

int run_metrics(const SessionOptions& session, const MetricsOptions& options, std::ostream& out,
                std::ostream& err) {
  std::unique_ptr<MetricsHttp> http;
  try {
    http = std::make_unique<MetricsHttp>(options.listen_host, options.listen_port);
  } catch (const std::exception& e) {
    err << "dozer-spy: " << e.what() << "\n";
    return 2;
  }
  // SIGINT/SIGTERM end the process (default action), as for echo and rate.
  dds::ParticipantOptions po;
  po.domain = session.domain;
  po.profile_file = session.profile_file;
  po.profile = session.profile;
  po.name = session.name;
  dds::Participant participant(po);
  dds::Reader<dozer_msgs::msg::HealthPubSubType> reader(participant, "rt/dozer/health", "health");
  out << "dozer-spy metrics: http://" << options.listen_host << ":" << http->port() << "/metrics\n"
      << std::flush;
  HealthTable table(options.stale_after);
  dozer_msgs::msg::Health h;
  const auto start = Clock::now();
  while (options.duration.count() == 0 || Clock::now() - start < options.duration) {
    while (reader.take(h)) table.update(h, Clock::now());
    http->serve_once(std::chrono::milliseconds(100), [&] {
      while (reader.take(h)) table.update(h, Clock::now());
      return table.prometheus(Clock::now());
    });
  }
  return 0;
}

}  // namespace dozer::spy
