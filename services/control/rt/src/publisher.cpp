#include "dozer/control_rt/publisher.hpp"

#include <pthread.h>
#include <sched.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "dozer/log/rate_limit.hpp"

#include "dozer/control/modes.hpp"
#include "dozer/control_rt/status_msg.hpp"
#include "dozer/rt/realtime.hpp"

namespace dozer::control_rt {

const char* mode_name(std::uint8_t m) {
  static const char* kNames[] = {"OFF", "STANDBY", "AUTO_LOADING", "AUTO_CARRYING", "FAULT"};
  return m < 5 ? kNames[m] : "?";
}

void StatusPublisher::run(const std::atomic<bool>& stop) {
  Snapshot s, last;
  bool have = false;
  dozer_msgs::msg::VehicleState vs;
  dozer_msgs::msg::ControlStatus cs;
  std::uint64_t seq = 0;
  std::int64_t win_jitter = 0, win_compute = 0;
  std::uint8_t last_mode = 255;
  std::uint64_t nmea_connects = 0, nmea_disconnects = 0;
  std::uint64_t gga_off_site = 0;
  log::RateLimit off_site_warn(std::chrono::seconds(10));
  auto next_health = std::chrono::steady_clock::now();
  while (!stop) {
    while (loop_.snapshot_queue().try_pop(s)) {
      loop_cycle_.store(s.cycle, std::memory_order_relaxed);
      jitter_.record(s.jitter_ns);
      compute_.record(s.compute_ns);
      win_jitter = std::max(win_jitter, s.jitter_ns);
      win_compute = std::max(win_compute, s.compute_ns);
      if (s.mode != last_mode) {
        spdlog::info("mode {} (faults 0x{:x}, localization {})", mode_name(s.mode), s.fault_flags,
                     static_cast<int>(s.localization));
        last_mode = s.mode;
      }
      if (s.rx.nmea_connects != nmea_connects || s.rx.nmea_disconnects != nmea_disconnects) {
        if (s.rx.nmea_disconnects != nmea_disconnects)
          spdlog::warn("nmea {}: connection lost", nmea_);
        if (s.rx.nmea_connects != nmea_connects) spdlog::info("nmea {}: connected", nmea_);
        nmea_connects = s.rx.nmea_connects;
        nmea_disconnects = s.rx.nmea_disconnects;
      }
      // A receiver (or an origin) that puts the machine off the worksite: said once every 10 s.
      if (s.rx.intake.gga_off_site != gga_off_site) {
        off_site_warn.warn("GGA position refused: {:.1f} km from the worksite origin, beyond rt.max_fix_distance "
                           "(check the receiver and the machine file's origin) [{} refused so far]",
                           s.rx.intake.gga_off_site_last_m * 1e-3, s.rx.intake.gga_off_site);
        gga_off_site = s.rx.intake.gga_off_site;
      }
      if (s.cycle % 2 == 0) {
        to_msg(s, ++seq, vs);
        vehicle_.write(vs);
      }
      if (s.cycle % 4 == 0) {
        to_msg(s, win_jitter, win_compute, cs);
        status_.write(cs);
        win_jitter = win_compute = 0;
      }
      have = true;
      last = s;
    }
    const auto now = std::chrono::steady_clock::now();
    if (have && now >= next_health) {
      {
        std::lock_guard lock(mutex_);
        view_.snapshot = last;
        view_.jitter_p99_us = static_cast<double>(jitter_.quantile_ns(0.99)) * 1e-3;
        view_.jitter_max_us = static_cast<double>(jitter_.max_ns()) * 1e-3;
        view_.compute_p99_us = static_cast<double>(compute_.quantile_ns(0.99)) * 1e-3;
        view_.compute_max_us = static_cast<double>(compute_.max_ns()) * 1e-3;
      }
      health_due_();
      next_health = now + std::chrono::milliseconds(500);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

void prepare_rt_thread(const RtConfig& c) {
  if (c.lock_memory) {
    const auto r = rt::lock_memory();
    if (r.ok) {
      spdlog::info("rt: {}", r.message);
    } else {
      spdlog::warn("rt: memory NOT locked: {}", r.message);
    }
  }
  if (c.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<unsigned>(c.cpu), &set);
    if (pthread_setaffinity_np(pthread_self(), sizeof set, &set) != 0) {
      spdlog::warn("rt: could not pin the loop to CPU {}", c.cpu);
    }
  }
  if (c.fifo_priority > 0) {
    const auto r = rt::set_fifo_priority(c.fifo_priority);
    if (r.ok) {
      spdlog::info("rt: {}", r.message);
    } else {
      spdlog::warn("rt: NOT real-time scheduled (loop runs SCHED_OTHER): {}", r.message);
    }
  } else {
    spdlog::warn("rt: fifo_priority 0: loop runs SCHED_OTHER");
  }
  rt::prefault_stack();
  spdlog::info("rt loop running");
}

void log_transports(const RtLoop& loop, const RtConfig& c, double period) {
  if (loop.nmea().kind() == NmeaKind::kUdp) {
    spdlog::info("can {} , nmea {} (127.0.0.1:{}), period {} ms", c.can, c.nmea, loop.nmea_port(),
                 period * 1e3);
  } else {
    spdlog::info("can {} , nmea {} ({}), period {} ms", c.can, c.nmea,
                 loop.nmea().connected() ? "connected" : "connecting, reconnects with backoff",
                 period * 1e3);
  }
}

void log_loop_stats(const rt::LoopStats& s) {
  const auto& j = s.jitter;
  const auto& c = s.compute;
  spdlog::info(
      "loop timing: cycles {} overruns {} skipped {} jitter p50 {} us p99 {} us max {} us, "
      "compute p50 {} us p99 {} us max {} us",
      s.cycles, s.overruns, s.skipped, j.quantile_ns(0.5) / 1000, j.quantile_ns(0.99) / 1000,
      j.max_ns() / 1000, c.quantile_ns(0.5) / 1000, c.quantile_ns(0.99) / 1000, c.max_ns() / 1000);
}

HealthView StatusPublisher::health() const {
  std::lock_guard lock(mutex_);
  return view_;
}

void fill_health(const HealthView& view,
                 const DdsIntake& dds,
                 std::uint64_t queue_full,
                 service::HealthPublisher& health) {
  const Snapshot& s = view.snapshot;
  auto& h = health;
  const auto& rx = s.rx;
  // OFF (no sensors yet) is a healthy service with nothing to control: OK, as STANDBY/AUTO.
  h.set_state(s.mode == 4 ? 3 : 1);
  std::vector<std::string> faults;
  static const char* kFlags[] = {"stale localization",
                                 "stale CAN sensors",
                                 "implausible input",
                                 "stale nominal path (feedforward dropped)",
                                 "nominal path rejected by the map check (feedforward dropped)",
                                 "operator override",
                                 "loop overrun",
                                 "valve feedback",
                                 "operator lost (no heartbeat)",
                                 "non-finite reference or valve command",
                                 "obstacle in the blade's path (AUTO left; engage again)",
                                 "stale joystick"};
  for (int b = 0; b < static_cast<int>(std::size(kFlags)); ++b) {
    if ((s.fault_flags & (1U << b)) != 0) faults.emplace_back(kFlags[b]);
  }
  h.set_faults(std::move(faults));
  h.set_counter("cycles", static_cast<std::int64_t>(s.cycle));
  h.set_counter("loop_overruns", static_cast<std::int64_t>(s.overruns));
  h.set_counter("loop_skipped", static_cast<std::int64_t>(s.skipped));
  h.set_gauge("loop_jitter_p99_us", view.jitter_p99_us);
  h.set_gauge("loop_jitter_max_us", view.jitter_max_us);
  h.set_gauge("loop_compute_p99_us", view.compute_p99_us);
  h.set_gauge("loop_compute_max_us", view.compute_max_us);
  h.set_gauge("mode", s.mode);
  h.set_counter("can_frames", static_cast<std::int64_t>(rx.intake.can_frames));
  h.set_counter("can_unknown", static_cast<std::int64_t>(rx.intake.can_unknown));
  h.set_counter("can_rejected_length", static_cast<std::int64_t>(rx.intake.can_by_status[2]));
  h.set_counter("can_rejected_not_available",
                static_cast<std::int64_t>(rx.intake.can_by_status[3]));
  h.set_counter("can_rejected_error", static_cast<std::int64_t>(rx.intake.can_by_status[4]));
  h.set_counter("can_rejected_range", static_cast<std::int64_t>(rx.intake.can_by_status[5]));
  h.set_counter("imu_overflow", static_cast<std::int64_t>(rx.intake.imu_overflow));
  h.set_counter("joystick_accepted", static_cast<std::int64_t>(rx.intake.joy_accepted));
  h.set_counter("joystick_rejected_corrupt", static_cast<std::int64_t>(rx.intake.joy_corrupt));
  h.set_counter("joystick_rejected_stale", static_cast<std::int64_t>(rx.intake.joy_stale));
  h.set_counter("joystick_rejected_repeated", static_cast<std::int64_t>(rx.intake.joy_repeated));
  h.set_counter("joystick_rejected_skipped", static_cast<std::int64_t>(rx.intake.joy_skipped));
  h.set_counter("joystick_rejected_wrong", static_cast<std::int64_t>(rx.intake.joy_wrong));
  h.set_counter("nmea_accepted", static_cast<std::int64_t>(rx.intake.nmea_accepted));
  h.set_counter("nmea_rejected", static_cast<std::int64_t>(rx.intake.nmea_rejected));
  h.set_counter("nmea_connects", static_cast<std::int64_t>(rx.nmea_connects));
  h.set_counter("nmea_disconnects", static_cast<std::int64_t>(rx.nmea_disconnects));
  h.set_counter("nmea_connect_failures", static_cast<std::int64_t>(rx.nmea_connect_failures));
  h.set_counter("nmea_rejected_foreign_sender", static_cast<std::int64_t>(rx.nmea_rejected_foreign_sender));
  // Sensor integrity (issue 12): each signal's age [ms] (-1: none yet, or time went backwards),
  // its refused samples and the cycles it was stale; the valve driver's feedback.
  for (std::size_t i = 0; i < control_intake::kSignalCount; ++i) {
    const std::string n = control_intake::name(static_cast<control_intake::Signal>(i));
    const double age = rx.ages.age[i];
    h.set_gauge("age_" + n + "_ms", std::isfinite(age) ? age * 1e3 : -1.0);
    h.set_counter("rejected_" + n, static_cast<std::int64_t>(rx.intake.rejected[i]));
    h.set_counter("stale_cycles_" + n, static_cast<std::int64_t>(rx.intake.stale[i]));
  }
  h.set_counter("can_future_stamps", static_cast<std::int64_t>(rx.intake.future));
  h.set_counter("nmea_time_repeated", static_cast<std::int64_t>(rx.intake.nmea_time_repeated));
  h.set_counter("nmea_time_back", static_cast<std::int64_t>(rx.intake.nmea_time_back));
  h.set_counter("gga_off_site", static_cast<std::int64_t>(rx.intake.gga_off_site));
  h.set_counter("valve_status_frames", static_cast<std::int64_t>(rx.intake.valve_status));
  h.set_counter("valve_status_bad_state", static_cast<std::int64_t>(rx.intake.valve_bad_state));
  h.set_counter("valve_status_counter_lag", static_cast<std::int64_t>(rx.intake.valve_counter_lag));
  h.set_counter("valve_frames_sent", static_cast<std::int64_t>(rx.valve_sent));
  h.set_counter("valve_send_failed", static_cast<std::int64_t>(rx.valve_send_failed));
  h.set_counter("can_rejected_datagrams", static_cast<std::int64_t>(rx.can_rejected_datagrams));
  h.set_counter("can_rejected_foreign_sender", static_cast<std::int64_t>(rx.can_rejected_foreign_sender));
  const DdsIntakeCounters& d = dds.counters();
  auto set = [&h](const char* name, std::uint64_t v) {
    h.set_counter(name, static_cast<std::int64_t>(v));
  };
  set("map_tiles_received", d.tiles_received);
  set("tiles_rejected", d.tiles_rejected);
  set("tiles_rejected_geometry", d.tiles_rejected_geometry);
  set("tiles_rejected_far", d.tiles_rejected_far);
  set("tiles_rejected_stamp", d.tiles_rejected_stamp);
  set("tiles_rejected_writer", d.tiles_rejected_writer);
  set("tiles_rejected_full", d.tiles_rejected_full);
  set("tiles_rejected_decode", d.tiles_rejected_decode);
  set("map_tiles_mirrored", dds.mirror().tiles());
  set("map_writer_changes", d.map_writer_changes);
  set("map_epoch_resets", d.map_epoch_resets);
  set("tile_wakes_deferred", d.tile_wakes_deferred);
  set("paths_received", d.paths);
  set("paths_rejected", d.paths_rejected);
  set("paths_rejected_stamp", d.paths_rejected_stamp);
  set("paths_rejected_shape", d.paths_rejected_shape);
  set("paths_rejected_values", d.paths_rejected_values);
  set("paths_rejected_far", d.paths_rejected_far);
  set("paths_rejected_writer", d.paths_rejected_writer);
  set("paths_rejected_by_map", d.paths_rejected_by_map);
  set("paths_repeated", d.paths_repeated);  // the mapping's confirmations of the path in use
  h.set_counter("queue_full", static_cast<std::int64_t>(queue_full));
  h.set_counter("snapshots_dropped", static_cast<std::int64_t>(rx.snapshots_dropped));
}

}  // namespace dozer::control_rt
