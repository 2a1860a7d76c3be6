// dozer-mapping's whole config file (config/mapping.yaml): the shell's sections (dds, log,
// health), the machine description's file (`machine:`) and optional `machine_override:`, the
// core's `mapping:`, the service's own `store:`, `intake:` and `publish:`, and the design
// surface's `design:`.
#pragma once

#include <string>

#include "dozer/config/config.hpp"
#include "dozer/design/load.hpp"
#include "dozer/machine/machine_config.hpp"
#include "dozer/mapping/params.hpp"
#include "dozer/mapping/volumes.hpp"
#include "dozer/service/shell.hpp"

namespace dozer::mapping {

// Map persistence (services/mapping/store).
struct StoreParams {
  // Folder of the tile files. "" : $STATE_DIRECTORY/map when systemd set STATE_DIRECTORY
  // (StateDirectory= in the unit), else persistence is off. "off": always off.
  std::string directory;
  double period = 1.0;  // [s] changed tiles are written this often (and on shutdown): what a crash can lose
};

struct IntakeParams {
  std::string filter = "pcl";  // pcl: PCL CropBox/ConditionalRemoval; fast: the core's inline filters
  int queue_depth = 4;         // lidar frames waiting for the worker; a full queue drops the oldest
  double pose_wait = 0.2;      // [s] how long a frame waits for vehicle states covering it
  std::string frame_id = "s";  // PointCloud2 header.frame_id every cloud must carry (the lidar frame)
};

struct PublishParams {
  double tile_period = 0.5;  // [s] changed tiles are published this often (≥ 2 Hz, DESIGN §5)
  // Precision of the published tiles' variance (maptile v3): 8 or 16 log-scale codes per
  // octave, ≤ 4.4 % / 2.2 % in variance (2.2 % / 1.1 % in σ). The map store keeps 16.
  int variance_codes_per_octave = 8;
  double design_period = 5.0;  // [s] the design surface is re-published this often (docs/design.md)
};

struct ServiceConfig : service::CommonConfig {
  // The machine description (lidar mount, self-filter boxes): main.cpp loads it
  // (service::load_machine) and mapping::apply copies it into `mapping`.
  std::string machine = "config/machine/dh13k.yaml";
  machine::Override machine_override;  // the mapper's model ≠ the machine (studies)
  MappingParams mapping;
  StoreParams store;
  IntakeParams intake;
  PublishParams publish;
  design::DesignFileConfig design;  // `design:` the site's design surface (docs/design.md); frame.origin: the machine's
  SurveyParams survey;  // as-built surface and volumes per pass (docs/mapping.md "As-built")
};

void read(const config::Node& n, StoreParams& c);
void read(const config::Node& n, IntakeParams& c);
void read(const config::Node& n, PublishParams& c);
void read(const config::Node& n, AsBuiltParams& c);
void read(const config::Node& n, VolumeParams& c);
void read(const config::Node& n, SurveyParams& c);
void read(const config::Node& n, ServiceConfig& c);

// The store folder `c.directory` resolves to ("" when persistence is off); `state_directory`
// is $STATE_DIRECTORY (nullptr when unset).
std::string resolve_store_directory(const StoreParams& c, const char* state_directory);

}  // namespace dozer::mapping
