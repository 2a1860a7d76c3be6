#include "dozer/control_rt/dds_intake.hpp"

namespace dozer::control_rt {

maptile::Result DdsIntake::on_tile(const dozer_msgs::msg::MapTile& msg) {
  ++counters_.tiles_received;
  maptile::Result r = mirror_.add(msg);
  if (!r) ++counters_.tiles_rejected;
  return r;
}

const PathBuffer& DdsIntake::on_path(const dozer_msgs::msg::NominalPath& msg,
                                     double t_fit,
                                     PathCheck* check) {
  ++counters_.paths;
  control_intake::to_buffer(msg, path_);
  path_.t_fit = t_fit;
  const PathCheck c = mirror_.check(path_);
  path_.rejected = !c.accepted;
  if (path_.rejected) ++counters_.paths_rejected;
  if (check != nullptr) *check = c;
  return path_;
}

}  // namespace dozer::control_rt
