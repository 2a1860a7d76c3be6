// dozer-viz's config file (config/viz.yaml): the machine description and the bridge's rates.
#pragma once

#include <string>

#include "dozer/config/config.hpp"
#include "dozer/machine/machine_config.hpp"
#include "dozer/service/shell.hpp"

namespace dozer::viz {

struct VizParams {
  double tf_rate = 20.0;            // [Hz] rt/tf and the blade polygon
  double grid_period = 1.0;         // [s] the elevation grid
  double grid_half_size = 20.0;     // [m]
  double path_step = 0.25;          // [m]
  double diagnostics_period = 1.0;  // [s]
  double stale_after = 2.0;         // [s]
  std::string lidar_frame = "s";    // TF name of the lidar frame: the clouds' header.frame_id
};
void read(const config::Node& n, VizParams& p);

struct VizConfig : service::CommonConfig {
  std::string machine = "config/machine/dh13k.yaml";
  machine::Override machine_override;
  VizParams viz;
};
void read(const config::Node& n, VizConfig& c);

}  // namespace dozer::viz
