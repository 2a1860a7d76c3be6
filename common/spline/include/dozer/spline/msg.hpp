// Conversion between dozer::spline::PiecewiseCubic and the segments of
// dozer_msgs::msg::NominalPath (same knot and coefficient convention, see piecewise_cubic.hpp).
// Only the curve is converted; the path's start, heading, confidence etc. are the caller's.
#pragma once

#include "dozer/spline/piecewise_cubic.hpp"
#include "dozer_msgs/msg/NominalPath.h"

namespace dozer::spline {

// Writes segments and s_end into `msg` (allocates the sequence: not for a real-time path).
void to_msg(const PiecewiseCubic& curve, dozer_msgs::msg::NominalPath& msg);

// Reads segments and s_end; false (curve empty) when they do not form a valid curve
// (no segment, more than kMaxSegments, knots not increasing, non-finite values).
bool from_msg(const dozer_msgs::msg::NominalPath& msg, PiecewiseCubic& curve);

}  // namespace dozer::spline
