// dozer-mapping's DDS wiring (DESIGN §5–6) around MappingPipeline:
//   in   rt/dozer/lidar/points   (PointCloud2, profile lidar_points: best effort)
//        rt/dozer/state/vehicle  (VehicleState, profile vehicle_state)
//   out  rt/dozer/map/tiles      (MapTile, profile map_tiles: only changed tiles, each with its
//                                 revision, every publish.tile_period; transient-local keep last 1
//                                 per key, so a late joiner gets the whole map)
//        rt/dozer/reference/nominal_path (NominalPath, profile nominal_path, every path.period)
//        Health counters and gauges through the shell's HealthPublisher.
// Threads: the shell's wait-set loop only takes samples — lidar frames into a bounded queue
// (intake.queue_depth, a full queue drops the oldest frame, counted), vehicle states into a
// pending list — and copies counters into Health when the worker signals. One worker thread
// converts, filters and integrates frames, publishes tiles and paths and writes the store, so a
// slow frame never blocks intake. The destructor stops the worker and writes the store.
#pragma once

#include <memory>

#include "dozer/mapping/service_config.hpp"

namespace dozer::mapping {

class MappingService {
 public:
  // Creates readers, writers and the store, reloads the stored map and starts the worker.
  // Throws config::Error-like std::runtime_error when the store folder cannot be created.
  explicit MappingService(service::Context<ServiceConfig>& ctx);
  ~MappingService();
  MappingService(const MappingService&) = delete;
  MappingService& operator=(const MappingService&) = delete;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dozer::mapping
