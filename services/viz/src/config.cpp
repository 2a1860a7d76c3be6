#include "dozer/viz/config.hpp"

namespace dozer::viz {

void read(const config::Node& n, VizParams& p) {
  n.get("tf_rate", p.tf_rate, config::Range{0.5, 200.0});
  n.get("grid_period", p.grid_period, config::Range{0.1, 60.0});
  n.get("grid_half_size", p.grid_half_size, config::Range{1.0, 200.0});
  n.get("path_step", p.path_step, config::Range{0.01, 10.0});
  n.get("diagnostics_period", p.diagnostics_period, config::Range{0.1, 60.0});
  n.get("stale_after", p.stale_after, config::Range{0.1, 600.0});
  n.get("lidar_frame", p.lidar_frame, config::non_empty());
}

void read(const config::Node& n, VizConfig& c) {
  service::read_common(n, c);
  n.get("machine", c.machine, config::non_empty());
  n.get("machine_override", c.machine_override);
  n.get("viz", c.viz);
}

}  // namespace dozer::viz
