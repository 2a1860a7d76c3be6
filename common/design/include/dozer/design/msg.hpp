// A design TIN in I ↔ dozer_msgs::msg::DesignSurface (rt/dozer/design/surface; docs/design.md).
// The vertices travel as float offsets from `origin` (the plan centre of the TIN rounded to a
// metre): float precision is 61 µm at 1 km from it. Not real-time (allocates).
#pragma once

#include <cstdint>
#include <string>

#include "dozer/design/tin.hpp"
#include "dozer_msgs/msg/DesignSurface.h"

namespace dozer::design {

// Throws std::invalid_argument when the TIN has more vertices or faces than the type bounds
// (DesignSurface_Constants MAX_VERTICES, MAX_FACES), naming the counts. Leaves the header's
// stamp and seq to the caller.
void to_msg(const Tin& tin, std::uint64_t design_id, const std::string& source,
            dozer_msgs::msg::DesignSurface& out);
// The TIN the message carries (no checks: the receiver bounds the message first).
void from_msg(const dozer_msgs::msg::DesignSurface& msg, Tin& out);

}  // namespace dozer::design
