#include <sstream>

#include "dozer/mapping/params.hpp"

namespace dozer::mapping {
namespace {

template <class T>
std::string bad(const char* key, T value, const char* what) {
  std::ostringstream s;
  s << key << " = " << value << ": " << what;
  return s.str();
}

}  // namespace

std::string validate(const MappingParams& p) {
  if (!(p.pose.max_position_sigma > 0.0 && p.pose.max_position_sigma <= 10.0)) {
    return bad("pose.max_position_sigma", p.pose.max_position_sigma, "must be in (0, 10] m");
  }
  if (!(p.pose.max_height_sigma > 0.0 && p.pose.max_height_sigma <= 1.0)) {
    return bad("pose.max_height_sigma", p.pose.max_height_sigma, "must be in (0, 1] m");
  }
  if (!(p.pose.max_attitude_sigma > 0.0 && p.pose.max_attitude_sigma <= 1.0)) {
    return bad("pose.max_attitude_sigma", p.pose.max_attitude_sigma, "must be in (0, 1] rad");
  }
  if (!(p.pose.max_future >= 0.0 && p.pose.max_future <= 10.0)) {
    return bad("pose.max_future", p.pose.max_future, "must be in [0, 10] s");
  }
  if (!(p.pose.max_gap > 0.0 && p.pose.max_gap <= 5.0)) return bad("pose.max_gap", p.pose.max_gap, "must be in (0, 5] s");
  if (!(p.pose.max_position >= 1.0 && p.pose.max_position <= 1e5)) {
    return bad("pose.max_position", p.pose.max_position, "must be in [1, 1e5] m");
  }
  if (!(p.pose.max_edge_distance >= 1.0 && p.pose.max_edge_distance <= 100.0)) {
    return bad("pose.max_edge_distance", p.pose.max_edge_distance, "must be in [1, 100] m");
  }
  if (!(p.grid.resolution > 0.0)) return bad("grid.resolution", p.grid.resolution, "must be > 0");
  if (p.grid.max_tiles < 1) return bad("grid.max_tiles", p.grid.max_tiles, "must be >= 1");
  if (!(p.forget.rate >= 0.0)) return bad("forget.rate", p.forget.rate, "must be >= 0");
  if (!(p.forget.variance_cap > 0.0)) return bad("forget.variance_cap", p.forget.variance_cap, "must be > 0");
  if (!(p.noise.variance_max > 0.0)) return bad("noise.variance_max", p.noise.variance_max, "must be > 0");
  if (!(p.filter.range_min >= 0.0 && p.filter.range_max > p.filter.range_min)) {
    return bad("filter.range_max", p.filter.range_max, "must be > range_min");
  }
  if (p.filter.boxes_V.size() > 8 || p.filter.boxes_E.size() > 8) {
    return bad("filter.boxes", p.filter.boxes_V.size() + p.filter.boxes_E.size(), "at most 8 per frame");
  }
  if (p.path.neighbours < 1) return bad("path.neighbours", p.path.neighbours, "must be >= 1");
  if (!(p.path.curvature_t >= 0.0 && p.path.curvature_t <= 100.0)) {
    return bad("path.curvature_t", p.path.curvature_t, "must be in [0, 100]");
  }
  if (!(p.path.step > 0.0) || !(p.path.d_L >= 3.0 * p.path.step)) {
    return bad("path.d_L", p.path.d_L, "must be >= 3 steps");
  }
  if (p.path.d_L / p.path.step > 256.0) return bad("path.d_L", p.path.d_L, "more than 256 segments");
  if (!(p.path.min_length >= 0.0 && p.path.min_length <= p.path.d_L)) {
    return bad("path.min_length", p.path.min_length, "must be in [0, d_L]");
  }
  if (!(p.path.interpolated_weight >= 0.0 && p.path.interpolated_weight <= 1.0)) {
    return bad("path.interpolated_weight", p.path.interpolated_weight, "must be in [0, 1]");
  }
  if (!(p.path.held_weight >= 0.0 && p.path.held_weight <= 1.0)) {
    return bad("path.held_weight", p.path.held_weight, "must be in [0, 1]");
  }
  if (!(p.path.keep_ahead == 0.0 ||
        (p.path.keep_ahead > 0.0 && p.path.keep_ahead + p.path.step <= p.path.d_L))) {
    return bad("path.keep_ahead", p.path.keep_ahead, "must be 0 or in (0, d_L - step]");
  }
  if (!(p.path.keep_behind >= 0.0 && p.path.keep_behind <= 5.0)) {
    return bad("path.keep_behind", p.path.keep_behind, "must be in [0, 5]");
  }
  if (!(p.path.confirm_tolerance >= 0.0 && p.path.confirm_tolerance <= 1.0)) {
    return bad("path.confirm_tolerance", p.path.confirm_tolerance, "must be in [0, 1]");
  }
  if (!(p.path.confirm_ahead >= 0.0 && p.path.confirm_ahead <= p.path.d_L)) {
    return bad("path.confirm_ahead", p.path.confirm_ahead, "must be in [0, d_L]");
  }
  if (!(p.path.confirm_max_age >= 0.0 && p.path.confirm_max_age <= p.path.clamp_max_age)) {
    return bad("path.confirm_max_age", p.path.confirm_max_age, "must be in [0, clamp_max_age]");
  }
  return {};
}

}  // namespace dozer::mapping
