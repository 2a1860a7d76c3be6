#include "dozer/dds/time.hpp"
#include "dozer/mapping/pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "dozer/geometry/rotation.hpp"
#include "dozer/mapping/pcl_filter.hpp"
#include "dozer/maptile/msg.hpp"
#include "dozer/spline/msg.hpp"

namespace dozer::mapping {

namespace {

builtin_interfaces::msg::Time to_time(double t) {
  builtin_interfaces::msg::Time m;
  const double sec = std::floor(t);
  m.sec(static_cast<std::int32_t>(sec));
  auto ns = static_cast<std::int64_t>(std::llround((t - sec) * 1e9));
  if (ns >= 1'000'000'000) ns = 999'999'999;
  m.nanosec(static_cast<std::uint32_t>(ns));
  return m;
}

using dds::to_seconds;

}  // namespace

VehicleSample from_msg(const dozer_msgs::msg::VehicleState& m) {
  VehicleSample s;
  s.t = to_seconds(m.header().stamp());
  const auto& pv = m.pose_IV();
  s.p_IV_I = {pv.position().x(), pv.position().y(), pv.position().z()};
  s.q_IV = Eigen::Quaterniond(pv.orientation().w(), pv.orientation().x(), pv.orientation().y(), pv.orientation().z());
  s.q_IV.normalize();
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 6; ++c) s.pose_covariance(r, c) = m.pose_covariance()[static_cast<std::size_t>(6 * r + c)];
  }
  const auto& pe = m.pose_IE();
  s.p_IE_I = {pe.position().x(), pe.position().y(), pe.position().z()};
  s.q_IE = Eigen::Quaterniond(pe.orientation().w(), pe.orientation().x(), pe.orientation().y(), pe.orientation().z());
  if (s.q_IE.norm() < 0.5) s.q_IE = s.q_IV;  // not filled by the writer
  s.q_IE.normalize();
  return s;
}

const char* to_string(PoseVerdict v) {
  switch (v) {
    case PoseVerdict::kOk:
      return "ok";
    case PoseVerdict::kNotLocalized:
      return "localization not OK";
    case PoseVerdict::kInvalid:
      return "pose not finite";
    case PoseVerdict::kCovariance:
      return "covariance out of bounds";
    case PoseVerdict::kFuture:
      return "stamped in the future";
    case PoseVerdict::kOutOfOrder:
      return "not newer than the history";
  }
  return "?";
}

PoseVerdict gate_pose(const dozer_msgs::msg::VehicleState& m, const PoseParams& p, double now) {
  namespace C = dozer_msgs::msg::VehicleState_Constants;
  const std::uint8_t loc = m.localization_status();
  if (!(loc == C::LOC_OK || (p.dead_reckoning && loc == C::LOC_DEAD_RECKONING)))
    return PoseVerdict::kNotLocalized;
  // A unit quaternion within 1 % (false for a non-finite one).
  const auto unit = [](const auto& q) {
    return std::abs(std::sqrt(q.x() * q.x() + q.y() * q.y() + q.z() * q.z() + q.w() * q.w()) - 1.0) <= 0.01;
  };
  const auto& x = m.pose_IV().position();
  if (!std::isfinite(x.x()) || !std::isfinite(x.y()) || !std::isfinite(x.z()) || !unit(m.pose_IV().orientation())) {
    return PoseVerdict::kInvalid;
  }
  const auto& e = m.pose_IE();
  if (!std::isfinite(e.position().x()) || !std::isfinite(e.position().y()) || !std::isfinite(e.position().z()) ||
      !std::isfinite(e.orientation().x()) || !std::isfinite(e.orientation().y()) ||
      !std::isfinite(e.orientation().z()) || !std::isfinite(e.orientation().w())) {
    return PoseVerdict::kInvalid;
  }
  // Off any worksite: its points would leave float precision and the int32 cell index.
  const auto on_site = [&](const auto& q) {
    return std::abs(q.x()) <= p.max_position && std::abs(q.y()) <= p.max_position && std::abs(q.z()) <= p.max_position;
  };
  if (!on_site(x) || !on_site(e.position())) return PoseVerdict::kInvalid;
  // The blade edge is part of the machine: within its reach of the vehicle, with a rotation.
  const double dx = e.position().x() - x.x(), dy = e.position().y() - x.y(), dz = e.position().z() - x.z();
  if (!unit(e.orientation()) || !(std::sqrt(dx * dx + dy * dy + dz * dz) <= p.max_edge_distance)) {
    return PoseVerdict::kInvalid;
  }
  for (const double c : m.pose_covariance()) {
    if (!std::isfinite(c)) return PoseVerdict::kInvalid;
  }
  const double bound[6] = {p.max_position_sigma, p.max_position_sigma, p.max_height_sigma,
                           p.max_attitude_sigma, p.max_attitude_sigma, p.max_attitude_sigma};
  for (std::size_t i = 0; i < 6; ++i) {
    const double v = m.pose_covariance()[7 * i];  // diagonal (i, i)
    if (v < 0.0 || v > bound[i] * bound[i]) return PoseVerdict::kCovariance;
  }
  if (std::isfinite(now) && to_seconds(m.header().stamp()) - now > p.max_future) return PoseVerdict::kFuture;
  return PoseVerdict::kOk;
}

MappingPipeline::MappingPipeline(const MappingParams& params, FilterBackend backend, FileTileStore* store)
    : p_(params),
      backend_(backend),
      store_(store),
      map_(params.grid, params.forget, store),
      integrator_(params),
      obstacles_(params.obstacle, params.grid.resolution),
      fitter_(params.path) {
  if (store_ != nullptr) store_->set_clock(&map_);
  history_.set_max_gap(params.pose.max_gap);
  if (backend_ == FilterBackend::kPcl) pcl_ = std::make_unique<PclCloudFilter>(params.filter, integrator_.X_VS());
}

MappingPipeline::~MappingPipeline() = default;

std::size_t MappingPipeline::start(double t_origin) {
  map_.set_time_origin(t_origin);
  if (store_ == nullptr) return 0;
  std::size_t n = 0;
  for (const TileKey& k : store_->keys()) {
    const std::uint64_t before = map_.counters().tiles_loaded;
    Tile* t = map_.tile_for_update(k);
    if (t == nullptr) break;  // max_tiles resident: the rest stays in the store until visited
    if (map_.counters().tiles_loaded > before) {
      ElevationMap::mark_dirty(*t, t->newest_t);
      ++n;
    }
  }
  return n;
}

PoseVerdict MappingPipeline::offer_state(const dozer_msgs::msg::VehicleState& msg, double now) {
  PoseVerdict v = gate_pose(msg, p_.pose, now);
  // A history whose newest state now lies in the future (the clocks stepped back) would refuse
  // every genuine state until the clock caught up: it starts afresh instead.
  if (v == PoseVerdict::kOk && std::isfinite(now)) {
    if (const auto newest = history_.newest_t(); newest && *newest - now > p_.pose.max_future) {
      history_.clear();
      ++counters_.history_resets;
    }
  }
  if (v == PoseVerdict::kOk && !history_.push(from_msg(msg))) v = PoseVerdict::kOutOfOrder;
  ++counters_.states[static_cast<std::size_t>(v)];
  return v;
}

FrameResult MappingPipeline::integrate_view(const CloudView& view, double stamp) {
  const bool collect = p_.obstacle.enabled;
  FrameResult r = integrator_.integrate(view, history_, map_, collect ? &obstacle_points_ : nullptr);
  counters_.points += r.counters;
  // Bounded: a corrupt time field must not make every later frame wait for pose_wait.
  if (const double span = r.t_last - stamp; span > frame_span_ && span <= 1.0) frame_span_ = span;
  if (!r.pose_ok) return r;
  ++counters_.frames;
  if (stamp > counters_.newest_lidar_stamp) counters_.newest_lidar_stamp = stamp;
  if (collect && !obstacle_points_.empty()) obstacles_.insert(r.p_IS_I, obstacle_points_);
  if (map_.evict_far(r.p_IV_I.head<2>()) > 0) {
    obstacles_.evict_far(r.p_IV_I.head<2>(), p_.grid.evict_distance);  // the layer follows
  }
  return r;
}

std::string MappingPipeline::integrate(const sensor_msgs::msg::PointCloud2& msg) {
  if (!lidar_frame_.empty() && msg.header().frame_id() != lidar_frame_) {
    ++counters_.frames_refused;
    ++counters_.frames_refused_frame_id;
    return "frame_id '" + msg.header().frame_id() + "' is not the lidar frame '" + lidar_frame_ +
           "' (mapping intake.frame_id)";
  }
  // Read in place (no copy of the points; the PCL backend makes the one its filters need).
  CloudView view;
  std::string why = pcl_ ? pcl_->apply(msg, history_, buffer_, view) : view_msg(msg, buffer_, view);
  if (!why.empty()) {
    ++counters_.frames_refused;
    return why;
  }
  integrate_view(view, view.stamp);
  return {};
}

FrameResult MappingPipeline::integrate(CloudBuffer& cloud) {
  cloud.prefilter.clear();
  if (pcl_) {
    const auto s = history_.at(frame_span(cloud.view()).middle(cloud.stamp));
    if (s) pcl_->filter(blade_in_vehicle(*s), cloud);
  }
  return integrate_view(cloud.view(), cloud.stamp);
}

bool MappingPipeline::cut_fill_tile(const dozer_msgs::msg::MapTile& tile, const design::DesignGrid& design,
                                    const maptile::EncodeOptions& options,
                                    dozer_msgs::msg::MapTile& out) const {
  const TileKey key{tile.tile_ix(), tile.tile_iy()};
  const Tile* t = map_.find_tile(key);
  if (t == nullptr || design.empty()) return false;
  const double res = map_.resolution();
  const Position origin = tile_origin(key, res);
  maptile::TileLayers layers;
  layers.resize(kTileCells, kTileCells);
  std::size_t inside = 0;
  for (std::size_t i = 0; i < kCellsPerTile; ++i) {
    const Cell& c = t->cells[i];
    if (!c.observed()) continue;
    // Row-major, iy rows of ix (offset_in_tile).
    const double x = origin.x() + (static_cast<double>(i % kTileCells) + 0.5) * res;
    const double y = origin.y() + (static_cast<double>(i / kTileCells) + 0.5) * res;
    const design::DesignSample d = design.at(x, y);
    if (!d.valid) continue;
    layers.z[i] = static_cast<float>(static_cast<double>(c.z) - d.z);
    layers.variance[i] = c.variance;
    layers.age[i] = std::max(0.0F, t->newest_t - c.t);
    ++inside;
  }
  if (inside == 0) return false;
  const maptile::TilePlacement where{key.tx, key.ty, origin.x(), origin.y(), static_cast<float>(res)};
  if (!maptile::to_msg(layers, where, out, options)) return false;
  out.stamp(tile.stamp());
  out.map_epoch(tile.map_epoch());
  out.revision(tile.revision());
  return true;
}

std::size_t MappingPipeline::take_tiles(std::vector<dozer_msgs::msg::MapTile>& out,
                                        const maptile::EncodeOptions& options) {
  // Clears the dirty flags; every dirty tile's revision was bumped, so the revision test below
  // finds it along with the reloaded and the undelivered ones.
  map_.take_dirty();
  offer_.clear();
  map_.for_each_tile([&](const Tile& t) {
    if (t.revision == 0) return;  // created, never changed
    const auto it = published_.find(t.key);
    if (it == published_.end() || it->second != t.revision) offer_.push_back(t.key);
  });
  std::sort(offer_.begin(), offer_.end());
  std::size_t n = 0;
  maptile::TileLayers layers;
  for (const TileKey& key : offer_) {
    const Tile* t = map_.find_tile(key);
    layers.resize(kTileCells, kTileCells);
    for (std::size_t i = 0; i < kCellsPerTile; ++i) {
      const Cell& c = t->cells[i];
      if (!c.observed()) continue;
      layers.z[i] = c.z;
      layers.variance[i] = c.variance;
      layers.age[i] = std::max(0.0F, t->newest_t - c.t);
    }
    // A refused encoding is not retried until the tile changes again.
    published_[key] = t->revision;
    const Position origin = tile_origin(key, map_.resolution());
    const maptile::TilePlacement where{key.tx, key.ty, origin.x(), origin.y(), static_cast<float>(map_.resolution())};
    dozer_msgs::msg::MapTile msg;
    if (!maptile::to_msg(layers, where, msg, options)) {
      ++counters_.tiles_failed;
      continue;
    }
    msg.stamp(to_time(map_.time_origin() + static_cast<double>(t->newest_t)));
    msg.map_epoch(1);
    msg.revision(t->revision);
    out.push_back(std::move(msg));
    ++n;
  }
  counters_.tiles_sent += n;
  return n;
}

std::size_t MappingPipeline::take_evicted(std::vector<TileKey>& out) {
  std::size_t n = 0;
  for (auto it = published_.begin(); it != published_.end();) {
    if (map_.find_tile(it->first) != nullptr) {
      ++it;
      continue;
    }
    out.push_back(it->first);
    it = published_.erase(it);
    ++n;
  }
  return n;
}

void MappingPipeline::publish_failed(const TileKey& key) {
  const auto it = published_.find(key);
  if (it != published_.end()) it->second = 0;
}

const NominalPath* MappingPipeline::fit_path() {
  const auto newest = history_.newest_t();
  if (!newest) return nullptr;
  const auto s = history_.at(*newest);
  if (!s) return nullptr;
  const double heading = geometry::yaw_of(s->q_IV);
  path_obstacle_ = obstacle_now().value_or(ObstacleReport{});
  const bool obstacle = path_obstacle_.in_path;  // the confidence's, from e on
  const double data_t = counters_.frames > 0 ? counters_.newest_lidar_stamp : -std::numeric_limits<double>::infinity();
  const NominalPath& path = fitter_.fit(map_, *newest, s->p_IE_I, heading, obstacle, data_t);
  ++counters_.paths;
  if (!path.valid) ++counters_.paths_invalid;
  if (path.confirmed) ++counters_.paths_confirmed;
  return &path;
}

std::optional<ObstacleReport> MappingPipeline::obstacle_now() const {
  if (!p_.obstacle.enabled) return std::nullopt;
  const auto newest = history_.newest_t();
  if (!newest) return std::nullopt;
  const auto s = history_.at(*newest);
  if (!s) return std::nullopt;
  ObstacleReport r = obstacles_.query(s->p_IE_I, geometry::yaw_of(s->q_IV), p_.path.d_L, &map_);
  // The query measures to voxel centres; the object's face may be half a voxel nearer.
  if (r.ahead) r.ahead_distance = std::max(0.0, r.ahead_distance - 0.5 * map_.resolution());
  return r;
}

bool MappingPipeline::obstacle_changed() const {
  const std::optional<ObstacleReport> r = obstacle_now();
  return r && r->ahead != path_obstacle_.ahead;
}

void MappingPipeline::to_msg(const NominalPath& path, dozer_msgs::msg::NominalPath& msg) const {
  msg.header().stamp(to_time(path.t));
  msg.header().frame_id("I");
  msg.seq(path.seq);
  msg.start().x(path.start_I.x());
  msg.start().y(path.start_I.y());
  msg.start().z(path.start_I.z());
  msg.heading(path.heading);
  msg.segments().clear();
  msg.s_end(0.0);
  if (path.valid) spline::to_msg(path.curve, msg);
  msg.start_constraint(path.clamped ? dozer_msgs::msg::NominalPath_Constants::START_CLAMPED
                                    : dozer_msgs::msg::NominalPath_Constants::START_FREE);
  msg.start_z(path.start_z);
  msg.start_dzds(path.start_dzds);
  msg.confidence(path.confidence);
  msg.valid(path.valid);
  msg.invalid_reason(path.invalid_reason.substr(0, 128));
  msg.newest_lidar_stamp(to_time(counters_.newest_lidar_stamp));
  msg.obstacle(path_obstacle_.ahead);
  msg.obstacle_s(path_obstacle_.ahead ? path_obstacle_.ahead_distance : 0.0);
}

std::size_t MappingPipeline::persist() { return store_ != nullptr ? store_->flush(map_) : 0; }

}  // namespace dozer::mapping
