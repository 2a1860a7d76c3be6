#include "dozer/mapping/machine_model.hpp"

namespace dozer::mapping {
namespace {

std::vector<Box> boxes_of(const std::vector<machine::Box>& in) {
  std::vector<Box> out;
  out.reserve(in.size());
  for (const machine::Box& b : in) out.push_back(Box{b.min, b.max});
  return out;
}

}  // namespace

void apply(const machine::MachineDescription& m, MappingParams& p) {
  p.mount = m.mounts.lidar;
  p.filter.boxes_V = boxes_of(m.self_filter.boxes_V);
  p.filter.boxes_E = boxes_of(m.self_filter.boxes_E);
}

}  // namespace dozer::mapping
