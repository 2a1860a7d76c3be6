#include "dozer/mapping/config.hpp"

#include "dozer/config/eigen.hpp"

namespace dozer::mapping {

using config::non_negative;
using config::positive;
using config::Range;

void read(const config::Node& n, GridParams& c) {
  n.get("resolution", c.resolution, positive());
  n.get("max_tiles", c.max_tiles, Range{1, 65536});
  n.get("evict_distance", c.evict_distance, positive());
}
void read(const config::Node& n, ForgetParams& c) {
  n.get("rate", c.rate, non_negative());
  n.get("variance_cap", c.variance_cap, positive());
  n.get("gate_sigma", c.gate_sigma, non_negative());
  n.get("gate_min_count", c.gate_min_count, Range{1, 1000});
  n.get("reject_inflation", c.reject_inflation, non_negative());
}
void read(const config::Node& n, RegistrationParams& c) {
  n.get("enabled", c.enabled);
  n.get("min_count", c.min_count, Range{1, 100000});
  n.get("max_cell_variance", c.max_cell_variance, positive());
  n.get("min_age", c.min_age, non_negative());
  n.get("max_residual", c.max_residual, positive());
  n.get("min_points", c.min_points, Range{3, 1000000});
  n.get("stride", c.stride, Range{1, 1000});
  n.get("max_points", c.max_points, Range{0, 100000000});
  n.get("max_sigma", c.max_sigma, positive());
  n.get("worked_half_width", c.worked_half_width, non_negative());
  n.get("worked_behind", c.worked_behind, non_negative());
  n.get("worked_ahead", c.worked_ahead, non_negative());
  n.get("max_worked_cells", c.max_worked_cells, Range{1, 100000000});
  n.get("worked_keep", c.worked_keep, positive());
}
void read(const config::Node& n, NoiseParams& c) {
  n.get("sigma_range", c.sigma_range, non_negative());
  n.get("sigma_angle", c.sigma_angle, non_negative());
  n.get("sigma_calib_angle", c.sigma_calib_angle, non_negative());
  n.get("sigma_calib_pos", c.sigma_calib_pos);
  n.get("variance_max", c.variance_max, positive());
}
void read(const config::Node& n, FilterParams& c) {
  n.get("range_min", c.range_min, non_negative());
  n.get("range_max", c.range_max, positive());
  n.expect(c.range_max > c.range_min, "range_max", "must be > range_min");
  n.get("outlier_jump", c.outlier_jump, positive());
  n.get("outlier_jump_rel", c.outlier_jump_rel, non_negative());
  // boxes_V, boxes_E: the machine description's self_filter (mapping::apply).
}
void read(const config::Node& n, ObstacleParams& c) {
  n.get("enabled", c.enabled);
  n.get("height_above_ground", c.height_above_ground, positive());
  n.get("max_range", c.max_range, positive());
  n.get("clear_stride", c.clear_stride, Range{1, 1000});
  n.get("clear_cell", c.clear_cell, Range{0.0, 10.0});
  n.get("prob_hit", c.prob_hit, Range{0.5, 1.0});
  n.get("prob_miss", c.prob_miss, Range{0.0, 0.5});
  n.get("occupancy_threshold", c.occupancy_threshold, Range{0.5, 1.0});
  n.get("corridor_half_width", c.corridor_half_width, positive());
  n.get("corridor_height", c.corridor_height, positive());
  n.get("corridor_start", c.corridor_start, Range{0.0, 5.0});
  n.get("terrain_slope", c.terrain_slope, Range{0.0, 2.0});
  n.get("terrain_step", c.terrain_step, Range{0.0, 1.0});
}
void read(const config::Node& n, PathParams& c) {
  n.get("period", c.period, positive());
  n.get("d_L", c.d_L, positive());
  n.get("step", c.step, positive());
  n.get("neighbours", c.neighbours, Range{1, 51});
  n.get("lateral_half_width", c.lateral_half_width, Range{0.0, 5.0});
  n.get("outlier_tolerance", c.outlier_tolerance, non_negative());
  n.get("curvature_t", c.curvature_t, Range{0.0, 100.0});
  n.get("min_coverage", c.min_coverage, Range{0.0, 1.0});
  n.get("max_gap", c.max_gap, non_negative());
  n.get("min_length", c.min_length, non_negative());
  n.get("interpolated_weight", c.interpolated_weight, Range{0.0, 1.0});
  n.get("held_weight", c.held_weight, Range{0.0, 1.0});
  n.get("variance_ref", c.variance_ref, positive());
  n.get("clamp_max_age", c.clamp_max_age, non_negative());
  n.get("clamp_max_heading", c.clamp_max_heading, non_negative());
  n.get("clamp_blend", c.clamp_blend, Range{0.0, 5.0});
  n.get("clamp_blend_hold", c.clamp_blend_hold, Range{0.0, 5.0});
  n.get("keep_ahead", c.keep_ahead, Range{0.0, 5.0});
  n.get("keep_behind", c.keep_behind, Range{0.0, 5.0});
  n.get("clamp_tolerance", c.clamp_tolerance, positive());
  n.get("max_data_age", c.max_data_age, non_negative());
  n.get("confirm_tolerance", c.confirm_tolerance, Range{0.0, 1.0});
  n.get("confirm_ahead", c.confirm_ahead, Range{0.0, 20.0});
  n.get("confirm_max_age", c.confirm_max_age, Range{0.0, 10.0});
  n.expect(c.d_L >= 3.0 * c.step && c.d_L / c.step <= 256.0, "d_L", "must span 3..256 steps");
  n.expect(c.min_length <= c.d_L, "min_length", "must be <= d_L");
  n.expect(c.keep_ahead == 0.0 || c.keep_ahead + c.step <= c.d_L, "keep_ahead",
           "must leave at least one step to d_L");
}
void read(const config::Node& n, PoseParams& c) {
  n.get("dead_reckoning", c.dead_reckoning);
  n.get("max_position_sigma", c.max_position_sigma, Range{1e-6, 10.0});
  n.get("max_height_sigma", c.max_height_sigma, Range{1e-6, 1.0});
  n.get("max_attitude_sigma", c.max_attitude_sigma, Range{1e-6, 1.0});
  n.get("max_future", c.max_future, Range{0.0, 10.0});
  n.get("max_gap", c.max_gap, Range{1e-3, 5.0});
  n.get("max_position", c.max_position, Range{1.0, 1e5});
  n.get("max_edge_distance", c.max_edge_distance, Range{1.0, 100.0});
}
void read(const config::Node& n, MappingParams& c) {
  n.get("pose", c.pose);
  n.get("grid", c.grid);
  n.get("forget", c.forget);
  n.get("registration", c.registration);
  n.get("noise", c.noise);
  n.get("filter", c.filter);
  n.get("obstacle", c.obstacle);
  n.get("path", c.path);
}

}  // namespace dozer::mapping
