// The simulated operator station's command as it goes on the wire: sim::OperatorEvent →
// dozer_msgs::msg::OperatorCommand (stamp = stamp_ns [ns Unix] of the change). dozer-sim
// publishes it; the in-process closed loop hands it to dozer-control's DDS intake.
#pragma once

#include <cstdint>

#include "dozer/sim/runner.hpp"
#include "dozer_msgs/msg/OperatorCommand.h"

namespace dozer::sim {

void to_msg(const OperatorEvent& e, std::int64_t stamp_ns, dozer_msgs::msg::OperatorCommand& msg);

}  // namespace dozer::sim
