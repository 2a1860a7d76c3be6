#include "dozer/mapping/service_config.hpp"

#include "dozer/mapping/config.hpp"

namespace dozer::mapping {

void read(const config::Node& n, StoreParams& c) {
  n.get("directory", c.directory);
  n.get("period", c.period, config::Range{0.1, 3600.0});
}

void read(const config::Node& n, IntakeParams& c) {
  n.get("filter", c.filter, config::OneOf{"pcl", "fast"});
  n.get("queue_depth", c.queue_depth, config::Range{1, 64});
  n.get("pose_wait", c.pose_wait, config::Range{0.0, 2.0});
  n.get("frame_id", c.frame_id, config::non_empty());
}

void read(const config::Node& n, PublishParams& c) {
  n.get("tile_period", c.tile_period, config::Range{0.05, 10.0});
  n.get("variance_codes_per_octave", c.variance_codes_per_octave,
        config::Check{[](int v) { return v == 8 || v == 16; }, "must be 8 or 16"});
  n.get("design_period", c.design_period, config::Range{0.5, 600.0});
}

void read(const config::Node& n, AsBuiltParams& c) {
  n.get("blade", c.blade);
  n.get("blade_sigma", c.blade_sigma, config::Range{1e-4, 0.5});
  n.get("blade_margin", c.blade_margin, config::Range{0.0, 0.5});
  n.get("traversal_gap", c.traversal_gap, config::Range{0.01, 10.0});
  n.get("blade_override", c.blade_override, config::Range{0.0, 1.0});
  n.get("dust_height", c.dust_height, config::Range{0.01, 5.0});
  n.get("dust_max_count", c.dust_max_count, config::Range{0, 1000});
  n.get("heap", c.heap);
  n.get("heap_reach", c.heap_reach, config::Range{0.0, 10.0});
  n.get("heap_side", c.heap_side, config::Range{0.0, 5.0});
  n.get("heap_blade_down", c.heap_blade_down, config::Range{0.01, 2.0});
  n.get("heap_over", c.heap_over, config::Range{0.0, 5.0});
  n.get("heap_min_points", c.heap_min_points, config::Range{1, 1000});
  n.get("heap_confirm", c.heap_confirm, config::Range{0.0, 4.9});
  n.get("heap_confirm_time", c.heap_confirm_time, config::Range{0.01, 60.0});
  n.get("heap_mean_frames", c.heap_mean_frames, config::Range{1, 1000});
}

void read(const config::Node& n, VolumeParams& c) {
  n.get("enabled", c.enabled);
  n.get("swell", c.swell, config::Range{1.0, 2.0});
  n.get("min_change", c.min_change, config::Range{0.0, 0.5});
  n.get("approach", c.approach, config::Range{0.0, 20.0});
  n.get("swath_half_width", c.swath_half_width, config::Range{0.1, 20.0});
  n.get("window", c.window, config::Range{1.0, 200.0});
  n.get("start_speed", c.start_speed, config::Range{0.01, 2.0});
  n.get("reverse_speed", c.reverse_speed, config::Range{0.01, 2.0});
  n.get("speed_tau", c.speed_tau, config::Range{0.01, 10.0});
  n.get("repose_angle", c.repose_angle, config::Range{0.1, 1.2});
  n.get("spike", c.spike, config::Range{0.01, 5.0});
  n.get("heap_back", c.heap_back, config::Range{0.0, 5.0});
}

void read(const config::Node& n, SurveyParams& c) {
  n.get("as_built", c.as_built);
  n.get("volumes", c.volumes);
}

void read(const config::Node& n, ServiceConfig& c) {
  service::read_common(n, c);
  n.get("machine", c.machine, config::non_empty());
  n.get("machine_override", c.machine_override);
  n.get("mapping", c.mapping);
  n.expect(validate(c.mapping).empty(), "mapping", validate(c.mapping));
  n.get("store", c.store);
  n.get("intake", c.intake);
  n.get("publish", c.publish);
  n.get("design", c.design);
  n.get("survey", c.survey);
}

std::string resolve_store_directory(const StoreParams& c, const char* state_directory) {
  if (c.directory == "off") return {};
  if (!c.directory.empty()) return c.directory;
  if (state_directory != nullptr && *state_directory != '\0') return std::string(state_directory) + "/map";
  return {};
}

}  // namespace dozer::mapping
