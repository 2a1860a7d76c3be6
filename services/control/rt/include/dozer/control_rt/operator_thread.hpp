// dozer-control's operator path on a thread of its own (docs/control.md "Operator contract"):
// OperatorCommand samples from the DDS reader through control_intake::OperatorGate (one pinned
// operator station, heartbeat seq + stamp, engage edges) into the RT loop's operator queue. Its
// own wait-set, so an operator's disengage never waits behind tile decoding; at most
// kMaxPerWake samples per wake-up plus a 50 ms tick for leftovers. Not real-time (it logs).
// Counters are read from any thread (Health).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <optional>
#include <thread>

#include "dozer/control_intake/operator_gate.hpp"
#include "dozer/dds/endpoint.hpp"
#include "dozer/dds/participant.hpp"
#include "dozer/dds/wait_loop.hpp"
#include "dozer/rt/spsc_queue.hpp"
#include "dozer/service/shell.hpp"
#include "dozer_msgs/msg/OperatorCommandPubSubTypes.h"

namespace dozer::control_rt {

class OperatorThread {
 public:
  static constexpr int kMaxPerWake = 16;
  using Queue = rt::SpscQueue<control_intake::OperatorSample, 8>;

  // `start_ns` [ns Unix]: the service's start (commands stamped before it are history).
  OperatorThread(dds::Participant& participant,
                 const control::ControlParams& params,
                 std::int64_t start_ns,
                 Queue& queue);
  ~OperatorThread();  // stop()
  OperatorThread(const OperatorThread&) = delete;
  OperatorThread& operator=(const OperatorThread&) = delete;

  // Starts the thread; an exception in it goes to `supervisor` (exit 1).
  void start(service::Supervisor& supervisor);
  void stop();
  // The gate's counters (operator_*) and the queue's overflows into Health.
  void fill_health(service::HealthPublisher& health) const;

 private:
  void on_samples();  // operator thread
  void publish_counters();

  dds::Reader<dozer_msgs::msg::OperatorCommandPubSubType> reader_;
  control_intake::OperatorGate gate_;  // operator thread only
  Queue& queue_;
  dds::WaitLoop loop_;
  std::thread thread_;
  std::optional<control_intake::OperatorSample> last_;  // operator thread only
  std::uint64_t rejections_logged_ = 0;                  // operator thread only
  std::array<std::atomic<std::uint64_t>, 8> counters_{};  // operator thread → Health
  std::atomic<std::uint64_t> queue_full_{0};
};

}  // namespace dozer::control_rt
