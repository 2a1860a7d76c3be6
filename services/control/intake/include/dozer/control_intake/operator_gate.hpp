// dozer::control_intake::OperatorGate — which OperatorCommand samples dozer-control believes
// (docs/control.md "Operator contract"). Not real-time: the operator's wait-set thread (or the
// in-process closed loop) calls it with each sample; the loop takes the resulting OperatorSample.
//
//   - One operator station at a time: the first writer whose command is accepted is pinned (its
//     DataWriter instance handle, `writer`); other writers' commands are rejected and counted,
//     except a disengage, which is honoured from any writer (the safe direction) without
//     arming anything. A new station takes over once the pinned one has had no command
//     accepted for `operator_takeover` [s] (it died, or it lost its link). This is not
//     authentication (issue 13: DDS Security): any program on the network may still pin
//     itself first, or take over when the real station is silent.
//   - Heartbeat: the pinned station's seq must increase with every command (repeat or step back:
//     rejected, counted); its stamp must not be ahead of the reader's clock by more than
//     `operator_future_tolerance` nor older than `operator_timeout` (rejected, counted). The
//     accepted command's stamp goes to the loop (OperatorInput::t_stamp), whose mode logic
//     leaves AUTO when it grows older than operator_timeout (FAULT_OPERATOR_LOST).
//   - Engage is an edge: commands stamped before the gate was made (`start_ns`: the service's
//     start; transient-local history of a previous run) are counted and ignored; the first
//     accepted command of a station never counts as an edge, only a false → true change
//     between two accepted commands of the same pinned station does
//     (OperatorInput::engage_edges).
// Stamps are wall clock [ns since the Unix epoch] (builtin_interfaces/Time); `t_now` is the
// loop's clock [s] at `now_ns`, so the stamp is handed on as a time on the loop's clock.
#pragma once

#include <cstdint>

#include "dozer/control/params.hpp"
#include "dozer/control_intake/node.hpp"
#include "dozer_msgs/msg/OperatorCommand.h"

namespace dozer::control_intake {

enum class OperatorVerdict : std::uint8_t {
  kAccepted = 0,        // the pinned station's command, now the loop's
  kForeignDisengage,    // another writer's disengage: honoured (engage off), nothing armed
  kHistory,             // stamped before the start: ignored
  kRejectedSeq,         // seq repeated or going backwards
  kRejectedFuture,      // stamped ahead of the clock beyond the tolerance
  kRejectedStale,       // stamped longer ago than operator_timeout
  kRejectedWriter,      // another writer while the pinned station is alive
};
const char* to_string(OperatorVerdict v);

struct OperatorGateCounters {
  std::uint64_t accepted = 0;
  std::uint64_t foreign_disengage = 0;
  std::uint64_t history = 0;
  std::uint64_t rejected_seq = 0;
  std::uint64_t rejected_stamp = 0;   // future or stale
  std::uint64_t rejected_writer = 0;
  std::uint64_t writer_changes = 0;   // a station pinned (the first one counts too)
  std::uint64_t engage_edges = 0;
};

class OperatorGate {
 public:
  // `start_ns`: the service's start [ns Unix]; params: c_Ld_default and the modes' operator_*.
  OperatorGate(const control::ControlParams& params, std::int64_t start_ns);

  // One sample from `writer` (any stable id of its DataWriter), received at `now_ns` [ns Unix],
  // which is `t_now` [s] on the loop's clock. The verdict; sample() is what the loop should
  // hold now (changed by kAccepted and kForeignDisengage only).
  OperatorVerdict on_command(const dozer_msgs::msg::OperatorCommand& msg,
                             std::uint64_t writer,
                             std::int64_t now_ns,
                             double t_now);
  const OperatorSample& sample() const { return sample_; }
  const OperatorGateCounters& counters() const { return counters_; }
  bool pinned() const { return pinned_; }
  std::uint64_t pinned_writer() const { return writer_; }

 private:
  control::ControlParams params_;
  std::int64_t start_ns_;
  OperatorSample sample_;
  OperatorGateCounters counters_;
  bool pinned_ = false;
  std::uint64_t writer_ = 0;
  std::int64_t last_accepted_ns_ = 0;  // [ns Unix] reception of the pinned station's newest command
  std::uint64_t last_seq_ = 0;
  bool last_engage_ = true;  // unknown counts as engaged: the first command is never an edge
};

}  // namespace dozer::control_intake
