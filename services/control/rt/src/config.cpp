#include "dozer/control_rt/config.hpp"

namespace dozer::control_rt {

void read(const config::Node& n, ControlConfig& c) {
  service::read_common(n, c);
  n.get("machine", c.machine, config::non_empty());
  n.get("machine_override", c.machine_override);
  n.get("control", c.control);
  n.get("rt", c.rt);
  n.get("map_check", c.map_check);
  n.get("design_check", c.design_check);
}

}  // namespace dozer::control_rt
