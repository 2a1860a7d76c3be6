// dozer-control: the 5 ms blade control loop (DESIGN §7). The service shell (config, DDS
// participant, Health, systemd notify) around three threads:
//   - the RT loop (control_rt::RtLoop::run): CAN + NMEA in, ControlStep, valve frames out;
//     mlockall + SCHED_FIFO when permitted (a warning when not);
//   - the shell's wait-set thread: OperatorCommand, NominalPath (checked against the map
//     mirror) and MapTile (decoded into the mirror) handed to the loop through SpscQueues;
//   - the publisher thread: VehicleState 100 Hz, ControlStatus 50 Hz and the Health counters
//     from the loop's Snapshot queue.
#include <pthread.h>
#include <sched.h>

#include <atomic>
#include <cmath>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>

#include "dozer/control/machine_model.hpp"
#include "dozer/control/params.hpp"
#include "dozer/control_rt/rt_loop.hpp"
#include "dozer/dds/endpoint.hpp"
#include "dozer/dds/profile.hpp"
#include "dozer/dds/time.hpp"
#include "dozer/rt/realtime.hpp"
#include "dozer/rt/stats.hpp"
#include "dozer/service/machine.hpp"
#include "dozer/service/shell.hpp"
#include "dozer_msgs/msg/ControlStatusPubSubTypes.h"
#include "dozer_msgs/msg/MapTilePubSubTypes.h"
#include "dozer_msgs/msg/NominalPathPubSubTypes.h"
#include "dozer_msgs/msg/OperatorCommandPubSubTypes.h"
#include "dozer_msgs/msg/VehicleStatePubSubTypes.h"

namespace {

using dozer::control_rt::Snapshot;
namespace msg = dozer_msgs::msg;

struct ControlConfig : dozer::service::CommonConfig {
  std::string machine = "config/machine/dh13k.yaml";  // machine description (control::apply)
  dozer::machine::Override machine_override;          // the controller's model ≠ the machine
  dozer::control::ControlParams control;        // `control:` section (docs/control.md)
  dozer::control_rt::RtConfig rt;               // `rt:` transports and scheduling
  dozer::control_rt::MapCheckParams map_check;  // `map_check:` nominal path vs map mirror
};

void read(const dozer::config::Node& n, ControlConfig& c) {
  dozer::service::read_common(n, c);
  n.get("machine", c.machine, dozer::config::non_empty());
  n.get("machine_override", c.machine_override);
  n.get("control", c.control);
  n.get("rt", c.rt);
  n.get("map_check", c.map_check);
}

const char* mode_name(std::uint8_t m) {
  static const char* kNames[] = {"OFF", "STANDBY", "AUTO_LOADING", "AUTO_CARRYING", "FAULT"};
  return m < 5 ? kNames[m] : "?";
}

class ControlApp {
 public:
  explicit ControlApp(dozer::service::Context<ControlConfig>& ctx)
      : cfg_(ctx.config),
        health_(ctx.health),
        loop_(cfg_.rt, cfg_.control),
        mirror_(cfg_.map_check),
        vehicle_(ctx.participant, "rt/dozer/state/vehicle", "vehicle_state"),
        status_(ctx.participant, "rt/dozer/control/status", "control_status"),
        op_reader_(ctx.participant, "rt/dozer/operator/command", "operator_command"),
        path_reader_(ctx.participant, "rt/dozer/reference/nominal_path", "nominal_path"),
        tile_reader_(ctx.participant, "rt/dozer/map/tiles", "map_tiles") {
    using eprosima::fastdds::dds::StatusMask;
    ctx.loop.add(op_reader_.condition(StatusMask::data_available()), [this] { on_operator(); });
    ctx.loop.add(path_reader_.condition(StatusMask::data_available()), [this] { on_path(); });
    ctx.loop.add(tile_reader_.condition(StatusMask::data_available()), [this] { on_tile(); });
    ctx.loop.add(health_guard_, [this] { on_health(); });
    if (loop_.nmea().kind() == dozer::control_rt::NmeaKind::kUdp) {
      spdlog::info("can {} , nmea {} (127.0.0.1:{}), period {} ms", cfg_.rt.can, cfg_.rt.nmea,
                   loop_.nmea_port(), cfg_.control.period * 1e3);
    } else {
      spdlog::info("can {} , nmea {} ({}), period {} ms", cfg_.rt.can, cfg_.rt.nmea,
                   loop_.nmea().connected() ? "connected" : "connecting, reconnects with backoff",
                   cfg_.control.period * 1e3);
    }
    publisher_ = std::thread([this] { publish_loop(); });
    try {
      rt_thread_ = std::thread([this] { rt_main(); });
    } catch (...) {  // a joinable publisher_ must not be destroyed by the unwinding
      stop_ = true;
      publisher_.join();
      throw;
    }
  }

  ~ControlApp() {
    stop_ = true;
    if (rt_thread_.joinable()) rt_thread_.join();
    if (publisher_.joinable()) publisher_.join();
    const auto& j = stats_.jitter;
    const auto& c = stats_.compute;
    spdlog::info(
        "loop timing: cycles {} overruns {} skipped {} jitter p50 {} us p99 {} us max {} us, "
        "compute p50 {} us p99 {} us max {} us",
        stats_.cycles, stats_.overruns, stats_.skipped, j.quantile_ns(0.5) / 1000,
        j.quantile_ns(0.99) / 1000, j.max_ns() / 1000, c.quantile_ns(0.5) / 1000,
        c.quantile_ns(0.99) / 1000, c.max_ns() / 1000);
  }

 private:
  void rt_main() {
    if (cfg_.rt.lock_memory) {
      const auto r = dozer::rt::lock_memory();
      if (r.ok) {
        spdlog::info("rt: {}", r.message);
      } else {
        spdlog::warn("rt: memory NOT locked: {}", r.message);
      }
    }
    if (cfg_.rt.cpu >= 0) {
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(static_cast<unsigned>(cfg_.rt.cpu), &set);
      if (pthread_setaffinity_np(pthread_self(), sizeof set, &set) != 0) {
        spdlog::warn("rt: could not pin the loop to CPU {}", cfg_.rt.cpu);
      }
    }
    if (cfg_.rt.fifo_priority > 0) {
      const auto r = dozer::rt::set_fifo_priority(cfg_.rt.fifo_priority);
      if (r.ok) {
        spdlog::info("rt: {}", r.message);
      } else {
        spdlog::warn("rt: NOT real-time scheduled (loop runs SCHED_OTHER): {}", r.message);
      }
    } else {
      spdlog::warn("rt: fifo_priority 0: loop runs SCHED_OTHER");
    }
    dozer::rt::prefault_stack();
    spdlog::info("rt loop running");
    stats_ = loop_.run(stop_);  // nothing below allocates, locks or logs until stop_
  }

  void publish_loop() {
    Snapshot s;
    msg::VehicleState vs;
    msg::ControlStatus cs;
    vs.header().frame_id("I");
    cs.header().frame_id("I");
    std::uint64_t seq = 0;
    std::int64_t win_jitter = 0, win_compute = 0;
    std::uint8_t last_mode = 255;
    std::uint64_t nmea_connects = 0, nmea_disconnects = 0;
    auto next_health = std::chrono::steady_clock::now();
    while (!stop_) {
      while (loop_.snapshot_queue().try_pop(s)) {
        jitter_.record(s.jitter_ns);
        compute_.record(s.compute_ns);
        win_jitter = std::max(win_jitter, s.jitter_ns);
        win_compute = std::max(win_compute, s.compute_ns);
        if (s.mode != last_mode) {
          spdlog::info("mode {} (faults 0x{:x}, localization {})", mode_name(s.mode),
                       s.fault_flags, static_cast<int>(s.localization));
          last_mode = s.mode;
        }
        if (s.rx.nmea_connects != nmea_connects || s.rx.nmea_disconnects != nmea_disconnects) {
          if (s.rx.nmea_disconnects != nmea_disconnects) spdlog::warn("nmea {}: connection lost", cfg_.rt.nmea);
          if (s.rx.nmea_connects != nmea_connects) spdlog::info("nmea {}: connected", cfg_.rt.nmea);
          nmea_connects = s.rx.nmea_connects;
          nmea_disconnects = s.rx.nmea_disconnects;
        }
        if (s.cycle % 2 == 0) {
          fill(s, ++seq, vs);
          vehicle_.write(vs);
        }
        if (s.cycle % 4 == 0) {
          fill(s, win_jitter, win_compute, cs);
          status_.write(cs);
          win_jitter = win_compute = 0;
        }
        have_ = true;
        last_ = s;
      }
      const auto now = std::chrono::steady_clock::now();
      if (have_ && now >= next_health) {
        {
          std::lock_guard lock(mutex_);
          health_snap_ = last_;
          health_jitter_p99_ = static_cast<double>(jitter_.quantile_ns(0.99)) * 1e-3;
          health_jitter_max_ = static_cast<double>(jitter_.max_ns()) * 1e-3;
          health_compute_p99_ = static_cast<double>(compute_.quantile_ns(0.99)) * 1e-3;
          health_compute_max_ = static_cast<double>(compute_.max_ns()) * 1e-3;
        }
        health_guard_.set_trigger_value(true);
        next_health = now + std::chrono::milliseconds(500);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }

  static void fill(const Snapshot& s, std::uint64_t seq, msg::VehicleState& v) {
    v.header().stamp(dozer::dds::to_msg(s.real_ns));
    v.seq(seq);
    auto& p = v.pose_IV();
    p.position().x(s.p_IV[0]);
    p.position().y(s.p_IV[1]);
    p.position().z(s.p_IV[2]);
    p.orientation().w(s.q_IV[0]);
    p.orientation().x(s.q_IV[1]);
    p.orientation().y(s.q_IV[2]);
    p.orientation().z(s.q_IV[3]);
    v.v_IV_I().x(s.v_IV[0]);
    v.v_IV_I().y(s.v_IV[1]);
    v.v_IV_I().z(s.v_IV[2]);
    v.w_IV_V().x(s.w_IV_V[0]);
    v.w_IV_V().y(s.w_IV_V[1]);
    v.w_IV_V().z(s.w_IV_V[2]);
    v.a_IV_V().x(s.a_IV_V[0]);
    v.a_IV_V().y(s.a_IV_V[1]);
    v.a_IV_V().z(s.a_IV_V[2]);
    for (std::size_t i = 0; i < 36; ++i) v.pose_covariance()[i] = s.pose_cov[i];
    auto& e = v.pose_IE();
    e.position().x(s.p_IE[0]);
    e.position().y(s.p_IE[1]);
    e.position().z(s.p_IE[2]);
    e.orientation().w(s.q_IE[0]);
    e.orientation().x(s.q_IE[1]);
    e.orientation().y(s.q_IE[2]);
    e.orientation().z(s.q_IE[3]);
    v.speed_V(s.speed_V);
    v.gnss_quality(s.gnss_quality);
    v.localization_status(s.localization);
  }

  static void fill(const Snapshot& s, std::int64_t jitter, std::int64_t compute,
                   msg::ControlStatus& c) {
    c.header().stamp(dozer::dds::to_msg(s.real_ns));
    c.cycle(s.cycle);
    c.mode(s.mode);
    c.subtask(s.subtask);
    c.c_L_raw(static_cast<float>(s.c_L_raw));
    c.c_L_filtered(static_cast<float>(s.c_L_filtered));
    c.alpha(static_cast<float>(s.alpha));
    c.c_Ld(static_cast<float>(s.c_Ld));
    c.slip_left(static_cast<float>(s.slip_left));
    c.slip_right(static_cast<float>(s.slip_right));
    c.distance(s.distance);
    c.z_d(s.z_d);
    c.zdot_d(s.zdot_d);
    c.z_G(s.z_G);
    c.dzG_ds(s.dzG_ds);
    c.z_edge(s.z_edge);
    c.valve_command(static_cast<float>(s.send_valve ? s.valve : 0.0));
    c.feedforward_enabled(s.feedforward_enabled);
    c.feedforward_active(s.feedforward_active);
    c.fault_flags(s.fault_flags);
    c.loop_jitter_us(static_cast<float>(jitter) * 1e-3F);
    c.loop_compute_us(static_cast<float>(compute) * 1e-3F);
    c.loop_overruns(static_cast<std::uint32_t>(s.overruns));
  }

  // Wait-set thread from here on.
  void on_operator() {
    msg::OperatorCommand m;
    while (op_reader_.take(m)) {
      dozer::control_rt::OperatorSample o;
      o.seq = m.seq();
      o.op.engage = m.engage();
      o.op.c_Ld = std::isfinite(m.target_c_Ld()) ? static_cast<double>(m.target_c_Ld())
                                                 : cfg_.control.c_Ld_default;
      o.op.feedforward = m.feedforward();
      if (!loop_.operator_queue().try_push(o)) ++queue_full_;
      // The operator station re-publishes its state every second: log what changed only.
      if (last_operator_ != o) {
        spdlog::info("operator: engage={} c_Ld={} feedforward={} (seq {})", o.op.engage, o.op.c_Ld,
                     o.op.feedforward, o.seq);
      }
      last_operator_ = o;
    }
  }

  void on_path() {
    msg::NominalPath m;
    while (path_reader_.take(m)) {
      dozer::control_rt::to_buffer(m, path_);
      // Fit time (wall clock) → the loop's monotonic clock.
      const std::int64_t age_ns = dozer::dds::now_ns() - dozer::dds::to_ns(m.header().stamp());
      path_.t_fit = static_cast<double>(dozer::rt::monotonic_ns() - age_ns) * 1e-9;
      const auto c = mirror_.check(path_);
      path_.rejected = !c.accepted;
      if (path_.rejected) {
        ++paths_rejected_;
        spdlog::warn("nominal path {} rejected: {} of {} points off the map by > {} m (max {:.3f} m)",
                     m.seq(), c.bad, c.checked, mirror_.params().tolerance, c.max_abs_dev);
      }
      if (!loop_.path_queue().try_push(path_)) ++queue_full_;
    }
  }

  void on_tile() {
    msg::MapTile m;
    while (tile_reader_.take(m)) {
      ++tiles_received_;
      const auto r = mirror_.add(m);
      if (!r) {
        ++tiles_rejected_;
        spdlog::warn("map tile ({}, {}) rejected: {}", m.tile_ix(), m.tile_iy(), r.detail);
      }
    }
    Snapshot s;
    {
      std::lock_guard lock(mutex_);
      s = health_snap_;
    }
    mirror_.evict_far(s.p_IV[0], s.p_IV[1]);
  }

  void on_health() {
    health_guard_.set_trigger_value(false);
    Snapshot s;
    double jp99, jmax, cp99, cmax;
    {
      std::lock_guard lock(mutex_);
      s = health_snap_;
      jp99 = health_jitter_p99_;
      jmax = health_jitter_max_;
      cp99 = health_compute_p99_;
      cmax = health_compute_max_;
    }
    auto& h = health_;
    const auto& rx = s.rx;
    // OFF (no sensors yet) is a healthy service with nothing to control: OK, as STANDBY/AUTO.
    h.set_state(s.mode == 4 ? 3 : 1);
    std::vector<std::string> faults;
    static const char* kFlags[] = {"stale localization", "stale CAN sensors", "implausible input",
                                   "stale nominal path (feedforward dropped)",
                                   "nominal path rejected by the map check (feedforward dropped)",
                                   "operator override", "loop overrun", "valve feedback"};
    for (int b = 0; b < 8; ++b) {
      if ((s.fault_flags & (1U << b)) != 0) faults.emplace_back(kFlags[b]);
    }
    h.set_faults(std::move(faults));
    h.set_counter("cycles", static_cast<std::int64_t>(s.cycle));
    h.set_counter("loop_overruns", static_cast<std::int64_t>(s.overruns));
    h.set_counter("loop_skipped", static_cast<std::int64_t>(s.skipped));
    h.set_gauge("loop_jitter_p99_us", jp99);
    h.set_gauge("loop_jitter_max_us", jmax);
    h.set_gauge("loop_compute_p99_us", cp99);
    h.set_gauge("loop_compute_max_us", cmax);
    h.set_gauge("mode", s.mode);
    h.set_counter("can_frames", static_cast<std::int64_t>(rx.can_frames));
    h.set_counter("can_unknown", static_cast<std::int64_t>(rx.can_unknown));
    h.set_counter("can_rejected_length", static_cast<std::int64_t>(rx.can_by_status[2]));
    h.set_counter("can_rejected_not_available", static_cast<std::int64_t>(rx.can_by_status[3]));
    h.set_counter("can_rejected_error", static_cast<std::int64_t>(rx.can_by_status[4]));
    h.set_counter("can_rejected_range", static_cast<std::int64_t>(rx.can_by_status[5]));
    h.set_counter("imu_overflow", static_cast<std::int64_t>(rx.imu_overflow));
    h.set_counter("joystick_accepted", static_cast<std::int64_t>(rx.joy_accepted));
    h.set_counter("joystick_rejected_corrupt", static_cast<std::int64_t>(rx.joy_corrupt));
    h.set_counter("joystick_rejected_stale", static_cast<std::int64_t>(rx.joy_stale));
    h.set_counter("joystick_rejected_repeated", static_cast<std::int64_t>(rx.joy_repeated));
    h.set_counter("joystick_rejected_skipped", static_cast<std::int64_t>(rx.joy_skipped));
    h.set_counter("joystick_rejected_wrong", static_cast<std::int64_t>(rx.joy_wrong));
    h.set_counter("nmea_accepted", static_cast<std::int64_t>(rx.nmea_accepted));
    h.set_counter("nmea_rejected", static_cast<std::int64_t>(rx.nmea_rejected));
    h.set_counter("nmea_connects", static_cast<std::int64_t>(rx.nmea_connects));
    h.set_counter("nmea_disconnects", static_cast<std::int64_t>(rx.nmea_disconnects));
    h.set_counter("nmea_connect_failures", static_cast<std::int64_t>(rx.nmea_connect_failures));
    h.set_counter("valve_frames_sent", static_cast<std::int64_t>(rx.valve_sent));
    h.set_counter("valve_send_failed", static_cast<std::int64_t>(rx.valve_send_failed));
    h.set_counter("paths_rejected_by_map", static_cast<std::int64_t>(paths_rejected_));
    h.set_counter("map_tiles_received", static_cast<std::int64_t>(tiles_received_));
    h.set_counter("tiles_rejected", static_cast<std::int64_t>(tiles_rejected_));
    h.set_counter("map_tiles_mirrored", static_cast<std::int64_t>(mirror_.tiles()));
    h.set_counter("queue_full", static_cast<std::int64_t>(queue_full_));
    h.set_counter("snapshots_dropped", static_cast<std::int64_t>(rx.snapshots_dropped));
  }

  ControlConfig cfg_;
  dozer::service::HealthPublisher& health_;
  dozer::control_rt::RtLoop loop_;
  dozer::control_rt::MapMirror mirror_;
  dozer::control_rt::PathBuffer path_;
  dozer::dds::Writer<msg::VehicleStatePubSubType> vehicle_;
  dozer::dds::Writer<msg::ControlStatusPubSubType> status_;
  dozer::dds::Reader<msg::OperatorCommandPubSubType> op_reader_;
  std::optional<dozer::control_rt::OperatorSample> last_operator_;  // wait-set thread only
  dozer::dds::Reader<msg::NominalPathPubSubType> path_reader_;
  dozer::dds::Reader<msg::MapTilePubSubType> tile_reader_;
  eprosima::fastdds::dds::GuardCondition health_guard_;
  std::atomic<bool> stop_{false};
  std::thread rt_thread_, publisher_;
  dozer::rt::LoopStats stats_;
  // Publisher thread.
  dozer::rt::DurationHistogram jitter_, compute_;
  Snapshot last_;
  bool have_ = false;
  // Shared publisher → wait-set thread.
  std::mutex mutex_;
  Snapshot health_snap_;
  double health_jitter_p99_ = 0, health_jitter_max_ = 0, health_compute_p99_ = 0,
         health_compute_max_ = 0;
  // Wait-set thread.
  std::uint64_t paths_rejected_ = 0, tiles_rejected_ = 0, queue_full_ = 0;
  std::uint64_t tiles_received_ = 0;  // MapTile samples taken (the mirror's feed keeps flowing)
};

}  // namespace

int main(int argc, char** argv) {
  const dozer::service::Spec spec{"dozer-control", "config/control.yaml",
                                  "dozer-control: real-time blade control"};
  return dozer::service::run<ControlConfig>(
      argc, argv, spec, [](dozer::service::Context<ControlConfig>& ctx) -> std::shared_ptr<void> {
        try {
          const auto m = dozer::service::load_machine(ctx.config.machine, ctx.config.machine_override,
                                                      ctx.config_path);
          dozer::control::apply(m, ctx.config.control);
          ctx.config.rt.origin = m.origin;
          return std::make_shared<ControlApp>(ctx);
        } catch (const dozer::config::Error&) {
          throw;
        } catch (const dozer::dds::ProfileError&) {
          throw;
        } catch (const std::exception& e) {  // a transport that cannot open: bad input, exit 2
          throw dozer::config::Error(ctx.config_path, 0, 0, "rt", e.what());
        }
      });
}
