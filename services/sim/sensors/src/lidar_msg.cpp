#include "dozer/sim/sensors/lidar_msg.hpp"

#include <bit>
#include <cmath>
#include <cstring>

#include "sensor_msgs/msg/PointField.h"

namespace dozer::sim::sensors {

static_assert(std::endian::native == std::endian::little, "pack_point_cloud writes native floats as little-endian");

namespace {

void set_field(sensor_msgs::msg::PointField& f, const char* name, std::uint32_t offset) {
  f.name(name);
  f.offset(offset);
  f.datatype(sensor_msgs::msg::PointField_Constants::FLOAT32);
  f.count(1);
}

}  // namespace

void pack_point_cloud(const LidarFrame& frame, std::int64_t stamp_ns, const PackOptions& options,
                      sensor_msgs::msg::PointCloud2& msg) {
  // Floor division, so times before 1970 still get nanosec in [0, 1e9).
  std::int64_t sec = stamp_ns / 1'000'000'000;
  std::int64_t nsec = stamp_ns % 1'000'000'000;
  if (nsec < 0) {
    nsec += 1'000'000'000;
    --sec;
  }
  msg.header().stamp().sec(static_cast<std::int32_t>(sec));
  msg.header().stamp().nanosec(static_cast<std::uint32_t>(nsec));
  msg.header().frame_id(options.frame_id);

  auto& fields = msg.fields();
  fields.resize(5);
  set_field(fields[0], "x", 0);
  set_field(fields[1], "y", 4);
  set_field(fields[2], "z", 8);
  set_field(fields[3], "intensity", 12);
  set_field(fields[4], "t", 16);

  const std::size_t n = options.keep_no_return ? frame.points.size() : static_cast<std::size_t>(frame.returns);
  auto& data = msg.data();
  data.resize(n * kPointStep);
  std::size_t k = 0;
  for (const LidarPoint& p : frame.points) {
    if (p.label == LidarLabel::kNone && !options.keep_no_return) {
      continue;
    }
    if (k == n) {
      break;  // frame.returns was inconsistent with the labels; never write past the buffer
    }
    const float values[5] = {p.p_s.x(), p.p_s.y(), p.p_s.z(), p.intensity, p.t};
    std::memcpy(data.data() + k * kPointStep, values, kPointStep);
    ++k;
  }
  data.resize(k * kPointStep);
  msg.height(1);
  msg.width(static_cast<std::uint32_t>(k));
  msg.is_bigendian(false);
  msg.point_step(kPointStep);
  msg.row_step(static_cast<std::uint32_t>(k) * kPointStep);
  msg.is_dense(!options.keep_no_return || static_cast<int>(k) == frame.returns);
}

}  // namespace dozer::sim::sensors
