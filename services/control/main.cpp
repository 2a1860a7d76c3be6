// dozer-control: the 5 ms blade control loop (DESIGN §7). The service shell (config, DDS
// participant, Health, systemd notify) around four threads:
//   - the RT loop (control_rt::RtLoop::run): CAN + NMEA in, ControlStep, valve frames out;
//     mlockall + SCHED_FIFO when permitted (a warning when not);
//   - the operator thread (its own wait-set): OperatorCommand through the OperatorGate (one
//     pinned operator station, heartbeat seq + stamp, engage edges; docs/control.md "Operator
//     contract") to the loop's SpscQueue; it never waits behind tile decoding;
//   - the shell's wait-set thread: NominalPath (bounded and checked against the map mirror) and
//     MapTile (checked, then decoded into the mirror; at most map_check.max_tiles_per_wake per
//     wake-up) handed to the loop through an SpscQueue, and Health;
//   - the publisher thread: VehicleState 100 Hz, ControlStatus 50 Hz and the Health counters
//     from the loop's Snapshot queue.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <thread>

#include "dozer/control/machine_model.hpp"
#include "dozer/control_rt/config.hpp"
#include "dozer/control_rt/dds_intake.hpp"
#include "dozer/control_rt/operator_thread.hpp"
#include "dozer/control_rt/publisher.hpp"
#include "dozer/control_rt/rt_loop.hpp"
#include "dozer/control_rt/writers.hpp"
#include "dozer/dds/endpoint.hpp"
#include "dozer/dds/profile.hpp"
#include "dozer/dds/time.hpp"
#include "dozer/service/machine.hpp"
#include "dozer/service/shell.hpp"
#include "dozer_msgs/msg/ControlStatusPubSubTypes.h"
#include "dozer_msgs/msg/MapTilePubSubTypes.h"
#include "dozer_msgs/msg/NominalPathPubSubTypes.h"
#include "dozer_msgs/msg/VehicleStatePubSubTypes.h"

namespace {

using dozer::control_rt::Snapshot;
namespace msg = dozer_msgs::msg;

using dozer::control_rt::ControlConfig;

class ControlApp {
 public:
  explicit ControlApp(dozer::service::Context<ControlConfig>& ctx)
      : cfg_(ctx.config),
        health_(ctx.health),
        supervisor_(ctx.supervisor),
        loop_(cfg_.rt, cfg_.control),
        dds_(cfg_.map_check),
        vehicle_(ctx.participant, "rt/dozer/state/vehicle", "vehicle_state"),
        status_(ctx.participant, "rt/dozer/control/status", "control_status"),
        operator_(ctx.participant, cfg_.control, dozer::dds::now_ns(), loop_.operator_queue()),
        path_reader_(ctx.participant, "rt/dozer/reference/nominal_path", "nominal_path"),
        tile_reader_(ctx.participant,
                     "rt/dozer/map/tiles",
                     "map_tiles",
                     &tile_writers_,
                     eprosima::fastdds::dds::StatusMask::subscription_matched()),
        publisher_(loop_, vehicle_, status_, cfg_.rt.nmea, [this] {
          health_guard_.set_trigger_value(true);
        }) {
    using eprosima::fastdds::dds::StatusMask;
    ctx.loop.add(path_reader_.condition(StatusMask::data_available()), [this] { on_path(); });
    ctx.loop.add(tile_reader_.condition(StatusMask::data_available()), [this] { on_tile(); });
    ctx.loop.add(more_tiles_, [this] { on_tile(); });
    // The mapping writer's liveliness (DdsIntake pins one writer of tiles): matched-publication
    // events (tile_writers_, attached when the reader was created) read on the wait-set thread.
    dds_.set_writer_alive(
        [this](const dozer::control_rt::WriterId& w) { return tile_writers_.alive(w); });
    ctx.loop.add(health_guard_, [this] { on_health(); });
    dozer::control_rt::log_transports(loop_, cfg_.rt, cfg_.control.period);
    // systemd's watchdog is fed only while the loop cycles (its cycle number, as the publisher
    // drains it, advances); an exception in either thread ends the process with exit 1.
    ctx.supervisor.watch("rt loop", publisher_.loop_cycle(), std::chrono::milliseconds(1000));
    publisher_thread_ = std::thread([this] { supervisor_.guard("publisher thread", [this] { publisher_.run(stop_); }); });
    try {
      rt_thread_ = std::thread([this] { supervisor_.guard("rt loop", [this] { rt_main(); }); });
      operator_.start(supervisor_);
    } catch (...) {  // joinable threads must not be destroyed by the unwinding
      stop_ = true;
      if (rt_thread_.joinable()) rt_thread_.join();
      publisher_thread_.join();
      throw;
    }
  }

  ~ControlApp() {
    tile_reader_.get().set_listener(nullptr);
    stop_ = true;
    operator_.stop();
    if (rt_thread_.joinable()) rt_thread_.join();
    if (publisher_thread_.joinable()) publisher_thread_.join();
    dozer::control_rt::log_loop_stats(stats_);
  }

 private:
  void rt_main() {
    dozer::control_rt::prepare_rt_thread(cfg_.rt);
    stats_ = loop_.run(stop_);  // nothing below allocates, locks or logs until stop_
  }

  // Wait-set thread from here on.
  void on_path() {
    msg::NominalPath m;
    eprosima::fastdds::dds::SampleInfo info;
    while (path_reader_.take(m, &info)) {
      // Fit time (wall clock) → the loop's monotonic clock; a stamp ahead of now (within the
      // tolerance the intake allows) counts as fitted now, never as fresh for longer.
      const std::int64_t now_ns = dozer::dds::now_ns();
      const std::int64_t age_ns =
          std::max<std::int64_t>(0, now_ns - dozer::dds::to_ns(m.header().stamp()));
      const double t_fit = static_cast<double>(dozer::rt::monotonic_ns() - age_ns) * 1e-9;
      const auto r = dds_.on_path(m, t_fit, now_ns, dozer::control_rt::writer_id(info));
      if (!r.verdict) {
        warn_limited(last_path_warn_,
                     "nominal path {} rejected ({}): {} [{} paths rejected so far]", m.seq(),
                     dozer::control_rt::to_string(r.verdict.reason), r.verdict.detail,
                     dds_.counters().paths_rejected);
      }
      if (r.path != nullptr && !loop_.path_queue().try_push(*r.path)) ++queue_full_;
    }
  }

  // Bounded work per wake-up: at most max_tiles_per_wake samples (each decoded at most once, at
  // the configured geometry); the rest waits in the reader's history and more_tiles_ brings the
  // wait-set back here after it has served the other conditions.
  void on_tile() {
    more_tiles_.set_trigger_value(false);
    const Snapshot s = publisher_.health().snapshot;
    if (s.localization != 0) dds_.set_machine(s.p_IV[0], s.p_IV[1]);
    msg::MapTile m;
    eprosima::fastdds::dds::SampleInfo info;
    int taken = 0;
    const std::uint64_t pins = dds_.counters().map_writer_changes;
    while (taken < cfg_.map_check.max_tiles_per_wake && tile_reader_.take(m, &info)) {
      ++taken;
      const auto v = dds_.on_tile(m, dozer::dds::now_ns(), dozer::control_rt::writer_id(info));
      if (!v) {
        warn_limited(last_tile_warn_,
                     "map tile ({}, {}) rejected ({}): {} [{} tiles rejected so far]", m.tile_ix(),
                     m.tile_iy(), dozer::control_rt::to_string(v.reason), v.detail,
                     dds_.counters().tiles_rejected);
      }
    }
    if (dds_.counters().map_writer_changes != pins) {
      spdlog::info("map tiles: mapping writer pinned ({} so far)",
                   dds_.counters().map_writer_changes);
    }
    if (taken >= cfg_.map_check.max_tiles_per_wake) {
      dds_.note_tiles_deferred();
      more_tiles_.set_trigger_value(true);
    }
    if (s.localization != 0) dds_.evict_far(s.p_IV[0], s.p_IV[1]);
  }

  // One warning per second at most per kind (the counters in Health carry the totals).
  template <typename... Args>
  static void warn_limited(std::chrono::steady_clock::time_point& last,
                           spdlog::format_string_t<Args...> f,
                           Args&&... args) {
    const auto now = std::chrono::steady_clock::now();
    if (now - last < std::chrono::seconds(1)) return;
    last = now;
    spdlog::warn(f, std::forward<Args>(args)...);
  }

  void on_health() {
    health_guard_.set_trigger_value(false);
    dozer::control_rt::fill_health(publisher_.health(), dds_, queue_full_, health_);
    operator_.fill_health(health_);
  }

  ControlConfig cfg_;
  dozer::service::HealthPublisher& health_;
  dozer::service::Supervisor& supervisor_;
  dozer::control_rt::RtLoop loop_;
  dozer::control_rt::DdsIntake dds_;  // wait-set thread only
  dozer::dds::Writer<msg::VehicleStatePubSubType> vehicle_;
  dozer::dds::Writer<msg::ControlStatusPubSubType> status_;
  dozer::control_rt::OperatorThread operator_;
  dozer::dds::Reader<msg::NominalPathPubSubType> path_reader_;
  dozer::control_rt::MatchedWriters tile_writers_{"map tiles"};  // before tile_reader_: outlives it
  dozer::dds::Reader<msg::MapTilePubSubType> tile_reader_;
  eprosima::fastdds::dds::GuardCondition more_tiles_;  // tile samples left after a wake-up's budget
  std::chrono::steady_clock::time_point last_tile_warn_{}, last_path_warn_{};  // wait-set thread
  eprosima::fastdds::dds::GuardCondition health_guard_;
  dozer::control_rt::StatusPublisher publisher_;
  std::atomic<bool> stop_{false};
  std::thread rt_thread_, publisher_thread_;
  dozer::rt::LoopStats stats_;
  std::uint64_t queue_full_ = 0;  // wait-set thread
};

}  // namespace

int main(int argc, char** argv) {
  const dozer::service::Spec spec{"dozer-control", "config/control.yaml",
                                  "dozer-control: real-time blade control"};
  return dozer::service::run<ControlConfig>(
      argc, argv, spec, [](dozer::service::Context<ControlConfig>& ctx) -> std::shared_ptr<void> {
        try {
          const auto m = dozer::service::load_machine(ctx.config.machine,
                                                      ctx.config.machine_override, ctx.config_path);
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
