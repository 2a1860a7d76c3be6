// dozer-control's outputs on their way out, each step written once: ControlOutputs → Snapshot
// (the plain-data copy the RT thread hands to the publisher) → VehicleState and ControlStatus
// messages. dozer-control's publisher and the in-process closed loop both use these, so the
// mapper's vehicle states and the recorded status are the same fields either way.
// Quaternions: Snapshot (w, x, y, z); the IDL's geometry_msgs/Quaternion has named fields.
#pragma once

#include <cstdint>

#include "dozer/control/control_step.hpp"
#include "dozer/control_rt/rt_loop.hpp"
#include "dozer_msgs/msg/ControlStatus.h"
#include "dozer_msgs/msg/VehicleState.h"

namespace dozer::control_rt {

// The output fields of a snapshot (mode, status, vehicle state); cycle, clocks, timing and
// counters are the caller's.
void to_snapshot(const control::ControlOutputs& out, Snapshot& s);
// VehicleState stamped s.real_ns [ns Unix], frame "I".
void to_msg(const Snapshot& s, std::uint64_t seq, dozer_msgs::msg::VehicleState& msg);
// ControlStatus stamped s.real_ns; jitter/compute [ns] are the window maxima the publisher keeps.
void to_msg(const Snapshot& s,
            std::int64_t jitter_ns,
            std::int64_t compute_ns,
            dozer_msgs::msg::ControlStatus& msg);

}  // namespace dozer::control_rt
