// The DDS side of dozer-control's inputs, without DDS endpoints: map tiles into the mirror,
// nominal paths checked against it (map_mirror.hpp). Operator commands have their own intake
// and thread (control_intake::OperatorGate). dozer-control's wait-set
// thread calls it with the samples its readers take; the in-process closed loop calls it with
// the messages dozer-mapping's pipeline produces, so both check every tile and path the same
// way. Not real-time: it decodes and allocates (never call it on the 5 ms thread). Frames and
// units: tiles and paths in I [m], fit times on the loop's clock [s]. Bad input is refused and
// counted, never thrown (only allocation failure throws).
#pragma once

#include <cstdint>

#include "dozer/control/params.hpp"
#include "dozer/control_intake/node.hpp"
#include "dozer/control_rt/map_mirror.hpp"
#include "dozer/maptile/codec.hpp"
#include "dozer_msgs/msg/MapTile.h"
#include "dozer_msgs/msg/NominalPath.h"

namespace dozer::control_rt {

struct DdsIntakeCounters {
  std::uint64_t tiles_received = 0;  // MapTile samples taken
  std::uint64_t tiles_rejected = 0;  // refused by the mirror (decode, epoch)
  std::uint64_t paths = 0;           // NominalPath samples taken
  std::uint64_t paths_rejected = 0;  // failed the map check
};

class DdsIntake {
 public:
  DdsIntake(const MapCheckParams& map_check, const control::ControlParams& params)
      : mirror_(map_check), params_(params) {}

  // A tile into the mirror; the decoder's verdict (a bad tile leaves the mirror as it was).
  maptile::Result on_tile(const dozer_msgs::msg::MapTile& msg);
  // A path as the loop takes it: converted, fit time `t_fit` [s] on the loop's clock, and
  // checked against the mirror (`check` gets the details). The buffer is valid until the next
  // call.
  const PathBuffer& on_path(const dozer_msgs::msg::NominalPath& msg,
                            double t_fit,
                            PathCheck* check = nullptr);
  // Drops mirrored tiles far from the machine at (x, y) [m] in I.
  void evict_far(double x, double y) { mirror_.evict_far(x, y); }

  const MapMirror& mirror() const { return mirror_; }
  const DdsIntakeCounters& counters() const { return counters_; }

 private:
  MapMirror mirror_;
  control::ControlParams params_;
  PathBuffer path_;
  DdsIntakeCounters counters_;
};

}  // namespace dozer::control_rt
