#include "dozer/control_rt/dds_intake.hpp"

#include "dozer/dds/time.hpp"

namespace dozer::control_rt {
namespace {

bool same_curve(const spline::PiecewiseCubic& a, const spline::PiecewiseCubic& b) {
  if (a.size() != b.size() || a.s_end() != b.s_end()) return false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const spline::Segment& x = a.segment(k);
    const spline::Segment& y = b.segment(k);
    if (x.s0 != y.s0 || x.g0 != y.g0 || x.g1 != y.g1 || x.g2 != y.g2 || x.g3 != y.g3) return false;
  }
  return true;
}

}  // namespace

void DdsIntake::count(TileReject r) {
  DdsIntakeCounters& c = counters_;
  ++c.tiles_rejected;
  switch (r) {
    case TileReject::kGeometry:
      ++c.tiles_rejected_geometry;
      break;
    case TileReject::kFar:
      ++c.tiles_rejected_far;
      break;
    case TileReject::kStamp:
      ++c.tiles_rejected_stamp;
      break;
    case TileReject::kWriter:
      ++c.tiles_rejected_writer;
      break;
    case TileReject::kFull:
      ++c.tiles_rejected_full;
      break;
    case TileReject::kDecode:
      ++c.tiles_rejected_decode;
      break;
    case TileReject::kNone:
      --c.tiles_rejected;
      break;
  }
}

void DdsIntake::count(PathReject r) {
  DdsIntakeCounters& c = counters_;
  ++c.paths_rejected;
  switch (r) {
    case PathReject::kStamp:
      ++c.paths_rejected_stamp;
      break;
    case PathReject::kShape:
      ++c.paths_rejected_shape;
      break;
    case PathReject::kValues:
      ++c.paths_rejected_values;
      break;
    case PathReject::kFar:
      ++c.paths_rejected_far;
      break;
    case PathReject::kMap:
      ++c.paths_rejected_by_map;
      break;
    case PathReject::kWriter:
      ++c.paths_rejected_writer;
      break;
    case PathReject::kNone:
      --c.paths_rejected;
      break;
  }
}

TileVerdict DdsIntake::on_tile(const dozer_msgs::msg::MapTile& msg,
                               std::int64_t now_ns,
                               const WriterId& writer) {
  ++counters_.tiles_received;
  // The cheap checks first: a forged geometry is never decoded.
  TileVerdict v = mirror_.validate(msg, now_ns);
  if (v && pinned_ && !(writer == writer_)) {
    if (alive_ && alive_(writer_)) {
      v = {TileReject::kWriter, "not the mapping writer (pinned; alive)"};
    }
  }
  if (v) {
    const bool new_writer = !pinned_ || !(writer == writer_);
    const std::uint32_t epoch = mirror_.epoch();
    const bool had_tiles = mirror_.tiles() > 0;
    v = mirror_.add(msg, now_ns);
    if (v) {
      if (new_writer) {
        writer_ = writer;
        pinned_ = true;
        ++counters_.map_writer_changes;
      }
      if (had_tiles && mirror_.epoch() != epoch) ++counters_.map_epoch_resets;
    }
  }
  count(v.reason);
  return v;
}

bool DdsIntake::from_mapping(const WriterId& writer) const {
  return !pinned_ || writer.same_participant(writer_) || (alive_ && !alive_(writer_));
}

PathResult DdsIntake::on_path(const dozer_msgs::msg::NominalPath& msg,
                              double t_fit,
                              std::int64_t now_ns,
                              const WriterId& writer) {
  ++counters_.paths;
  PathResult r;
  r.verdict = mirror_.bounds(msg, now_ns);
  if (r.verdict) {
    control_intake::to_buffer(msg, path_);
    path_.t_fit = t_fit;
    if (last_.valid && path_.valid && dds::to_ns(msg.header().stamp()) == last_stamp_ns_ &&
        path_.start_x == last_.start_x && path_.start_y == last_.start_y && path_.heading == last_.heading &&
        same_curve(path_.curve, last_.curve)) {
      path_.t_fit = last_.t_fit;
      ++counters_.paths_repeated;
    }
    r.check = mirror_.check(path_);
    path_.rejected = !r.check.accepted;
    if (path_.rejected) {
      char b[160];
      std::snprintf(b, sizeof b, "%d of %d points off the map by > %g m (max %.3f m)", r.check.bad,
                    r.check.checked, mirror_.params().tolerance, r.check.max_abs_dev);
      r.verdict = {PathReject::kMap, b};
    }
  }
  // Once a tile writer is pinned, paths come from its participant — unless it is gone (a
  // restarted mapping's paths are taken before its first tile re-pins it).
  const bool from_mapping = this->from_mapping(writer);
  if (!from_mapping && r.verdict.reason != PathReject::kMap && r.verdict) {
    r.verdict = {PathReject::kWriter, "not from the mapping participant"};
  }
  count(r.verdict.reason);
  // A map-rejected path of the mapping peer goes to the loop marked rejected (it drops the
  // feedforward and shows FAULT_PATH_REJECTED); anything else refused never reaches it.
  if (r.verdict || (r.verdict.reason == PathReject::kMap && from_mapping)) {
    r.path = &path_;
    if (path_.valid) {
      last_ = path_;
      last_stamp_ns_ = dds::to_ns(msg.header().stamp());
    }
  }
  return r;
}

}  // namespace dozer::control_rt
