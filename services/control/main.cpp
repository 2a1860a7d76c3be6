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
#include <array>
#include <atomic>
#include <chrono>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "dozer/control/machine_model.hpp"
#include "dozer/control_intake/operator_gate.hpp"
#include "dozer/control_rt/config.hpp"
#include "dozer/control_rt/dds_intake.hpp"
#include "dozer/control_rt/publisher.hpp"
#include "dozer/control_rt/rt_loop.hpp"
#include "dozer/dds/endpoint.hpp"
#include "dozer/dds/profile.hpp"
#include "dozer/dds/time.hpp"
#include "dozer/dds/wait_loop.hpp"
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
using dozer::control_intake::OperatorVerdict;

// The writer's GUID folded to the 64-bit station id the OperatorGate pins (FNV-1a).
std::uint64_t station_id(const dozer::control_rt::WriterId& w) {
  std::uint64_t h = 1469598103934665603ULL;
  for (const std::uint8_t b : w.guid) h = (h ^ b) * 1099511628211ULL;
  return h;
}

class ControlApp {
 public:
  explicit ControlApp(dozer::service::Context<ControlConfig>& ctx)
      : cfg_(ctx.config),
        health_(ctx.health),
        supervisor_(ctx.supervisor),
        loop_(cfg_.rt, cfg_.control),
        dds_(cfg_.map_check, cfg_.control),
        gate_(cfg_.control, dozer::dds::now_ns()),
        vehicle_(ctx.participant, "rt/dozer/state/vehicle", "vehicle_state"),
        status_(ctx.participant, "rt/dozer/control/status", "control_status"),
        op_reader_(ctx.participant, "rt/dozer/operator/command", "operator_command"),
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
    op_loop_.add(op_reader_.condition(StatusMask::data_available()), [this] { on_operator(); });
    // Samples left over by the per-wake-up cap do not trigger the condition again: a tick takes them.
    op_loop_.every(std::chrono::milliseconds(50), [this] { on_operator(); });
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
      operator_thread_ =
          std::thread([this] { supervisor_.guard("operator thread", [this] { op_loop_.run(); }); });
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
    op_loop_.stop();
    if (operator_thread_.joinable()) operator_thread_.join();
    op_loop_.clear();
    if (rt_thread_.joinable()) rt_thread_.join();
    if (publisher_thread_.joinable()) publisher_thread_.join();
    dozer::control_rt::log_loop_stats(stats_);
  }

 private:
  void rt_main() {
    dozer::control_rt::prepare_rt_thread(cfg_.rt);
    stats_ = loop_.run(stop_);  // nothing below allocates, locks or logs until stop_
  }

  // Operator thread. The reader keeps one sample (KEEP_LAST 1, no key), so a wake-up takes at
  // most a handful; the cap bounds the work per wake-up whatever the QoS says.
  void on_operator() {
    constexpr int kMaxPerWake = 16;
    msg::OperatorCommand m;
    eprosima::fastdds::dds::SampleInfo info;
    for (int n = 0; n < kMaxPerWake && op_reader_.take(m, &info); ++n) {
      const std::int64_t now_ns = dozer::dds::now_ns();
      const double t_now = static_cast<double>(dozer::rt::monotonic_ns()) * 1e-9;
      const OperatorVerdict v = gate_.on_command(m, station_id(writer_id(info)), now_ns, t_now);
      publish_operator_counters();
      if (v != OperatorVerdict::kAccepted && v != OperatorVerdict::kForeignDisengage) {
        // Rejections are logged at the first and then every 100th, with the counts.
        if (rejections_logged_++ % 100 == 0) {
          const auto& c = gate_.counters();
          spdlog::warn("operator command seq {} rejected: {} (rejected so far: seq {}, stamp {}, writer {}, history {})",
                       m.seq(), dozer::control_intake::to_string(v), c.rejected_seq, c.rejected_stamp,
                       c.rejected_writer, c.history);
        }
        continue;
      }
      const dozer::control_intake::OperatorSample& o = gate_.sample();
      if (!loop_.operator_queue().try_push(o)) operator_queue_full_.fetch_add(1, std::memory_order_relaxed);
      // The HMI re-publishes its command at 10 Hz: log what changed only.
      if (!last_operator_ || last_operator_->op.engage != o.op.engage || last_operator_->op.c_Ld != o.op.c_Ld ||
          last_operator_->op.feedforward != o.op.feedforward ||
          last_operator_->op.engage_edges != o.op.engage_edges) {
        spdlog::info("operator: engage={} c_Ld={} feedforward={} (seq {}, engage edges {}{})", o.op.engage,
                     o.op.c_Ld, o.op.feedforward, o.seq, o.op.engage_edges,
                     v == OperatorVerdict::kForeignDisengage ? ", disengage from another writer" : "");
      }
      last_operator_ = o;
    }
  }
  void publish_operator_counters() {
    const auto& c = gate_.counters();
    op_counters_[0].store(c.accepted, std::memory_order_relaxed);
    op_counters_[1].store(c.rejected_seq, std::memory_order_relaxed);
    op_counters_[2].store(c.rejected_stamp, std::memory_order_relaxed);
    op_counters_[3].store(c.rejected_writer, std::memory_order_relaxed);
    op_counters_[4].store(c.history, std::memory_order_relaxed);
    op_counters_[5].store(c.foreign_disengage, std::memory_order_relaxed);
    op_counters_[6].store(c.writer_changes, std::memory_order_relaxed);
    op_counters_[7].store(c.engage_edges, std::memory_order_relaxed);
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
      const auto r = dds_.on_path(m, t_fit, now_ns, writer_id(info));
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
      const auto v = dds_.on_tile(m, dozer::dds::now_ns(), writer_id(info));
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

  static dozer::control_rt::WriterId writer_id(const eprosima::fastdds::dds::SampleInfo& info) {
    dozer::control_rt::WriterId w;
    for (std::size_t i = 0; i < w.guid.size(); ++i) w.guid[i] = info.publication_handle.value[i];
    return w;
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
    dozer::control_rt::fill_health(publisher_.health(), dds_,
                                   queue_full_ + operator_queue_full_.load(std::memory_order_relaxed), health_);
    static const char* kOperatorCounters[] = {"operator_accepted",        "operator_rejected_seq",
                                              "operator_rejected_stamp",  "operator_rejected_writer",
                                              "operator_history",         "operator_foreign_disengage",
                                              "operator_writer_changes",  "operator_engage_edges"};
    for (std::size_t k = 0; k < op_counters_.size(); ++k) {
      health_.set_counter(kOperatorCounters[k],
                          static_cast<std::int64_t>(op_counters_[k].load(std::memory_order_relaxed)));
    }
  }

  ControlConfig cfg_;
  dozer::service::HealthPublisher& health_;
  dozer::service::Supervisor& supervisor_;
  dozer::control_rt::RtLoop loop_;
  dozer::control_rt::DdsIntake dds_;  // wait-set thread only
  dozer::control_intake::OperatorGate gate_;  // operator thread only
  dozer::dds::WaitLoop op_loop_;             // the operator thread's wait-set
  dozer::dds::Writer<msg::VehicleStatePubSubType> vehicle_;
  dozer::dds::Writer<msg::ControlStatusPubSubType> status_;
  dozer::dds::Reader<msg::OperatorCommandPubSubType> op_reader_;
  std::optional<dozer::control_rt::OperatorSample> last_operator_;  // operator thread only
  std::uint64_t rejections_logged_ = 0;                             // operator thread only
  std::array<std::atomic<std::uint64_t>, 8> op_counters_{};         // operator → Health
  std::atomic<std::uint64_t> operator_queue_full_{0};
  dozer::dds::Reader<msg::NominalPathPubSubType> path_reader_;
  // The writers of tiles currently matched (Fast DDS's listener thread adds and removes them).
  class MatchedWriters : public eprosima::fastdds::dds::DataReaderListener {
   public:
    void on_subscription_matched(
        eprosima::fastdds::dds::DataReader*,
        const eprosima::fastdds::dds::SubscriptionMatchedStatus& s) override {
      dozer::control_rt::WriterId w;
      for (std::size_t i = 0; i < w.guid.size(); ++i)
        w.guid[i] = s.last_publication_handle.value[i];
      std::lock_guard lock(mutex_);
      if (s.current_count_change > 0) {
        writers_.push_back(w);
      } else if (s.current_count_change < 0) {
        writers_.erase(std::remove(writers_.begin(), writers_.end(), w), writers_.end());
      }
      spdlog::info("map tiles: writer {}matched ({} writers)",
                   s.current_count_change < 0 ? "un" : "", writers_.size());
    }
    bool alive(const dozer::control_rt::WriterId& w) const {
      std::lock_guard lock(mutex_);
      return std::find(writers_.begin(), writers_.end(), w) != writers_.end();
    }

   private:
    mutable std::mutex mutex_;
    std::vector<dozer::control_rt::WriterId> writers_;
  };
  MatchedWriters tile_writers_;  // before tile_reader_: outlives it
  dozer::dds::Reader<msg::MapTilePubSubType> tile_reader_;
  eprosima::fastdds::dds::GuardCondition more_tiles_;  // tile samples left after a wake-up's budget
  std::chrono::steady_clock::time_point last_tile_warn_{}, last_path_warn_{};  // wait-set thread
  eprosima::fastdds::dds::GuardCondition health_guard_;
  dozer::control_rt::StatusPublisher publisher_;
  std::atomic<bool> stop_{false};
  std::thread rt_thread_, publisher_thread_, operator_thread_;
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
