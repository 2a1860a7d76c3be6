#include "dozer/mapping/service.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <deque>
#include <limits>
#include <fastdds/dds/core/condition/GuardCondition.hpp>
#include <fastdds/dds/core/status/StatusMask.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <mutex>
#include <thread>

#include "dozer/dds/endpoint.hpp"
#include "dozer/config/config.hpp"
#include "dozer/mapping/design_publisher.hpp"
#include "dozer/dds/time.hpp"
#include "dozer/log/rate_limit.hpp"
#include "dozer/rt/usage.hpp"
#include "dozer/mapping/path_schedule.hpp"
#include "dozer_msgs/msg/HealthPubSubTypes.h"
#include "dozer_msgs/msg/NominalPathPubSubTypes.h"
#include "dozer_msgs/msg/VehicleStatePubSubTypes.h"
#include "sensor_msgs/msg/PointCloud2PubSubTypes.h"

namespace dozer::mapping {

using eprosima::fastdds::dds::StatusMask;
using SteadyClock = std::chrono::steady_clock;

namespace {

// What the worker reports to the loop thread for Health (copied under the mutex).
struct Snapshot {
  PipelineCounters pipeline;
  StoreCounters store;
  std::uint64_t frames_in = 0;
  std::uint64_t frames_dropped = 0;
  std::uint64_t states_in = 0;
  TilePublishCounts tiles;
  std::size_t tiles_published = 0;  // tiles in the writer's published set
  std::size_t queued = 0;
  double frame_ms = 0.0;
  double frame_ms_max = 0.0;
  // Load over the last kLoadWindow (−1 before the first window ends).
  double cpu_pct = -1.0;            // [% of one core] the whole process
  double worker_cpu_pct = -1.0;     // [% of one core] the worker thread (intake, map, tiles, path, store)
  double cpu_ms_per_data_s = -1.0;  // [ms] worker CPU per second of lidar data integrated
  double frame_to_tile_ms = -1.0;   // [ms] newest tile batch: its oldest frame's end → the write
  double frame_to_tile_ms_max = -1.0;
  double rss_mib = 0.0;             // [MiB] resident set now
  double path_age_s = -1.0;  // [s] since the last valid path, −1 before any
  bool have_input = false;
  bool path_ok = false;
  std::string path_reason;
  std::uint64_t evict_failed = 0;  // evictions held back because the store could not save
  bool store_failing = false;      // the newest store write failed
  std::string store_error;         // its reason
};

// The worker must come round at least this often (it wakes every 200 ms for its report), else
// the shell stops feeding systemd's watchdog (a store flush of every resident tile with an fsync
// each is the slowest step).
constexpr std::chrono::milliseconds kWorkerStall{1500};

// The window over which the load gauges (cpu_pct, worker_cpu_pct, cpu_ms_per_data_s) are taken.
constexpr std::chrono::seconds kLoadWindow{2};

std::chrono::steady_clock::duration seconds(double s) {
  return std::chrono::duration_cast<SteadyClock::duration>(std::chrono::duration<double>(s));
}

}  // namespace

struct MappingService::Impl {
  ServiceConfig cfg;
  service::HealthPublisher& health;
  std::unique_ptr<FileTileStore> store;
  MappingPipeline pipeline;
  dds::Reader<sensor_msgs::msg::PointCloud2PubSubType> lidar_reader;
  dds::Reader<dozer_msgs::msg::VehicleStatePubSubType> state_reader;
  dds::Writer<dozer_msgs::msg::MapTilePubSubType> tile_writer;
  dds::Writer<dozer_msgs::msg::NominalPathPubSubType> path_writer;
  TilePublisher tile_publisher;
  std::unique_ptr<DesignPublisher> design;  // design.file set: the design surface (docs/design.md)
  // With a design: the design rasterised at the map's resolution and the writer of the cut/fill
  // tiles (rt/dozer/map/cutfill, docs/design.md "Cut/fill").
  design::DesignGrid design_grid;
  std::unique_ptr<TilePublisher::Writer> cut_fill_writer;
  eprosima::fastdds::dds::GuardCondition report;

  std::mutex mutex;  // guards everything below up to `snapshot`
  std::condition_variable wake;
  std::deque<std::unique_ptr<sensor_msgs::msg::PointCloud2>> queue;
  std::vector<std::unique_ptr<sensor_msgs::msg::PointCloud2>> spare;
  std::vector<dozer_msgs::msg::VehicleState> pending_states;
  bool stopping = false;
  Snapshot snapshot;

  service::Supervisor& supervisor;
  // Fault injection for the fault matrix (docs/mapping.md "Failures and restarts"): with
  // DOZER_FAULT_INJECT=mapping_worker_throw_after_frames=N in the environment the worker throws
  // after N integrated frames, as any unforeseen exception would; with
  // mapping_worker_stall_after_frames=N it stops coming round (it only waits for the stop), as a
  // hung worker would. Off (0) unless set; a warning at start says when one is armed.
  std::uint64_t throw_after_frames = 0;
  std::uint64_t stall_after_frames = 0;
  std::atomic<std::uint64_t> worker_progress{0};  // worker loop turns (the watchdog's evidence)
  std::thread worker;

  // The design grid for the cut/fill layer: the map's resolution, coarser only when the design
  // would need more than GridParams::max_nodes nodes (a design of more than ~400 m × 400 m).
  void build_cut_fill(service::Context<ServiceConfig>& ctx) {
    design::GridParams gp;
    gp.resolution = cfg.mapping.grid.resolution;
    const design::Bounds b = design::bounds(design->tin());
    const double area = std::max(0.0, b.x_max - b.x_min + 2.0 * gp.resolution) *
                        std::max(0.0, b.y_max - b.y_min + 2.0 * gp.resolution);
    gp.resolution = std::max(gp.resolution, std::sqrt(area / (0.9 * static_cast<double>(gp.max_nodes))));
    try {
      design_grid.build(design->tin(), gp, design->design_id());
    } catch (const std::invalid_argument& e) {
      throw config::Error(ctx.config_path, 0, 0, "design.file", "design.file = " + cfg.design.file + ": " + e.what());
    }
    cut_fill_writer = std::make_unique<TilePublisher::Writer>(ctx.participant, "rt/dozer/map/cutfill", "map_tiles");
    tile_publisher.set_cut_fill(cut_fill_writer.get(), &design_grid);
    spdlog::info("design: cut/fill tiles on rt/dozer/map/cutfill (design grid {:.2f} m, {} nodes inside)",
                 design_grid.resolution(), design_grid.nodes_inside());
  }

  Impl(service::Context<ServiceConfig>& ctx, std::unique_ptr<FileTileStore> s)
      : cfg(ctx.config),
        health(ctx.health),
        store(std::move(s)),
        pipeline(cfg.mapping, cfg.intake.filter == "fast" ? FilterBackend::kFast : FilterBackend::kPcl, store.get()),
        lidar_reader(ctx.participant, "rt/dozer/lidar/points", "lidar_points"),
        state_reader(ctx.participant, "rt/dozer/state/vehicle", "vehicle_state"),
        tile_writer(ctx.participant, "rt/dozer/map/tiles", "map_tiles"),
        path_writer(ctx.participant, "rt/dozer/reference/nominal_path", "nominal_path"),
        tile_publisher(tile_writer),
        supervisor(ctx.supervisor) {
    pipeline.set_lidar_frame(cfg.intake.frame_id);
    if (!cfg.design.file.empty()) {
      design = std::make_unique<DesignPublisher>(ctx.participant, cfg.design, ctx.config_path);
      build_cut_fill(ctx);
    }
    if (const char* f = std::getenv("DOZER_FAULT_INJECT"); f != nullptr && *f != '\0') {
      const std::string v = f;
      const std::string key = "mapping_worker_throw_after_frames=";
      const std::string stall = "mapping_worker_stall_after_frames=";
      if (v.rfind(key, 0) == 0) throw_after_frames = std::strtoull(v.c_str() + key.size(), nullptr, 10);
      if (v.rfind(stall, 0) == 0) stall_after_frames = std::strtoull(v.c_str() + stall.size(), nullptr, 10);
      if (throw_after_frames > 0) {
        spdlog::warn("DOZER_FAULT_INJECT: the mapping worker throws after {} frames", throw_after_frames);
      } else if (stall_after_frames > 0) {
        spdlog::warn("DOZER_FAULT_INJECT: the mapping worker stalls after {} frames", stall_after_frames);
      } else {
        spdlog::warn("DOZER_FAULT_INJECT={}: not understood, ignored", v);
      }
    }
  }

  // Loop thread: lidar frames into the bounded queue.
  void on_lidar() {
    for (;;) {
      std::unique_ptr<sensor_msgs::msg::PointCloud2> msg;
      {
        std::lock_guard lock(mutex);
        if (!spare.empty()) {
          msg = std::move(spare.back());
          spare.pop_back();
        }
      }
      if (!msg) msg = std::make_unique<sensor_msgs::msg::PointCloud2>();
      if (!lidar_reader.take(*msg)) {
        std::lock_guard lock(mutex);
        spare.push_back(std::move(msg));
        break;
      }
      std::lock_guard lock(mutex);
      ++snapshot.frames_in;
      if (queue.size() >= static_cast<std::size_t>(cfg.intake.queue_depth)) {
        spare.push_back(std::move(queue.front()));
        queue.pop_front();
        ++snapshot.frames_dropped;
      }
      queue.push_back(std::move(msg));
      wake.notify_one();
    }
  }

  // Loop thread: vehicle states into the pending list (the worker gates them).
  void on_state() {
    dozer_msgs::msg::VehicleState m;
    std::vector<dozer_msgs::msg::VehicleState> got;
    while (state_reader.take(m)) got.push_back(m);
    if (got.empty()) return;
    std::lock_guard lock(mutex);
    snapshot.states_in += got.size();
    pending_states.insert(pending_states.end(), got.begin(), got.end());
    wake.notify_one();
  }

  // Loop thread: Health from the worker's snapshot.
  void on_report() {
    report.set_trigger_value(false);
    Snapshot s;
    {
      std::lock_guard lock(mutex);
      s = snapshot;
      s.queued = queue.size();
    }
    const PointCounters& p = s.pipeline.points;
    health.set_counter("frames_in", static_cast<std::int64_t>(s.frames_in));
    health.set_counter("frames_dropped", static_cast<std::int64_t>(s.frames_dropped));
    health.set_counter("frames_integrated", static_cast<std::int64_t>(s.pipeline.frames));
    health.set_counter("frames_refused", static_cast<std::int64_t>(s.pipeline.frames_refused));
    health.set_counter("frames_refused_frame_id", static_cast<std::int64_t>(s.pipeline.frames_refused_frame_id));
    health.set_counter("states_in", static_cast<std::int64_t>(s.states_in));
    health.set_counter("points_in", static_cast<std::int64_t>(p.in));
    health.set_counter("rejected_not_finite", static_cast<std::int64_t>(p.not_finite));
    health.set_counter("rejected_range", static_cast<std::int64_t>(p.range));
    health.set_counter("rejected_self", static_cast<std::int64_t>(p.self));
    health.set_counter("rejected_outlier", static_cast<std::int64_t>(p.outlier));
    health.set_counter("rejected_gated", static_cast<std::int64_t>(p.gated));
    health.set_counter("rejected_variance", static_cast<std::int64_t>(p.variance));
    health.set_counter("rejected_no_pose", static_cast<std::int64_t>(p.no_pose));
    health.set_counter("rejected_no_tile", static_cast<std::int64_t>(p.no_tile));
    health.set_counter("obstacle_points", static_cast<std::int64_t>(p.obstacle));
    health.set_counter("cells_updated", static_cast<std::int64_t>(p.fused));
    health.set_counter("tiles_sent", static_cast<std::int64_t>(s.pipeline.tiles_sent));
    health.set_counter("tiles_write_failed", static_cast<std::int64_t>(s.tiles.write_failed));
    health.set_counter("tiles_unregistered", static_cast<std::int64_t>(s.tiles.unregistered));
    health.set_counter("tiles_unregister_failed", static_cast<std::int64_t>(s.tiles.unregister_failed));
    health.set_counter("paths_sent", static_cast<std::int64_t>(s.pipeline.paths));
    if (design) {
      health.set_counter("cut_fill_sent", static_cast<std::int64_t>(s.tiles.cut_fill_written));
      health.set_counter("cut_fill_failed", static_cast<std::int64_t>(s.tiles.cut_fill_failed));
      health.set_counter("designs_sent", static_cast<std::int64_t>(design->published()));
      health.set_counter("designs_write_failed", static_cast<std::int64_t>(design->write_failed()));
    }
    health.set_counter("paths_invalid", static_cast<std::int64_t>(s.pipeline.paths_invalid));
    health.set_counter("paths_confirmed", static_cast<std::int64_t>(s.pipeline.paths_confirmed));
    health.set_counter("store_written", static_cast<std::int64_t>(s.store.written));
    health.set_counter("store_loaded", static_cast<std::int64_t>(s.store.loaded));
    health.set_counter("store_rejected", static_cast<std::int64_t>(s.store.rejected));
    health.set_counter("store_write_failed", static_cast<std::int64_t>(s.store.write_failed));
    health.set_counter("store_pruned", static_cast<std::int64_t>(s.store.pruned));
    health.set_counter("tiles_evict_failed", static_cast<std::int64_t>(s.evict_failed));
    const auto& st = s.pipeline.states;
    health.set_counter("states_used", static_cast<std::int64_t>(st[static_cast<std::size_t>(PoseVerdict::kOk)]));
    health.set_counter("states_not_localized",
                       static_cast<std::int64_t>(st[static_cast<std::size_t>(PoseVerdict::kNotLocalized)]));
    health.set_counter("states_invalid", static_cast<std::int64_t>(st[static_cast<std::size_t>(PoseVerdict::kInvalid)]));
    health.set_counter("states_covariance",
                       static_cast<std::int64_t>(st[static_cast<std::size_t>(PoseVerdict::kCovariance)]));
    health.set_counter("states_future", static_cast<std::int64_t>(st[static_cast<std::size_t>(PoseVerdict::kFuture)]));
    health.set_counter("pose_history_resets", static_cast<std::int64_t>(s.pipeline.history_resets));
    health.set_counter("states_out_of_order",
                       static_cast<std::int64_t>(st[static_cast<std::size_t>(PoseVerdict::kOutOfOrder)]));
    health.set_gauge("path_age_s", s.path_age_s);
    health.set_gauge("frame_ms", s.frame_ms);
    health.set_gauge("frame_ms_max", s.frame_ms_max);
    health.set_gauge("cpu_pct", s.cpu_pct);
    health.set_gauge("worker_cpu_pct", s.worker_cpu_pct);
    health.set_gauge("cpu_ms_per_data_s", s.cpu_ms_per_data_s);
    health.set_gauge("frame_to_tile_ms", s.frame_to_tile_ms);
    health.set_gauge("frame_to_tile_ms_max", s.frame_to_tile_ms_max);
    health.set_gauge("rss_mib", s.rss_mib);
    health.set_gauge("queue", static_cast<double>(s.queued));
    health.set_gauge("tiles_published", static_cast<double>(s.tiles_published));
    // No input yet is waiting, not a fault; with input, no path is. A failing store write is
    // degraded too: the map stays in memory, but a crash now would lose it.
    std::vector<std::string> faults;
    if (s.have_input && !s.path_ok) faults.push_back("no nominal path: " + s.path_reason);
    if (s.store_failing) {
      faults.push_back("map store: writes failing (" + std::to_string(s.store.write_failed) + "): " + s.store_error);
    }
    health.set_state(faults.empty() ? dozer_msgs::msg::Health_Constants::OK : dozer_msgs::msg::Health_Constants::DEGRADED);
    health.set_faults(std::move(faults));
  }

  void run_worker() {
    auto next_tiles = SteadyClock::now();
    // The path follows the frame that makes it due (PathSchedule), timers only while no frame
    // comes; the schedule's clock is the worker's steady clock in seconds.
    const auto t_start = next_tiles;
    const auto steady_s = [&](SteadyClock::time_point t) { return std::chrono::duration<double>(t - t_start).count(); };
    PathSchedule schedule(cfg.mapping.path.period);
    schedule.fitted(0.0, -std::numeric_limits<double>::infinity());  // the first timer fit after one period
    auto next_store = next_tiles + seconds(cfg.store.period);
    auto next_report = next_tiles;
    auto next_design = next_tiles;
    SteadyClock::time_point last_valid_path{};
    bool any_valid_path = false;
    dozer_msgs::msg::NominalPath path_msg;
    std::unique_ptr<sensor_msgs::msg::PointCloud2> frame;
    SteadyClock::time_point frame_since{};
    std::uint64_t failed_logged = 0;
    bool failure_reported = false;
    std::uint64_t rejected_pruned = store ? store->counters().rejected : 0;
    std::vector<dozer_msgs::msg::VehicleState> states;
    log::RateLimit refused_warn;  // one line a second at most; Health counts them all
    // Load: CPU of the process and of this thread over kLoadWindow, and the lidar data time
    // (newest integrated stamp) it covered; the oldest frame not yet in a published tile batch.
    auto load_t0 = SteadyClock::now();
    double worker_cpu0 = rt::thread_cpu_seconds();
    double process_cpu0 = rt::process_cpu_seconds();
    double data0 = 0.0;
    double oldest_unpublished_end = -1.0;  // [s] Unix time a frame was complete; −1: none
    for (;;) {
      worker_progress.fetch_add(1, std::memory_order_relaxed);
      states.clear();
      {
        std::unique_lock lock(mutex);
        const auto next_path = t_start + std::chrono::duration_cast<SteadyClock::duration>(
                                             std::chrono::duration<double>(schedule.timer_deadline()));
        const auto deadline = std::min({next_tiles, next_path, next_store, next_report,
                                        design ? next_design : SteadyClock::time_point::max()});
        wake.wait_until(lock, frame ? std::min(deadline, SteadyClock::now() + std::chrono::milliseconds(10)) : deadline,
                        [&] { return stopping || (!frame && !queue.empty()) || !pending_states.empty(); });
        if (stopping) break;
        states.swap(pending_states);
        if (!frame && !queue.empty()) {
          frame = std::move(queue.front());
          queue.pop_front();
          frame_since = SteadyClock::now();
        }
      }
      if (!states.empty()) {
        const double now_s = static_cast<double>(dds::now_ns()) * 1e-9;
        for (const auto& s : states) pipeline.offer_state(s, now_s);
      }

      bool integrated = false;
      if (frame) {
        // Wait (bounded) until the vehicle states cover the frame's end.
        const double stamp = dds::to_seconds(frame->header().stamp());
        if (pipeline.covers(stamp) || SteadyClock::now() - frame_since >= seconds(cfg.intake.pose_wait)) {
          const auto t0 = SteadyClock::now();
          const std::uint64_t fused0 = pipeline.counters().points.fused;
          const std::uint64_t frames_before = pipeline.counters().frames;
          const std::string why = pipeline.integrate(*frame);
          integrated = pipeline.counters().frames > frames_before;  // placed (a pose covered it)
          const double ms = std::chrono::duration<double, std::milli>(SteadyClock::now() - t0).count();
          if (!why.empty()) {
            refused_warn.warn("lidar frame refused: {} [{} refused so far]", why,
                              pipeline.counters().frames_refused);
          }
          if (throw_after_frames > 0 && pipeline.counters().frames >= throw_after_frames) {
            throw std::runtime_error("injected fault (DOZER_FAULT_INJECT) after " +
                                     std::to_string(pipeline.counters().frames) + " frames");
          }
          if (stall_after_frames > 0 && pipeline.counters().frames >= stall_after_frames) {
            spdlog::warn("DOZER_FAULT_INJECT: the mapping worker stalls now");
            std::unique_lock lock(mutex);
            wake.wait(lock, [&] { return stopping; });
            return;
          }
          // Only a frame that changed the map waits for a tile batch (not one without a pose yet).
          if (integrated && oldest_unpublished_end < 0.0 && pipeline.counters().points.fused > fused0) {
            oldest_unpublished_end = stamp + pipeline.frame_span_max();
          }
          std::lock_guard lock(mutex);
          snapshot.frame_ms = ms;
          snapshot.frame_ms_max = std::max(snapshot.frame_ms_max, ms);
          snapshot.have_input = snapshot.have_input || pipeline.counters().frames > 0;
          spare.push_back(std::move(frame));
        }
      }

      // The path first: it follows the frame that made it due (PathSchedule) before the tiles
      // are encoded (milliseconds). The obstacle verdict for the corridor changed with this
      // frame: the path (which carries it to control) goes out at once (docs/mapping.md).
      const auto now = SteadyClock::now();
      const bool frame_due = integrated && schedule.due_after_frame(pipeline.counters().newest_lidar_stamp);
      if (frame_due || schedule.due_on_timer(steady_s(now)) || (integrated && pipeline.obstacle_changed())) {
        schedule.fitted(steady_s(now), pipeline.counters().frames > 0 ? pipeline.counters().newest_lidar_stamp
                                                                      : -std::numeric_limits<double>::infinity());
        // No fit before the first frame, as in the in-process loop: it would not be published
        // but would take a sequence number and count in paths_sent.
        if (const NominalPath* p = pipeline.counters().frames > 0 ? pipeline.fit_path() : nullptr; p != nullptr) {
          pipeline.to_msg(*p, path_msg);
          path_writer.write(path_msg);
          if (p->valid) {
            last_valid_path = now;
            any_valid_path = true;
          }
          std::lock_guard lock(mutex);
          snapshot.path_ok = p->valid;
          snapshot.path_reason = p->valid ? "" : p->invalid_reason;
        } else {
          std::lock_guard lock(mutex);
          snapshot.path_ok = false;
          snapshot.path_reason = "no vehicle state or lidar frame yet";
        }
      }
      if (now >= next_tiles) {
        maptile::EncodeOptions encode_options;
        encode_options.var_codes_per_octave = static_cast<std::uint8_t>(cfg.publish.variance_codes_per_octave);
        // Evicted tiles leave the writer, changed ones are written (keyed: the writer keeps the
        // newest per tile for late joiners). A refusal is counted and logged, not silent.
        const TilePublishCounts before = tile_publisher.counts();
        const std::size_t written = tile_publisher.publish(pipeline, encode_options);
        const TilePublishCounts& c = tile_publisher.counts();
        if (c.write_failed > before.write_failed) {
          spdlog::warn("{} of {} map tiles refused by the DDS writer", c.write_failed - before.write_failed,
                       written + (c.write_failed - before.write_failed));
        }
        if (c.unregister_failed > before.unregister_failed) {
          spdlog::warn("{} evicted map tiles not unregistered by the DDS writer",
                       c.unregister_failed - before.unregister_failed);
        }
        const double latency_ms =
            written > 0 && oldest_unpublished_end >= 0.0
                ? 1e3 * (static_cast<double>(dds::now_ns()) * 1e-9 - oldest_unpublished_end)
                : -1.0;
        if (written > 0) oldest_unpublished_end = -1.0;
        {
          std::lock_guard lock(mutex);
          snapshot.tiles = c;
          snapshot.tiles_published = pipeline.published_tiles();
          if (latency_ms >= 0.0) {
            snapshot.frame_to_tile_ms = latency_ms;
            snapshot.frame_to_tile_ms_max = std::max(snapshot.frame_to_tile_ms_max, latency_ms);
          }
        }
        next_tiles = now + seconds(cfg.publish.tile_period);
      }
      if (design && now >= next_design) {
        next_design = now + seconds(cfg.publish.design_period);
        if (!design->publish()) spdlog::warn("design surface refused by the DDS writer");
      }
      if (now >= next_store) {
        next_store = now + seconds(cfg.store.period);
        pipeline.persist();
        // Failures logged once per store period while they last, recovery once.
        if (store && store->counters().write_failed > failed_logged) {
          spdlog::warn("map store: {} tile writes failed so far, last: {}; unsaved tiles stay in memory",
                       store->counters().write_failed, store->last_write_error());
          failed_logged = store->counters().write_failed;
          failure_reported = true;
        } else if (store && failure_reported && !store->failing()) {
          spdlog::info("map store: writes succeed again");
          failure_reported = false;
        }
        if (store && store->counters().rejected > rejected_pruned) {
          store->prune();
          rejected_pruned = store->counters().rejected;
        }
        if (store && store->counters().rejected > 0) {
          static std::uint64_t logged = 0;
          if (store->counters().rejected > logged) {
            logged = store->counters().rejected;
            spdlog::warn("map store: rejected {}", store->last_rejection());
          }
        }
      }
      if (now >= next_report) {
        next_report = now + std::chrono::milliseconds(200);
        const double wall = std::chrono::duration<double>(now - load_t0).count();
        const bool window_done = now - load_t0 >= kLoadWindow;
        double worker_cpu = 0.0, process_cpu = 0.0, data = 0.0;
        if (window_done) {
          const double w = rt::thread_cpu_seconds();
          const double p = rt::process_cpu_seconds();
          const double d = pipeline.counters().newest_lidar_stamp;
          worker_cpu = w - worker_cpu0;
          process_cpu = p - process_cpu0;
          data = data0 > 0.0 ? d - data0 : 0.0;
          load_t0 = now;
          worker_cpu0 = w;
          process_cpu0 = p;
          data0 = d;
        }
        const double rss_mib = static_cast<double>(rt::resident_bytes()) / (1024.0 * 1024.0);
        std::lock_guard lock(mutex);
        snapshot.rss_mib = rss_mib;
        if (window_done) {
          snapshot.cpu_pct = 100.0 * process_cpu / wall;
          snapshot.worker_cpu_pct = 100.0 * worker_cpu / wall;
          snapshot.cpu_ms_per_data_s = data > 0.0 ? 1e3 * worker_cpu / data : -1.0;
        }
        snapshot.pipeline = pipeline.counters();
        if (store) {
          snapshot.store = store->counters();
          snapshot.store_failing = store->failing();
          snapshot.store_error = store->last_write_error();
        }
        snapshot.evict_failed = pipeline.map().counters().evict_failed;
        snapshot.path_age_s = any_valid_path ? std::chrono::duration<double>(now - last_valid_path).count() : -1.0;
        report.set_trigger_value(true);
      }
    }
  }
};

namespace {

void keep_unregistered_instances(TilePublisher::Writer& w, const char* topic) {
  eprosima::fastdds::dds::DataWriterQos qos = w.get().get_qos();
  qos.writer_data_lifecycle().autodispose_unregistered_instances = false;
  if (w.get().set_qos(qos) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error(std::string(topic) + ": the writer refused autodispose_unregistered_instances = false");
  }
}

}  // namespace

TilePublisher::TilePublisher(Writer& writer) : writer_(writer) {
  keep_unregistered_instances(writer_, "rt/dozer/map/tiles");
}

void TilePublisher::set_cut_fill(Writer* cut_fill, const design::DesignGrid* design) {
  if (cut_fill != nullptr && design != nullptr) keep_unregistered_instances(*cut_fill, "rt/dozer/map/cutfill");
  cut_fill_ = design != nullptr ? cut_fill : nullptr;
  design_ = cut_fill != nullptr ? design : nullptr;
}

std::size_t TilePublisher::publish(MappingPipeline& pipeline, const maptile::EncodeOptions& options) {
  // evicted_ still holds the refusals of the last cycle: retried unless the tile is back.
  pipeline.take_evicted(evicted_);
  std::size_t kept = 0;
  for (const TileKey& key : evicted_) {
    if (pipeline.map().find_tile(key) != nullptr) continue;  // back: take_tiles writes it
    key_only_.tile_ix(key.tx);
    key_only_.tile_iy(key.ty);
    // PRECONDITION_NOT_MET: the writer holds no such instance (it never took the tile).
    // The cut/fill twin's instance goes with it (PRECONDITION_NOT_MET: it never had one, the
    // tile lay outside the design); not retried, a refusal leaves one stale instance at most.
    if (cut_fill_ != nullptr) {
      (void)cut_fill_->get().unregister_instance(&key_only_, eprosima::fastdds::dds::HANDLE_NIL);
    }
    const ReturnCode_t rc = writer_.get().unregister_instance(&key_only_, eprosima::fastdds::dds::HANDLE_NIL);
    if (rc == ReturnCode_t::RETCODE_OK) {
      ++counts_.unregistered;
    } else if (rc != ReturnCode_t::RETCODE_PRECONDITION_NOT_MET) {
      ++counts_.unregister_failed;
      evicted_[kept++] = key;
    }
  }
  evicted_.resize(kept);
  tiles_.clear();
  pipeline.take_tiles(tiles_, options);
  std::size_t n = 0;
  for (const auto& t : tiles_) {
    if (writer_.write(t)) {
      ++n;
    } else {
      ++counts_.write_failed;
      pipeline.publish_failed(TileKey{t.tile_ix(), t.tile_iy()});
    }
    if (cut_fill_ != nullptr && pipeline.cut_fill_tile(t, *design_, options, cut_fill_msg_)) {
      if (cut_fill_->write(cut_fill_msg_)) {
        ++counts_.cut_fill_written;
      } else {
        ++counts_.cut_fill_failed;
      }
    }
  }
  counts_.written += n;
  return n;
}

namespace {

std::unique_ptr<FileTileStore> open_store(const ServiceConfig& cfg, const std::string& config_path) {
  const std::string dir = resolve_store_directory(cfg.store, std::getenv("STATE_DIRECTORY"));
  if (dir.empty()) {
    spdlog::info("map store: off (store.directory empty and no STATE_DIRECTORY)");
    return nullptr;
  }
  try {
    return std::make_unique<FileTileStore>(dir, cfg.mapping.grid.resolution);
  } catch (const std::runtime_error& e) {
    throw config::Error(config_path, 0, 0, "store.directory", "store.directory = " + dir + ": " + e.what());
  }
}

}  // namespace

MappingService::MappingService(service::Context<ServiceConfig>& ctx)
    : impl_(std::make_unique<Impl>(ctx, open_store(ctx.config, ctx.config_path))) {
  Impl& m = *impl_;
  const std::size_t loaded = m.pipeline.start(static_cast<double>(dds::now_ns()) * 1e-9);
  if (m.store) {
    spdlog::info("map store: {} ({} tiles reloaded, {} rejected)", m.store->directory().string(), loaded,
                 m.store->counters().rejected);
    if (m.store->counters().rejected > 0) spdlog::warn("map store: rejected {}", m.store->last_rejection());
  }
  ctx.loop.add(m.lidar_reader.condition(StatusMask::data_available()), [&m] { m.on_lidar(); });
  ctx.loop.add(m.state_reader.condition(StatusMask::data_available()), [&m] { m.on_state(); });
  ctx.loop.add(m.report, [&m] { m.on_report(); });
  spdlog::info("mapping: filter {}, queue {}, tiles every {} s, path every {} s, store every {} s",
               m.cfg.intake.filter, m.cfg.intake.queue_depth, m.cfg.publish.tile_period,
               m.cfg.mapping.path.period, m.cfg.store.period);
  ctx.supervisor.watch("mapping worker", m.worker_progress, kWorkerStall);
  // An exception in the worker ends the process (exit 1, systemd restarts it); the destructor
  // writes the store first.
  m.worker = std::thread([&m] { m.supervisor.guard("mapping worker", [&m] { m.run_worker(); }); });
}

MappingService::~MappingService() {
  Impl& m = *impl_;
  {
    std::lock_guard lock(m.mutex);
    m.stopping = true;
  }
  m.wake.notify_all();
  if (m.worker.joinable()) m.worker.join();
  try {
    const std::size_t n = m.pipeline.persist();
    if (m.store) {
      spdlog::info("map store: {} tiles written on shutdown{}", n,
                   m.store->failing() ? ", some failed: " + m.store->last_write_error() : std::string());
    }
  } catch (const std::exception& e) {
    spdlog::error("map store: writing on shutdown failed: {}", e.what());
  }
}

}  // namespace dozer::mapping
