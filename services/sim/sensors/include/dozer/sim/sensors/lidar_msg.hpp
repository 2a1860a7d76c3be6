// Packs a simulated lidar frame into sensor_msgs::msg::PointCloud2 (DESIGN §5, wire-compatible
// with ROS 2): fields x, y, z [m] in frame s, intensity [0, 1] and t [s] since header.stamp, all
// float32 little-endian, point_step 20 bytes, height 1 (unorganized). Separate library
// (dozer::sim_lidar_msg) so the sensor core stays free of DDS types.
#pragma once

#include <cstdint>
#include <string>

#include "dozer/sim/sensors/lidar.hpp"
#include "sensor_msgs/msg/PointCloud2.h"

namespace dozer::sim::sensors {

inline constexpr std::uint32_t kPointStep = 20;  // [byte] x, y, z, intensity, t

struct PackOptions {
  std::string frame_id = "lidar";
  // false: beams without a return are left out (is_dense = true); true: kept with NaN
  // coordinates, so width = beams per frame (is_dense = false).
  bool keep_no_return = false;
};

// stamp_ns: frame start as int64 nanoseconds since the Unix epoch (DESIGN §4). Reuses msg's
// buffers, so packing into the same message each frame does not allocate after the first.
void pack_point_cloud(const LidarFrame& frame, std::int64_t stamp_ns, const PackOptions& options,
                      sensor_msgs::msg::PointCloud2& msg);

}  // namespace dozer::sim::sensors
