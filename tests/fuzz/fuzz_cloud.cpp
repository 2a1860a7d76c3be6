// libFuzzer target: a sensor_msgs/PointCloud2 sample as it arrives from DDS (CDR bytes, decoded
// with the generated PubSubType) through dozer-mapping's cloud intake (cloud_msg from_msg).
// Property: a cloud taken has width · height points, each with a time when it has a time field;
// a refused one says why (the pipeline counts it as frames_refused).
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "cdr.hpp"
#include "dozer/mapping/cloud_msg.hpp"
#include "sensor_msgs/msg/PointCloud2PubSubTypes.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  sensor_msgs::msg::PointCloud2 msg;
  if (!dozer::fuzz::from_cdr<sensor_msgs::msg::PointCloud2PubSubType>({data, size}, msg)) return 0;
  dozer::mapping::CloudBuffer out;
  const std::string why = dozer::mapping::from_msg(msg, out);
  if (!why.empty()) return 0;
  const std::size_t n = static_cast<std::size_t>(msg.width()) * msg.height();
  if (out.x.size() != n || out.y.size() != n || out.z.size() != n) std::abort();
  if (!out.t.empty() && out.t.size() != n) std::abort();
  return 0;
}
