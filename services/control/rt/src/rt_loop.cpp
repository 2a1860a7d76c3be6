#include "dozer/control_rt/rt_loop.hpp"

#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <stdexcept>
#include <system_error>
#include <variant>

#include "dozer/can/open.hpp"
#include "dozer/control_rt/status_msg.hpp"

namespace dozer::control_rt {

namespace {

std::int64_t clock_ns(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// A timeout: finite and > 0 (YAML's .inf would be "never stale").
auto timeout() {
  return config::Check{[](double v) { return std::isfinite(v) && v > 0.0; }, "a timeout must be finite and > 0 [s]"};
}

}  // namespace

}  // namespace dozer::control_rt

namespace dozer::control_intake {
void read(const config::Node& n, SensorTimeouts& t) {
  const auto to = control_rt::timeout();
  n.get("ari", t.ari, to);
  n.get("accs", t.accs, to);
  n.get("ssi", t.ssi, to);
  n.get("blade_joint", t.blade_joint, to);
  n.get("hst_pressure", t.hst_pressure, to);
  n.get("track_speed", t.track_speed, to);
  n.get("valve_status", t.valve_status, to);
  n.get("gga", t.gga, to);
  n.get("gst", t.gst, to);
  n.get("hdt", t.hdt, to);
  n.get("valve_counter_window", t.valve_counter_window, to);
}
}  // namespace dozer::control_intake

namespace dozer::control_rt {

void read(const config::Node& n, RtConfig& c) {
  n.get("can", c.can);
  n.get("nmea", c.nmea);
  n.get("lock_memory", c.lock_memory);
  n.get("fifo_priority", c.fifo_priority, config::Range{0, 99});
  n.get("cpu", c.cpu, config::Range{-1, 1023});
  n.get("geoid_separation", c.geoid_separation, config::Range{-200.0, 200.0});
  n.get("max_fix_distance", c.max_fix_distance, config::Range{1.0, 1e6});
  n.get("joystick_timeout", c.joystick_timeout, timeout());
  n.get("timeouts", c.timeouts);
  try {
    validate_nmea(c.nmea);
  } catch (const std::invalid_argument& e) {
    n.expect(false, "nmea", e.what());
  }
}

void validate_nmea(const std::string& d) {
  parse_nmea(d);
}

RtLoop::RtLoop(const RtConfig& rt, const control::ControlParams& params)
    : cfg_(rt), node_(rt.intake(), params) {
  can_ = can::open_transport(cfg_.can);
  nmea_ = std::make_unique<NmeaSource>(cfg_.nmea);
  op_in_ = node_.operator_sample();
}

RtLoop::~RtLoop() = default;

std::uint16_t RtLoop::nmea_port() const {
  switch (nmea_->kind()) {
    case NmeaKind::kUdp:
      return nmea_->udp_port();
    case NmeaKind::kTcp:
      return nmea_->endpoint().port;
    case NmeaKind::kSerial:
      return 0;
  }
  return 0;
}

void RtLoop::drain_can() {
  can::Frame f;
  for (int k = 0; k < 512 && can_->receive(f); ++k) node_.intake().on_can_frame(f);
}

void RtLoop::drain_nmea(std::int64_t mono_ns) {
  bool datagram = false;
  for (int k = 0; k < 64; ++k) {
    const std::size_t n = nmea_->poll(nmea_buf_, mono_ns, datagram);
    if (n == 0) break;
    ++rx_.nmea_datagrams;
    // Streams (tcp, serial): a sentence cut between reads stays in the splitter until its CR/LF.
    node_.intake().on_nmea(std::string_view(nmea_buf_.data(), n), datagram);
  }
  const NmeaLinkCounters& c = nmea_->counters();
  rx_.nmea_connects = c.connects;
  rx_.nmea_disconnects = c.disconnects;
  rx_.nmea_connect_failures = c.connect_failures;
  rx_.nmea_bytes = c.bytes;
  rx_.nmea_rejected_foreign_sender = c.rejected_foreign_sender;
}

void RtLoop::send_valve() {
  const can::Frame* f = node_.valve_frame();
  if (f == nullptr) return;
  if (can_->send(*f) == can::SendStatus::kOk) {
    ++rx_.valve_sent;
  } else {
    ++rx_.valve_send_failed;
  }
}

void RtLoop::push_snapshot(const control::ControlOutputs& o,
                           std::int64_t mono_ns,
                           std::int64_t real_ns,
                           std::int64_t jitter_ns,
                           std::int64_t compute_ns,
                           std::uint64_t overruns,
                           std::uint64_t skipped) {
  Snapshot& s = snap_;
  s.cycle = cycles_;
  s.mono_ns = mono_ns;
  s.real_ns = real_ns;
  s.jitter_ns = jitter_ns;
  s.compute_ns = compute_ns;
  s.overruns = overruns;
  s.skipped = skipped;
  to_snapshot(o, s);
  s.path_lidar_ns = path_lidar_ns_;
  s.path_taken_ns = path_taken_ns_;
  rx_.intake = node_.intake().counters();
  rx_.ages = node_.intake().ages();
  rx_.can_rejected_datagrams = can_->stats().rejected_datagrams;
  rx_.can_rejected_foreign_sender = can_->stats().rejected_foreign_sender;
  s.rx = rx_;
  if (!snapshot_q_.try_push(s)) ++rx_.snapshots_dropped;
}

void RtLoop::cycle(std::int64_t mono_ns,
                   std::int64_t jitter_ns,
                   std::int64_t compute_ns,
                   std::uint64_t overruns,
                   std::uint64_t skipped) {
  ++cycles_;
  // CAN frames carry receive stamps on CLOCK_REALTIME; the loop runs on CLOCK_MONOTONIC.
  const std::int64_t real_ns = clock_ns(CLOCK_REALTIME);
  const std::int64_t real_to_mono = clock_ns(CLOCK_MONOTONIC) - real_ns;
  node_.begin_cycle(static_cast<double>(mono_ns) * 1e-9, real_ns, real_to_mono,
                    overruns > last_overruns_);  // the previous cycle overran
  last_overruns_ = overruns;

  drain_can();
  drain_nmea(mono_ns);
  if (operator_q_.drain_latest(op_in_) > 0) {
    node_.set_operator(op_in_);
    ++rx_.operator_taken;
  }
  if (path_q_.drain_latest(path_in_) > 0) {
    node_.set_path(path_in_);
    ++rx_.paths_taken;
    if (path_in_.valid && !path_in_.rejected) {  // one the feedforward can use
      path_lidar_ns_ = path_in_.lidar_stamp_ns;
      path_taken_ns_ = real_ns;
    }
  }
  const design::DesignExchange::View design = design_.acquire();
  node_.set_design({design.grid, design.t_confirmed});
  const control::ControlOutputs& out = node_.step();
  send_valve();
  push_snapshot(out, mono_ns, real_ns, jitter_ns, compute_ns, overruns, skipped);
}

rt::LoopStats RtLoop::run(const std::atomic<bool>& stop) {
  const auto period = static_cast<std::int64_t>(node_.control().params().period * 1e9);
  rt::PeriodicTimer timer(period);
  timer.start();
  std::int64_t last_compute = 0;
  while (!stop.load(std::memory_order_relaxed)) {
    const std::int64_t deadline = timer.deadline_ns();
    const std::int64_t now = timer.wait();
    const std::int64_t jitter = now > deadline ? now - deadline : deadline - now;
    const auto& st = timer.stats();
    cycle(now, jitter, last_compute, st.overruns, st.skipped);
    timer.end_cycle();
    last_compute = rt::monotonic_ns() - now;
  }
  return timer.stats();
}

}  // namespace dozer::control_rt
