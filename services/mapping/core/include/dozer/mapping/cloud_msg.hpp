// sensor_msgs::msg::PointCloud2 → the core's SoA cloud (CloudView), in frame s.
// Fields: x, y, z FLOAT32 (required); per-point time optional: "t" or "time" as FLOAT32 seconds
// since the stamp, or UINT32 nanoseconds since the stamp (Ouster style), or "timestamp" FLOAT64
// absolute seconds (converted to offsets). Little-endian only. Points keep the message order
// (scan order, which the outlier test relies on); NaN points are kept (the core counts them).
#pragma once

#include <string>
#include <vector>

#include "dozer/mapping/integrator.hpp"
#include "sensor_msgs/msg/PointCloud2.h"

namespace dozer::mapping {

struct CloudBuffer {
  double stamp = 0.0;  // [s] Unix seconds of the header stamp
  std::vector<float> x, y, z, t;
  std::vector<Prefilter> prefilter;  // empty unless an adapter (mapping_pcl) filled it
  CloudView view() const { return CloudView{stamp, x, y, z, t, prefilter}; }
};

// Fills `out` (reusing its capacity): a full copy as SoA. Returns an empty string, or why the
// message was refused (missing/mistyped field, big-endian, point_step/row_step/data size
// inconsistent).
std::string from_msg(const sensor_msgs::msg::PointCloud2& msg, CloudBuffer& out);

// The same cloud without copying it: `view`'s x, y, z (and t when FLOAT32) read msg.data() in
// place, strided by point_step, so `view` is valid while `msg` lives and is unchanged. What
// cannot be read in place goes through `scratch`: a UINT32 or FLOAT64 time field is converted
// into scratch.t (4 bytes a point), and a cloud whose rows are padded (row_step > width ·
// point_step with height > 1) is copied whole by from_msg. scratch.stamp is set either way,
// scratch.prefilter cleared; view.prefilter is empty. Refuses what from_msg refuses, with the
// same reasons.
std::string view_msg(const sensor_msgs::msg::PointCloud2& msg, CloudBuffer& scratch, CloudView& view);

}  // namespace dozer::mapping
