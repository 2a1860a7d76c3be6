// libFuzzer target: dozer-control's NominalPath intake (DdsIntake::on_path: stamp, shape and
// value bounds, conversion to the loop's buffer, the check against the map mirror) with one
// CDR NominalPath sample per input, decoded with the generated PubSubType. The mirror holds
// four plane tiles (tiles.hpp) from the pinned mapping writer; each sample comes once from that
// writer's participant and once from another. Property: every refused path is counted under
// one reason, a path handed to the loop evaluates to finite values over its whole range, and a
// foreign participant's path never reaches the loop.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "cdr.hpp"
#include "dozer/control_rt/dds_intake.hpp"
#include "dozer_msgs/msg/NominalPathPubSubTypes.h"
#include "tiles.hpp"

namespace {

using namespace dozer::control_rt;

DdsIntake& intake() {
  static DdsIntake* in = [] {
    auto* i = new DdsIntake(MapCheckParams{});
    i->set_machine(1.0, 5.0);
    for (int k = 0; k < 4; ++k) {
      if (!i->on_tile(dozer::fuzz::plane_tile(k % 2 - 1, k / 2 - 1), dozer::fuzz::kNow)) std::abort();
    }
    return i;
  }();
  return *in;
}

std::uint64_t rejected_sum(const DdsIntakeCounters& c) {
  return c.paths_rejected_stamp + c.paths_rejected_shape + c.paths_rejected_values +
         c.paths_rejected_far + c.paths_rejected_writer + c.paths_rejected_by_map;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  dozer_msgs::msg::NominalPath msg;
  if (!dozer::fuzz::from_cdr<dozer_msgs::msg::NominalPathPubSubType>({data, size}, msg)) return 0;
  DdsIntake& in = intake();
  WriterId mapping;  // the tiles' writer (all zero), its participant
  mapping.guid[15] = 7;
  WriterId foreign;
  foreign.guid[0] = 1;
  for (const bool from_mapping : {true, false}) {
    const PathResult r = in.on_path(msg, 100.0, dozer::fuzz::kNow, from_mapping ? mapping : foreign);
    if (r.path != nullptr && r.path->valid && !r.path->curve.empty()) {
      const auto& c = r.path->curve;
      const double s0 = c.s_begin(), s1 = c.s_end();
      for (int k = 0; k <= 16; ++k) {
        const double s = s0 + (s1 - s0) * k / 16.0;
        if (!std::isfinite(c.evaluate(s).z)) std::abort();
      }
    }
    if (!from_mapping && r.path != nullptr) std::abort();
  }
  const DdsIntakeCounters& c = in.counters();
  if (c.paths_rejected != rejected_sum(c)) std::abort();
  return 0;
}
