// dozer-control's non-real-time outputs: the publisher thread's work and the Health sample.
//   - StatusPublisher::run (its own thread): drains the RT loop's Snapshot queue, writes
//     VehicleState every 2nd cycle (100 Hz) and ControlStatus every 4th (50 Hz, with the
//     window's loop jitter and compute maxima), logs mode and NMEA link changes, keeps the loop
//     timing histograms, and every 0.5 s hands the newest snapshot to health() and calls
//     `health_due` (the service triggers its Health guard condition with it).
//   - fill_health: the Health state, fault list and counters from that view and the DDS-side
//     intake's counters (docs/operations.md lists every counter).
//   - prepare_rt_thread, log_transports, log_loop_stats: the shell's start-up and stop lines.
// None runs on the 5 ms loop (they allocate, log and lock).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>

#include "dozer/control_rt/dds_intake.hpp"
#include "dozer/control_rt/rt_loop.hpp"
#include "dozer/dds/endpoint.hpp"
#include "dozer/rt/stats.hpp"
#include "dozer/service/shell.hpp"
#include "dozer_msgs/msg/ControlStatusPubSubTypes.h"
#include "dozer_msgs/msg/VehicleStatePubSubTypes.h"

namespace dozer::control_rt {

// The newest cycle and the loop timing as Health reports them.
struct HealthView {
  Snapshot snapshot;
  double jitter_p99_us = 0.0, jitter_max_us = 0.0, compute_p99_us = 0.0, compute_max_us = 0.0;
};

class StatusPublisher {
 public:
  using VehicleWriter = dds::Writer<dozer_msgs::msg::VehicleStatePubSubType>;
  using StatusWriter = dds::Writer<dozer_msgs::msg::ControlStatusPubSubType>;
  // `nmea` names the NMEA transport in log lines.
  StatusPublisher(RtLoop& loop,
                  VehicleWriter& vehicle,
                  StatusWriter& status,
                  std::string nmea,
                  std::function<void()> health_due)
      : loop_(loop),
        vehicle_(vehicle),
        status_(status),
        nmea_(std::move(nmea)),
        health_due_(std::move(health_due)) {}

  // The publisher thread's body, until `stop`.
  void run(const std::atomic<bool>& stop);
  // The view last handed over (a copy, under the lock).
  HealthView health() const;
  // The newest RT loop cycle number the publisher took from the snapshot queue (any thread):
  // the evidence the shell's watchdog feeding needs (service::Supervisor::watch). It stops
  // advancing when the loop stops cycling (or this thread stops draining).
  const std::atomic<std::uint64_t>& loop_cycle() const { return loop_cycle_; }

 private:
  RtLoop& loop_;
  VehicleWriter& vehicle_;
  StatusWriter& status_;
  std::string nmea_;
  std::function<void()> health_due_;
  rt::DurationHistogram jitter_, compute_;  // publisher thread
  mutable std::mutex mutex_;
  HealthView view_;
  std::atomic<std::uint64_t> loop_cycle_{0};
};

const char* mode_name(std::uint8_t mode);

// Prepares the calling thread for the 5 ms loop as `rt` asks: mlockall, CPU pin, SCHED_FIFO,
// stack prefault. Logs each outcome; a refusal is a warning and the loop runs anyway. Only the
// calling thread is raised: the process starts SCHED_OTHER (the systemd unit sets no
// CPUSchedulingPolicy, only LimitRTPRIO; the shell drops an inherited real-time policy before
// any thread exists), so DDS, decoding and publishing threads run at normal priority.
void prepare_rt_thread(const RtConfig& rt);
// One log line each: the transports at start (NMEA peer or link state, period [s]); the loop's
// timing statistics at stop.
void log_transports(const RtLoop& loop, const RtConfig& rt, double period);
void log_loop_stats(const rt::LoopStats& stats);

// Health of dozer-control: state OK (OFF, STANDBY, AUTO) or ERROR (FAULT), the fault flags in
// words, and the counters of the RT loop (`view.snapshot.rx`), the DDS-side intake and the
// queues.
void fill_health(const HealthView& view,
                 const DdsIntake& dds,
                 std::uint64_t queue_full,
                 service::HealthPublisher& health);

}  // namespace dozer::control_rt
