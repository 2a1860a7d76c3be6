// fault_proxy — a man in the middle on dozer's two hardware links for the fault matrix
// (issue 12, tests/faults): the UDP CAN tunnel between dozer-sim and dozer-control and the
// NMEA datagrams from dozer-sim to dozer-control. It forwards everything unchanged except, on
// schedule, the frames of one CAN id or the sentences of one NMEA type, which it
//   drop       removes;
//   freeze     replaces by a copy of the last one seen before the fault began (same bytes);
//   corrupt    flips one bit (CAN: bit 6 of data byte 1, so a safety frame fails its CRC;
//              NMEA: one character of the body, so the checksum fails);
//   replay     forwards, and sends after each one the one seen ~1 s earlier;
//   delay:Nms  holds for N ms;
//   nan        CAN: the first 16-bit signal "not available" (0xFFFF; a safety frame is
//              re-sealed so that only the decoder can reject it); NMEA: the first number field
//              (GGA altitude, GST RMS, HDT heading) "nan" with a valid checksum;
//   huge       CAN: the first 16-bit signal at the largest valid raw value 0xFAFF (re-sealed);
//              NMEA: that field 1e50 written out in digits (valid checksum).
// It prints one line per event on stdout (t: seconds on its CLOCK_MONOTONIC since start):
//   fault start <k> t=<t> <can 0x...|nmea GGA> <action>      fault end <k> t=<t>
//   auto t=<t>      the first LIFT_VALVE_CMD from dozer-control in AUTO (mode 2 or 3)
//   valve t=<t> mode=<m> enable=<0|1> spool=<u>              each change of (mode, enable)
//   status t=<t> state=<s>                                   each change of LIFT_VALVE_STATUS state
// With --after-auto, the schedule's times count from the "auto" line.
//
// Ports (all on 127.0.0.1): sim → --can-sim-side (the sim's peer port), forwarded to
// --can-control (dozer-control's bind port); control → --can-control-side (its peer port),
// forwarded to --can-sim (the sim's bind port). NMEA: --nmea-in (the sim's nmea.port) →
// --nmea-out (dozer-control's udp port), sent from --nmea-in's socket, so dozer-control takes
// them with rt.nmea udp:<nmea-out>:<nmea-in> (it refuses any other sender).
//
//   fault_proxy --can-sim 29510 --can-sim-side 29512 --can-control 29511 --can-control-side 29513
//               --nmea-in 29521 --nmea-out 29520 --after-auto
//               --at 2.0 --for 3.0 --can-id 0x0CF02A80 --action drop
//               --at 8.0 --for 3.0 --nmea GGA --action freeze
// Runs until SIGTERM/SIGINT or --duration seconds.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <array>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "dozer/can/messages.hpp"
#include "dozer/can/safety.hpp"
#include "dozer/can/udp_tunnel.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

double mono_s() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

enum class Action { kDrop, kFreeze, kCorrupt, kReplay, kDelay, kNan, kHuge };

struct Fault {
  double at = 0.0, duration = 0.0;  // [s]
  bool is_can = true;
  std::uint32_t can_id = 0;  // 29-bit
  std::string sentence;      // "GGA", "GST", "HDT"
  Action action = Action::kDrop;
  double delay = 0.0;  // [s]
  std::string text;    // as given
  bool started = false, ended = false;
  std::optional<dozer::can::Frame> frozen_frame;
  std::string frozen_line;
};

Action parse_action(const std::string& a, double& delay) {
  if (a == "drop") return Action::kDrop;
  if (a == "freeze") return Action::kFreeze;
  if (a == "corrupt") return Action::kCorrupt;
  if (a == "replay") return Action::kReplay;
  if (a == "nan") return Action::kNan;
  if (a == "huge") return Action::kHuge;
  if (a.rfind("delay:", 0) == 0 && a.size() > 8 && a.substr(a.size() - 2) == "ms") {
    delay = std::stod(a.substr(6, a.size() - 8)) * 1e-3;
    if (!(delay > 0.0 && delay < 10.0)) throw std::invalid_argument("delay out of (0, 10 s): " + a);
    return Action::kDelay;
  }
  throw std::invalid_argument("unknown action '" + a + "' (drop|freeze|corrupt|replay|delay:Nms|nan|huge)");
}

int udp_socket(std::uint16_t port) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) throw std::runtime_error("socket");
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    throw std::runtime_error("bind 127.0.0.1:" + std::to_string(port) + ": " + std::strerror(errno));
  }
  return fd;
}

void send_to(int fd, std::uint16_t port, const void* data, std::size_t n) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  (void)::sendto(fd, data, n, 0, reinterpret_cast<const sockaddr*>(&a), sizeof a);
}

bool is_safety(std::uint32_t id) {
  return id == dozer::can::spec::kOperatorJoystick.id || id == dozer::can::spec::kLiftValveCommand.id;
}

std::string nmea_type(const std::string& line) { return line.size() >= 6 ? line.substr(3, 3) : ""; }

// The sentence's checksum recomputed after an edit of its body ('$' .. '*').
std::string reseal(std::string body) {
  unsigned x = 0;
  for (std::size_t i = 1; i < body.size(); ++i) x ^= static_cast<unsigned char>(body[i]);
  char hex[4];
  std::snprintf(hex, sizeof hex, "%02X", x & 0xFFu);
  return body + "*" + hex;
}

// The first number field of a GGA (altitude, field 9), GST (RMS, field 2), HDT (heading, 1)
// replaced by `value`, checksum valid.
std::string set_number_field(const std::string& line, const std::string& value) {
  const std::size_t star = line.find('*');
  std::string body = line.substr(0, star);
  const std::string type = nmea_type(line);
  const int field = type == "GGA" ? 9 : type == "GST" ? 2 : 1;
  std::size_t start = 0;
  for (int k = 0; k < field; ++k) {
    start = body.find(',', start);
    if (start == std::string::npos) return line;
    ++start;
  }
  std::size_t end = body.find(',', start);
  if (end == std::string::npos) end = body.size();
  body.replace(start, end - start, value);
  return reseal(body);
}

struct Held {
  double release = 0.0;
  bool to_control = true;
  dozer::can::Frame frame;
};
struct HeldLine {
  double release = 0.0;
  std::string line;
};

class Proxy {
 public:
  std::uint16_t can_sim = 29510, can_sim_side = 29512, can_control = 29511, can_control_side = 29513;
  std::uint16_t nmea_in = 0, nmea_out = 29520;
  bool after_auto = false;
  bool verbose = false;  // one line per LIFT_VALVE_STATUS
  double duration = 0.0;
  std::vector<Fault> faults;

  void run() {
    sim_side_ = udp_socket(can_sim_side);
    control_side_ = udp_socket(can_control_side);
    if (nmea_in != 0) nmea_fd_ = udp_socket(nmea_in);
    t0_ = mono_s();
    std::printf("proxy ready t=%.6f\n", 0.0);
    std::fflush(stdout);
    while (g_stop == 0) {
      const double t = now();
      if (duration > 0.0 && t > duration) break;
      schedule(t);
      std::array<pollfd, 3> p{{{sim_side_, POLLIN, 0}, {control_side_, POLLIN, 0}, {nmea_fd_, POLLIN, 0}}};
      ::poll(p.data(), nmea_fd_ >= 0 ? 3 : 2, 1);
      if ((p[0].revents & POLLIN) != 0) pump_can(sim_side_, true);
      if ((p[1].revents & POLLIN) != 0) pump_can(control_side_, false);
      if (nmea_fd_ >= 0 && (p[2].revents & POLLIN) != 0) pump_nmea();
      release(now());
    }
  }

 private:
  double now() const { return mono_s() - t0_; }
  double base() const { return after_auto ? auto_t_.value_or(1e300) : 0.0; }

  void schedule(double t) {
    for (std::size_t k = 0; k < faults.size(); ++k) {
      Fault& f = faults[k];
      if (!f.started && t >= base() + f.at) {
        f.started = true;
        std::printf("fault start %zu t=%.6f %s\n", k, t, f.text.c_str());
        std::fflush(stdout);
      }
      if (f.started && !f.ended && t >= base() + f.at + f.duration) {
        f.ended = true;
        std::printf("fault end %zu t=%.6f\n", k, t);
        std::fflush(stdout);
      }
    }
  }

  Fault* active_can(std::uint32_t id) {
    for (Fault& f : faults) {
      if (f.is_can && f.can_id == id && f.started && !f.ended) return &f;
    }
    return nullptr;
  }
  Fault* pending_can(std::uint32_t id) {
    for (Fault& f : faults) {
      if (f.is_can && f.can_id == id && !f.started) return &f;
    }
    return nullptr;
  }

  void watch_control_frame(const dozer::can::Frame& f, double t) {
    if (f.id == dozer::can::spec::kLiftValveCommand.id) {
      dozer::can::LiftValveCommand c;
      if (dozer::can::decode(f, c) != dozer::can::DecodeStatus::kOk) return;
      const int mode = static_cast<int>(c.mode);
      if (!auto_t_ && (mode == 2 || mode == 3)) {
        auto_t_ = t;
        std::printf("auto t=%.6f\n", t);
      }
      if (mode != last_mode_ || c.enable != last_enable_) {
        std::printf("valve t=%.6f mode=%d enable=%d spool=%.4f\n", t, mode, c.enable ? 1 : 0, c.spool);
        last_mode_ = mode;
        last_enable_ = c.enable;
      }
      std::fflush(stdout);
    }
  }
  void watch_sim_frame(const dozer::can::Frame& f, double t) {
    if (f.id == dozer::can::spec::kLiftValveStatus.id) {
      dozer::can::LiftValveStatus s;
      const dozer::can::DecodeStatus ds = dozer::can::decode(f, s);
      if (verbose) {
        std::printf("status-frame t=%.6f decode=%s state=%d counter=%d rejected=%d\n", t, dozer::can::to_string(ds),
                    static_cast<int>(s.state), s.last_command_counter, s.rejected_commands);
      }
      if (ds != dozer::can::DecodeStatus::kOk) return;
      const int st = static_cast<int>(s.state);
      if (st != last_status_) {
        std::printf("status t=%.6f state=%d\n", t, st);
        std::fflush(stdout);
        last_status_ = st;
      }
    }
  }

  // One frame of a direction through the faults; appends what goes on to `out`.
  void filter(const dozer::can::Frame& in, double t, bool to_control, std::vector<dozer::can::Frame>& out) {
    auto& hist = history_[in.id];
    hist.push_back({t, in});
    while (hist.size() > 2 && hist.front().first < t - 1.5) hist.pop_front();
    Fault* f = active_can(in.id);
    if (f == nullptr) {
      if (Fault* p = pending_can(in.id)) p->frozen_frame = in;
      out.push_back(in);
      return;
    }
    dozer::can::Frame x = in;
    switch (f->action) {
      case Action::kDrop:
        return;
      case Action::kFreeze:
        if (f->frozen_frame) x = *f->frozen_frame;
        out.push_back(x);
        return;
      case Action::kCorrupt:
        x.data[1] ^= 0x40u;
        out.push_back(x);
        return;
      case Action::kReplay: {
        out.push_back(x);
        for (const auto& [th, old] : hist) {
          if (th >= t - 1.0) {
            out.push_back(old);
            break;
          }
        }
        return;
      }
      case Action::kDelay:
        held_.push_back({t + f->delay, to_control, x});
        return;
      case Action::kNan:
      case Action::kHuge: {
        const std::uint16_t raw = f->action == Action::kNan ? 0xFFFFu : 0xFAFFu;
        x.data[0] = static_cast<std::uint8_t>(raw & 0xFFu);
        x.data[1] = static_cast<std::uint8_t>(raw >> 8);
        if (is_safety(x.id)) dozer::can::seal_safety_frame(x, dozer::can::rolling_counter_of(x));
        out.push_back(x);
        return;
      }
    }
  }

  void send_frames(bool to_control, const std::vector<dozer::can::Frame>& frames) {
    // Out of the socket the receiver takes as its peer (the tunnel may refuse other ports).
    const int fd = to_control ? control_side_ : sim_side_;
    const std::uint16_t port = to_control ? can_control : can_sim;
    for (std::size_t i = 0; i < frames.size(); i += dozer::can::tunnel::kMaxFramesPerDatagram) {
      const std::size_t n = std::min(frames.size() - i, dozer::can::tunnel::kMaxFramesPerDatagram);
      const std::size_t bytes = dozer::can::tunnel::encode_datagram(
          std::span<const dozer::can::Frame>(frames.data() + i, n), seq_[to_control ? 0 : 1]++, buf_);
      if (bytes > 0) send_to(fd, port, buf_.data(), bytes);
    }
  }

  void pump_can(int fd, bool from_sim) {
    for (int k = 0; k < 256; ++k) {
      const ssize_t n = ::recv(fd, buf_.data(), buf_.size(), MSG_DONTWAIT);
      if (n <= 0) return;
      dozer::can::tunnel::DecodedDatagram d;
      if (dozer::can::tunnel::decode_datagram(std::span<const std::uint8_t>(buf_.data(), static_cast<std::size_t>(n)),
                                              rx_, d) != dozer::can::tunnel::DatagramError::kOk) {
        continue;
      }
      const double t = now();
      out_.clear();
      for (std::size_t i = 0; i < d.count; ++i) {
        if (from_sim) {
          watch_sim_frame(rx_[i], t);
        } else {
          watch_control_frame(rx_[i], t);
        }
        filter(rx_[i], t, from_sim, out_);
      }
      if (!out_.empty()) send_frames(from_sim, out_);
    }
  }

  void pump_nmea() {
    for (int k = 0; k < 64; ++k) {
      const ssize_t n = ::recv(nmea_fd_, buf_.data(), buf_.size(), MSG_DONTWAIT);
      if (n <= 0) return;
      const double t = now();
      const std::string text(reinterpret_cast<const char*>(buf_.data()), static_cast<std::size_t>(n));
      std::string out;
      std::size_t pos = 0;
      while (pos < text.size()) {
        std::size_t end = text.find('\n', pos);
        if (end == std::string::npos) end = text.size() - 1;
        std::string line = text.substr(pos, end + 1 - pos);
        pos = end + 1;
        while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.pop_back();
        if (line.empty()) continue;
        filter_line(line, t, out);
      }
      if (!out.empty()) send_to(nmea_fd_, nmea_out, out.data(), out.size());
    }
  }

  void filter_line(const std::string& line, double t, std::string& out) {
    const std::string type = nmea_type(line);
    auto& hist = line_history_[type];
    hist.push_back({t, line});
    while (hist.size() > 2 && hist.front().first < t - 1.5) hist.pop_front();
    Fault* f = nullptr;
    for (Fault& x : faults) {
      if (!x.is_can && x.sentence == type) {
        if (x.started && !x.ended) {
          f = &x;
          break;
        }
        if (!x.started) x.frozen_line = line;
      }
    }
    if (f == nullptr) {
      out += line + "\r\n";
      return;
    }
    switch (f->action) {
      case Action::kDrop:
        return;
      case Action::kFreeze:
        out += (f->frozen_line.empty() ? line : f->frozen_line) + "\r\n";
        return;
      case Action::kCorrupt: {
        std::string x = line;
        if (x.size() > 8) x[7] = x[7] == '1' ? '2' : '1';
        out += x + "\r\n";
        return;
      }
      case Action::kReplay:
        out += line + "\r\n";
        for (const auto& [th, old] : hist) {
          if (th >= t - 1.0) {
            out += old + "\r\n";
            break;
          }
        }
        return;
      case Action::kDelay:
        held_lines_.push_back({t + f->delay, line});
        return;
      case Action::kNan:
        out += set_number_field(line, "nan") + "\r\n";
        return;
      case Action::kHuge:
        out += set_number_field(line, "100000000000000000000000000000000000000000000000000.0") + "\r\n";
        return;
    }
  }

  void release(double t) {
    std::vector<dozer::can::Frame> to_control, to_sim;
    while (!held_.empty() && held_.front().release <= t) {
      (held_.front().to_control ? to_control : to_sim).push_back(held_.front().frame);
      held_.pop_front();
    }
    if (!to_control.empty()) send_frames(true, to_control);
    if (!to_sim.empty()) send_frames(false, to_sim);
    std::string out;
    while (!held_lines_.empty() && held_lines_.front().release <= t) {
      out += held_lines_.front().line + "\r\n";
      held_lines_.pop_front();
    }
    if (!out.empty()) send_to(nmea_fd_, nmea_out, out.data(), out.size());
  }

  int sim_side_ = -1, control_side_ = -1, nmea_fd_ = -1;
  double t0_ = 0.0;
  std::optional<double> auto_t_;
  int last_mode_ = -1, last_status_ = -1;
  bool last_enable_ = false;
  std::array<std::uint8_t, 65536> buf_{};
  std::array<dozer::can::Frame, dozer::can::tunnel::kMaxFramesPerDatagram> rx_{};
  std::vector<dozer::can::Frame> out_;
  std::array<std::uint32_t, 2> seq_{};
  std::map<std::uint32_t, std::deque<std::pair<double, dozer::can::Frame>>> history_;
  std::map<std::string, std::deque<std::pair<double, std::string>>> line_history_;
  std::deque<Held> held_;
  std::deque<HeldLine> held_lines_;
};

std::uint16_t port_arg(const char* s) {
  const long v = std::strtol(s, nullptr, 10);
  if (v <= 0 || v > 65535) throw std::invalid_argument(std::string("bad port ") + s);
  return static_cast<std::uint16_t>(v);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    Proxy p;
    Fault cur;
    bool have_target = false;
    auto flush = [&] {
      if (!have_target) return;
      p.faults.push_back(cur);
      cur = Fault{};
      have_target = false;
    };
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto next = [&]() -> const char* {
        if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
        return argv[++i];
      };
      if (a == "--can-sim") p.can_sim = port_arg(next());
      else if (a == "--can-sim-side") p.can_sim_side = port_arg(next());
      else if (a == "--can-control") p.can_control = port_arg(next());
      else if (a == "--can-control-side") p.can_control_side = port_arg(next());
      else if (a == "--nmea-in") p.nmea_in = port_arg(next());
      else if (a == "--nmea-out") p.nmea_out = port_arg(next());
      else if (a == "--after-auto") p.after_auto = true;
      else if (a == "--verbose-status") p.verbose = true;
      else if (a == "--duration") p.duration = std::stod(next());
      else if (a == "--at") {
        flush();
        cur.at = std::stod(next());
      } else if (a == "--for") {
        cur.duration = std::stod(next());
      } else if (a == "--can-id") {
        cur.is_can = true;
        cur.can_id = static_cast<std::uint32_t>(std::stoul(next(), nullptr, 0)) & 0x1FFFFFFFu;
        have_target = true;
      } else if (a == "--nmea") {
        cur.is_can = false;
        cur.sentence = next();
        if (cur.sentence != "GGA" && cur.sentence != "GST" && cur.sentence != "HDT") {
          throw std::invalid_argument("--nmea " + cur.sentence + ": GGA, GST or HDT");
        }
        have_target = true;
      } else if (a == "--action") {
        const std::string act = next();
        cur.action = parse_action(act, cur.delay);
        char id[16];
        std::snprintf(id, sizeof id, "0x%08X", cur.can_id);
        cur.text = (cur.is_can ? std::string("can ") + id : "nmea " + cur.sentence) + " " + act;
      } else {
        throw std::invalid_argument("unknown argument " + a);
      }
    }
    flush();
    std::signal(SIGTERM, on_signal);
    std::signal(SIGINT, on_signal);
    p.run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fault_proxy: %s\n", e.what());
    return 2;
  }
  return 0;
}
