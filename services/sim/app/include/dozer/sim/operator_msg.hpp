// The simulated operator station's command as it goes on the wire: sim::OperatorEvent →
// dozer_msgs::msg::OperatorCommand (stamp = stamp_ns [ns Unix] of the change, seq = the event's).
// dozer-sim and the in-process closed loop then write it as the HMI's heartbeat: every change and
// every 0.1 s again, each time with their own seq + 1 and a new stamp (docs/control.md "Operator
// contract"); the closed loop hands it to dozer-control's OperatorGate.
#pragma once

#include <cstdint>

#include "dozer/sim/runner.hpp"
#include "dozer_msgs/msg/OperatorCommand.h"

namespace dozer::sim {

void to_msg(const OperatorEvent& e, std::int64_t stamp_ns, dozer_msgs::msg::OperatorCommand& msg);

}  // namespace dozer::sim
