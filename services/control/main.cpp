// dozer-control: the 5 ms blade control loop (DESIGN §7). The service shell (config, DDS
// participant, Health, systemd notify) around four threads:
//   - the RT loop (control_rt::RtLoop::run): CAN + NMEA in, ControlStep, valve frames out;
//     mlockall + SCHED_FIFO when permitted (a warning when not);
//   - the operator thread (its own wait-set): OperatorCommand through the OperatorGate (one
//     pinned operator station, heartbeat seq + stamp, engage edges; docs/control.md "Operator
//     contract") to the loop's SpscQueue; it never waits behind tile decoding;
//   - the shell's wait-set thread: NominalPath and MapTile (control_rt::ReferenceReaders: bounded,
//     checked against the map mirror, paths handed to the loop through an SpscQueue) and Health;
//   - the publisher thread: VehicleState 100 Hz, ControlStatus 50 Hz and the Health counters
//     from the loop's Snapshot queue.
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "dozer/control/machine_model.hpp"
#include "dozer/control_rt/config.hpp"
#include "dozer/control_rt/design_reader.hpp"
#include "dozer/control_rt/operator_thread.hpp"
#include "dozer/control_rt/publisher.hpp"
#include "dozer/control_rt/reference_readers.hpp"
#include "dozer/control_rt/rt_loop.hpp"
#include "dozer/dds/endpoint.hpp"
#include "dozer/dds/profile.hpp"
#include "dozer/dds/time.hpp"
#include "dozer/service/machine.hpp"
#include "dozer/service/shell.hpp"
#include "dozer_msgs/msg/ControlStatusPubSubTypes.h"
#include "dozer_msgs/msg/VehicleStatePubSubTypes.h"

namespace {

namespace msg = dozer_msgs::msg;

using dozer::control_rt::ControlConfig;

class ControlApp {
 public:
  explicit ControlApp(dozer::service::Context<ControlConfig>& ctx)
      : cfg_(ctx.config),
        health_(ctx.health),
        supervisor_(ctx.supervisor),
        loop_(cfg_.rt, cfg_.control),
        vehicle_(ctx.participant, "rt/dozer/state/vehicle", "vehicle_state"),
        status_(ctx.participant, "rt/dozer/control/status", "control_status"),
        publisher_(loop_, vehicle_, status_, cfg_.rt.nmea,
                   [this] { health_guard_.set_trigger_value(true); }),
        operator_(ctx.participant, cfg_.control, dozer::dds::now_ns(), loop_.operator_queue()),
        references_(ctx.participant, cfg_.map_check, ctx.loop, loop_.path_queue(), publisher_),
        design_(ctx.participant, cfg_.design_check, ctx.loop, loop_.design_exchange(), references_.intake()) {
    ctx.loop.add(health_guard_, [this] { on_health(); });
    dozer::control_rt::log_transports(loop_, cfg_.rt, cfg_.control.period);
    // systemd's watchdog is fed only while the loop cycles (its cycle number, as the publisher
    // drains it, advances); an exception in any thread ends the process with exit 1.
    ctx.supervisor.watch("rt loop", publisher_.loop_cycle(), std::chrono::milliseconds(1000));
    publisher_thread_ = std::thread(
        [this] { supervisor_.guard("publisher thread", [this] { publisher_.run(stop_); }); });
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

  // Wait-set thread.
  void on_health() {
    health_guard_.set_trigger_value(false);
    dozer::control_rt::fill_health(publisher_.health(), references_.intake(),
                                   references_.queue_full(), health_);
    operator_.fill_health(health_);
    design_.fill_health(health_);
  }

  ControlConfig cfg_;
  dozer::service::HealthPublisher& health_;
  dozer::service::Supervisor& supervisor_;
  dozer::control_rt::RtLoop loop_;
  dozer::dds::Writer<msg::VehicleStatePubSubType> vehicle_;
  dozer::dds::Writer<msg::ControlStatusPubSubType> status_;
  eprosima::fastdds::dds::GuardCondition health_guard_;
  dozer::control_rt::StatusPublisher publisher_;
  dozer::control_rt::OperatorThread operator_;
  dozer::control_rt::ReferenceReaders references_;  // NominalPath and MapTile, wait-set thread
  dozer::control_rt::DesignReader design_;           // DesignSurface, wait-set thread
  std::atomic<bool> stop_{false};
  std::thread rt_thread_, publisher_thread_;
  dozer::rt::LoopStats stats_;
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
