// libFuzzer target: dozer-mapping's DDS intake as the service runs it. The input is a stream of
// records (cdr.hpp records(): u16 length + bytes); a record whose first byte is even is a
// dozer_msgs/VehicleState, odd a sensor_msgs/PointCloud2, the rest of the record its CDR sample
// (decoded with the generated PubSubType). States go through the pose gate into the pose
// history (MappingPipeline::offer_state), clouds through the PCL intake into the map
// (MappingPipeline::integrate), then tiles are encoded as for publication (take_tiles).
// Receiver clock: 1.7e9 s Unix + 10 ms per record. Property: every state offered is counted
// under one verdict.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <numeric>
#include <vector>

#include "cdr.hpp"
#include "dozer/mapping/pipeline.hpp"
#include "dozer_msgs/msg/VehicleStatePubSubTypes.h"
#include "sensor_msgs/msg/PointCloud2PubSubTypes.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  using namespace dozer::mapping;
  static const MappingParams params{};
  MappingPipeline pipeline(params, FilterBackend::kPcl);
  double now = 1.7e9;
  std::uint64_t states = 0;
  for (const auto& r : dozer::fuzz::records(data, size, 32)) {
    now += 0.01;
    if (r.empty()) continue;
    const auto body = r.subspan(1);
    if (r[0] % 2 == 0) {
      dozer_msgs::msg::VehicleState s;
      if (!dozer::fuzz::from_cdr<dozer_msgs::msg::VehicleStatePubSubType>(body, s)) continue;
      (void)pipeline.offer_state(s, now);
      ++states;
    } else {
      sensor_msgs::msg::PointCloud2 c;
      if (!dozer::fuzz::from_cdr<sensor_msgs::msg::PointCloud2PubSubType>(body, c)) continue;
      (void)pipeline.integrate(c);
    }
  }
  const auto& counted = pipeline.counters().states;
  if (std::accumulate(counted.begin(), counted.end(), std::uint64_t{0}) != states) std::abort();
  std::vector<dozer_msgs::msg::MapTile> tiles;
  (void)pipeline.take_tiles(tiles);
  return 0;
}
