// dozer-mapping's DDS wiring (DESIGN §5–6) around MappingPipeline:
//   in   rt/dozer/lidar/points   (PointCloud2, profile lidar_points: best effort)
//        rt/dozer/state/vehicle  (VehicleState, profile vehicle_state)
//   out  rt/dozer/map/tiles      (MapTile, profile map_tiles: only changed tiles, each with its
//                                 revision, every publish.tile_period; transient-local keep last 1
//                                 per key, so a late joiner gets the whole in-memory map; tiles
//                                 evicted to the store are unregistered, see TilePublisher)
//        rt/dozer/reference/nominal_path (NominalPath, profile nominal_path, every path.period)
//        Health counters and gauges through the shell's HealthPublisher.
// Threads: the shell's wait-set loop only takes samples — lidar frames into a bounded queue
// (intake.queue_depth, a full queue drops the oldest frame, counted), vehicle states into a
// pending list — and copies counters into Health when the worker signals. One worker thread
// converts, filters and integrates frames, publishes tiles and paths and writes the store, so a
// slow frame never blocks intake; it also passes the vehicle states through the pose gate
// (MappingPipeline::offer_state). The worker runs under the shell's Supervisor: an exception
// ends the process with exit 1 (Health FAULT first), and the systemd watchdog is fed only while
// the worker comes round (service::Supervisor::watch, stall limit 1.5 s). The destructor stops
// the worker and writes the store (also after a worker failure).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "dozer/dds/endpoint.hpp"
#include "dozer/mapping/pipeline.hpp"
#include "dozer/mapping/service_config.hpp"
#include "dozer_msgs/msg/MapTilePubSubTypes.h"

namespace dozer::mapping {

struct TilePublishCounts {
  std::uint64_t written = 0;            // MapTile samples the writer took
  std::uint64_t write_failed = 0;       // samples the writer refused (offered again next cycle)
  std::uint64_t unregistered = 0;       // instances of evicted tiles unregistered
  std::uint64_t unregister_failed = 0;  // unregister_instance refused (retried next cycle)
  std::uint64_t cut_fill_written = 0;   // cut/fill tiles the cut/fill writer took
  std::uint64_t cut_fill_failed = 0;    // cut/fill tiles refused by the encoder or the writer
                                        // (not retried: the next change of the tile sends it)
};

// The tile side of rt/dozer/map/tiles for one writer (profile map_tiles). Each publish():
//  1. unregisters the instance of every tile the pipeline evicted to the store since the last
//     call (MappingPipeline::take_evicted; a refusal is retried next cycle unless the tile is
//     resident again). Unregister, not dispose: the tile still exists (in
//     the store), this writer only stops holding it, and Fast DDS frees the writer's instance once
//     the unregistration is acknowledged, and a reader's once it has taken the notification. The
//     constructor sets writer_data_lifecycle.autodispose_unregistered_instances = false (the
//     Fast DDS 2.9 XML has no element for it), so readers see NOT_ALIVE_NO_WRITERS, not DISPOSED.
//  2. writes every tile take_tiles hands out; a refused write is offered again next cycle.
// So the writer holds at most the resident tiles plus the unregistrations in flight, and a late
// joiner gets exactly the in-memory map; evicted tiles live in the store, not in DDS history.
// Not thread-safe: the service's worker thread calls it.
class TilePublisher {
 public:
  using Writer = dds::Writer<dozer_msgs::msg::MapTilePubSubType>;
  // Throws std::runtime_error when the writer refuses the lifecycle QoS change.
  explicit TilePublisher(Writer& writer);
  // With a design loaded: every tile written also goes out, as its cut/fill twin
  // (MappingPipeline::cut_fill_tile), on `cut_fill` (rt/dozer/map/cutfill, profile map_tiles),
  // and an evicted tile's instance is unregistered there too, so that writer holds at most the
  // resident tiles as well. Both must outlive this; null: no cut/fill (the default). Throws as
  // the constructor.
  void set_cut_fill(Writer* cut_fill, const design::DesignGrid* design);

  // One cycle (1. then 2. above); returns the tiles written.
  std::size_t publish(MappingPipeline& pipeline, const maptile::EncodeOptions& options);
  const TilePublishCounts& counts() const { return counts_; }

 private:
  Writer& writer_;
  Writer* cut_fill_ = nullptr;
  const design::DesignGrid* design_ = nullptr;
  dozer_msgs::msg::MapTile cut_fill_msg_;
  std::vector<TileKey> evicted_;
  std::vector<dozer_msgs::msg::MapTile> tiles_;
  dozer_msgs::msg::MapTile key_only_;
  TilePublishCounts counts_;
};

class MappingService {
 public:
  // Creates readers, writers and the store, reloads the stored map and starts the worker.
  // Throws config::Error (exit 2) when the store folder cannot be created or another process
  // holds its lock (one dozer-mapping per store).
  explicit MappingService(service::Context<ServiceConfig>& ctx);
  ~MappingService();
  MappingService(const MappingService&) = delete;
  MappingService& operator=(const MappingService&) = delete;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dozer::mapping
