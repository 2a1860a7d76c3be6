#include "dozer/control_rt/operator_thread.hpp"

#include <spdlog/spdlog.h>

#include "dozer/control_rt/writers.hpp"
#include "dozer/dds/time.hpp"
#include "dozer/rt/periodic.hpp"

namespace dozer::control_rt {

using control_intake::OperatorVerdict;

OperatorThread::OperatorThread(dds::Participant& participant,
                               const control::ControlParams& params,
                               std::int64_t start_ns,
                               Queue& queue)
    : reader_(participant, "rt/dozer/operator/command", "operator_command"),
      gate_(params, start_ns),
      queue_(queue) {
  using eprosima::fastdds::dds::StatusMask;
  loop_.add(reader_.condition(StatusMask::data_available()), [this] { on_samples(); });
  // Samples left over by the per-wake-up cap do not trigger the condition again: a tick takes them.
  loop_.every(std::chrono::milliseconds(50), [this] { on_samples(); });
}

OperatorThread::~OperatorThread() { stop(); }

void OperatorThread::start(service::Supervisor& supervisor) {
  thread_ = std::thread([this, &supervisor] { supervisor.guard("operator thread", [this] { loop_.run(); }); });
}

void OperatorThread::stop() {
  loop_.stop();
  if (thread_.joinable()) thread_.join();
  loop_.clear();
}

// The reader keeps one sample (KEEP_LAST 1, no key), so a wake-up takes at most a handful; the
// cap bounds the work per wake-up whatever the QoS says.
void OperatorThread::on_samples() {
  dozer_msgs::msg::OperatorCommand m;
  eprosima::fastdds::dds::SampleInfo info;
  for (int n = 0; n < kMaxPerWake && reader_.take(m, &info); ++n) {
    const std::int64_t now_ns = dds::now_ns();
    const double t_now = static_cast<double>(rt::monotonic_ns()) * 1e-9;
    const OperatorVerdict v = gate_.on_command(m, station_id(writer_id(info)), now_ns, t_now);
    publish_counters();
    if (v != OperatorVerdict::kAccepted && v != OperatorVerdict::kForeignDisengage) {
      // Rejections are logged at the first and then every 100th, with the counts.
      if (rejections_logged_++ % 100 == 0) {
        const auto& c = gate_.counters();
        spdlog::warn("operator command seq {} rejected: {} (rejected so far: seq {}, stamp {}, writer {}, history {})",
                     m.seq(), control_intake::to_string(v), c.rejected_seq, c.rejected_stamp, c.rejected_writer,
                     c.history);
      }
      continue;
    }
    const control_intake::OperatorSample& o = gate_.sample();
    if (!queue_.try_push(o)) queue_full_.fetch_add(1, std::memory_order_relaxed);
    // The HMI re-publishes its command at 10 Hz: log what changed only.
    if (!last_ || last_->op.engage != o.op.engage || last_->op.c_Ld != o.op.c_Ld ||
        last_->op.feedforward != o.op.feedforward || last_->op.engage_edges != o.op.engage_edges) {
      spdlog::info("operator: engage={} c_Ld={} feedforward={} (seq {}, engage edges {}{})", o.op.engage, o.op.c_Ld,
                   o.op.feedforward, o.seq, o.op.engage_edges,
                   v == OperatorVerdict::kForeignDisengage ? ", disengage from another writer" : "");
    }
    last_ = o;
  }
}

void OperatorThread::publish_counters() {
  const auto& c = gate_.counters();
  const std::uint64_t values[] = {c.accepted,          c.rejected_seq,   c.rejected_stamp, c.rejected_writer,
                                  c.history,           c.foreign_disengage, c.writer_changes, c.engage_edges};
  for (std::size_t k = 0; k < counters_.size(); ++k) counters_[k].store(values[k], std::memory_order_relaxed);
}

void OperatorThread::fill_health(service::HealthPublisher& health) const {
  static const char* const kNames[] = {"operator_accepted",       "operator_rejected_seq",
                                       "operator_rejected_stamp", "operator_rejected_writer",
                                       "operator_history",        "operator_foreign_disengage",
                                       "operator_writer_changes", "operator_engage_edges"};
  for (std::size_t k = 0; k < counters_.size(); ++k) {
    health.set_counter(kNames[k], static_cast<std::int64_t>(counters_[k].load(std::memory_order_relaxed)));
  }
  health.set_counter("operator_queue_full", static_cast<std::int64_t>(queue_full_.load(std::memory_order_relaxed)));
}

}  // namespace dozer::control_rt
