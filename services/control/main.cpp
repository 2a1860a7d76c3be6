// dozer-control: the 5 ms blade control loop (DESIGN §7). The service shell (config, DDS
// participant, Health, systemd notify) around three threads:
//   - the RT loop (control_rt::RtLoop::run): CAN + NMEA in, ControlStep, valve frames out;
//     mlockall + SCHED_FIFO when permitted (a warning when not);
//   - the shell's wait-set thread: OperatorCommand, NominalPath (checked against the map
//     mirror) and MapTile (decoded into the mirror) handed to the loop through SpscQueues;
//   - the publisher thread: VehicleState 100 Hz, ControlStatus 50 Hz and the Health counters
//     from the loop's Snapshot queue.
#include <spdlog/spdlog.h>

#include <atomic>
#include <optional>
#include <thread>

#include "dozer/control/machine_model.hpp"
#include "dozer/control_rt/config.hpp"
#include "dozer/control_rt/dds_intake.hpp"
#include "dozer/control_rt/publisher.hpp"
#include "dozer/control_rt/rt_loop.hpp"
#include "dozer/dds/endpoint.hpp"
#include "dozer/dds/profile.hpp"
#include "dozer/dds/time.hpp"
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

using dozer::control_rt::ControlConfig;

class ControlApp {
 public:
  explicit ControlApp(dozer::service::Context<ControlConfig>& ctx)
      : cfg_(ctx.config),
        health_(ctx.health),
        supervisor_(ctx.supervisor),
        loop_(cfg_.rt, cfg_.control),
        dds_(cfg_.map_check, cfg_.control),
        vehicle_(ctx.participant, "rt/dozer/state/vehicle", "vehicle_state"),
        status_(ctx.participant, "rt/dozer/control/status", "control_status"),
        op_reader_(ctx.participant, "rt/dozer/operator/command", "operator_command"),
        path_reader_(ctx.participant, "rt/dozer/reference/nominal_path", "nominal_path"),
        tile_reader_(ctx.participant, "rt/dozer/map/tiles", "map_tiles"),
        publisher_(loop_, vehicle_, status_, cfg_.rt.nmea, [this] {
          health_guard_.set_trigger_value(true);
        }) {
    using eprosima::fastdds::dds::StatusMask;
    ctx.loop.add(op_reader_.condition(StatusMask::data_available()), [this] { on_operator(); });
    ctx.loop.add(path_reader_.condition(StatusMask::data_available()), [this] { on_path(); });
    ctx.loop.add(tile_reader_.condition(StatusMask::data_available()), [this] { on_tile(); });
    ctx.loop.add(health_guard_, [this] { on_health(); });
    dozer::control_rt::log_transports(loop_, cfg_.rt, cfg_.control.period);
    // systemd's watchdog is fed only while the loop cycles (its cycle number, as the publisher
    // drains it, advances); an exception in either thread ends the process with exit 1.
    ctx.supervisor.watch("rt loop", publisher_.loop_cycle(), std::chrono::milliseconds(1000));
    publisher_thread_ = std::thread([this] { supervisor_.guard("publisher thread", [this] { publisher_.run(stop_); }); });
    try {
      rt_thread_ = std::thread([this] { supervisor_.guard("rt loop", [this] { rt_main(); }); });
    } catch (...) {  // a joinable publisher_ must not be destroyed by the unwinding
      stop_ = true;
      publisher_thread_.join();
      throw;
    }
  }

  ~ControlApp() {
    stop_ = true;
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
  void on_operator() {
    msg::OperatorCommand m;
    while (op_reader_.take(m)) {
      const dozer::control_intake::OperatorSample o = dds_.on_operator(m);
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
      // Fit time (wall clock) → the loop's monotonic clock.
      const std::int64_t age_ns = dozer::dds::now_ns() - dozer::dds::to_ns(m.header().stamp());
      const double t_fit = static_cast<double>(dozer::rt::monotonic_ns() - age_ns) * 1e-9;
      dozer::control_rt::PathCheck c;
      const dozer::control_rt::PathBuffer& path = dds_.on_path(m, t_fit, &c);
      if (path.rejected) {
        spdlog::warn(
            "nominal path {} rejected: {} of {} points off the map by > {} m (max {:.3f} m)",
            m.seq(), c.bad, c.checked, dds_.mirror().params().tolerance, c.max_abs_dev);
      }
      if (!loop_.path_queue().try_push(path)) ++queue_full_;
    }
  }

  void on_tile() {
    msg::MapTile m;
    while (tile_reader_.take(m)) {
      const auto r = dds_.on_tile(m);
      if (!r) spdlog::warn("map tile ({}, {}) rejected: {}", m.tile_ix(), m.tile_iy(), r.detail);
    }
    const Snapshot s = publisher_.health().snapshot;
    dds_.evict_far(s.p_IV[0], s.p_IV[1]);
  }

  void on_health() {
    health_guard_.set_trigger_value(false);
    dozer::control_rt::fill_health(publisher_.health(), dds_, queue_full_, health_);
  }

  ControlConfig cfg_;
  dozer::service::HealthPublisher& health_;
  dozer::service::Supervisor& supervisor_;
  dozer::control_rt::RtLoop loop_;
  dozer::control_rt::DdsIntake dds_;  // wait-set thread only
  dozer::dds::Writer<msg::VehicleStatePubSubType> vehicle_;
  dozer::dds::Writer<msg::ControlStatusPubSubType> status_;
  dozer::dds::Reader<msg::OperatorCommandPubSubType> op_reader_;
  std::optional<dozer::control_rt::OperatorSample> last_operator_;  // wait-set thread only
  dozer::dds::Reader<msg::NominalPathPubSubType> path_reader_;
  dozer::dds::Reader<msg::MapTilePubSubType> tile_reader_;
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
