#include "dozer/sim/sim_config.hpp"

#include "dozer/config/config.hpp"
#include "dozer/config/eigen.hpp"

namespace dozer::config::detail {
template <>
struct Codec<dozer::sim::RawYaml> {
  static void decode(const Value& v, dozer::sim::RawYaml& out) { out.node = YAML::Clone(v.node()); }
  static YAML::Node encode(const dozer::sim::RawYaml& r) { return r.node; }
};
}  // namespace dozer::config::detail

namespace dozer::sim {

constexpr dozer::config::EnumNames<SceneObject::Shape, 2> config_enum_names(SceneObject::Shape) {
  return {{{"box", SceneObject::Shape::kBox}, {"cylinder", SceneObject::Shape::kCylinder}}};
}

using dozer::config::Node;
using dozer::config::Range;
using dozer::config::non_negative;
using dozer::config::positive;

void read(const Node& n, SoilParams& s) {
  n.get("bank_density", s.bank_density, positive());
  n.get("swell", s.swell, Range{1, 2});
  n.get("cohesion", s.cohesion, non_negative());
  n.get("friction_angle", s.friction_angle, Range{0.01, 1.2});
  n.get("shear_modulus_k", s.shear_modulus_k, positive());
  n.get("cutting_resistance", s.cutting_resistance, non_negative());
  n.get("n_gamma", s.n_gamma, non_negative());
  n.get("pile_friction", s.pile_friction, non_negative());
  n.get("repose_angle", s.repose_angle, Range{0.1, 1.2});
  n.get("windrow_width", s.windrow_width, positive());
  n.get("rolling_resistance", s.rolling_resistance, Range{0, 0.5});
  n.get("lateral_resistance", s.lateral_resistance, non_negative());
  n.get("steer_rate_ref", s.steer_rate_ref, positive());
  n.get("frozen_contact", s.frozen_contact, non_negative());
  n.get("frozen_release", s.frozen_release, positive());
  n.get("track_sinkage", s.track_sinkage, Range{0.001, 0.5});
  n.get("track_sinkage_max", s.track_sinkage_max, Range{0.001, 1.0});
}
void read(const Node& n, SoilZone& z) {
  n.require("x", z.x);
  n.require("hardness", z.hardness, Range{0.1, 10});
}
void read(const Node& n, TerrainSpec::Segment& s) {
  n.require("length", s.length, non_negative());
  n.require("gradient", s.gradient, Range{-0.9, 0.9});
}
void read(const Node& n, TerrainSpec::Bump& b) {
  n.require("x", b.x);
  n.require("length", b.length, positive());
  n.require("height", b.height, Range{-2, 2});
}
void read(const Node& n, TerrainSpec::FrozenPoint& f) {
  n.require("x", f.x);
  n.require("depth", f.depth, non_negative());
}
void read(const Node& n, TerrainSpec::Wave& w) {
  n.require("x_start", w.x_start);
  n.require("x_end", w.x_end);
  n.require("wavelength", w.wavelength, Range{0.5, 100});
  n.require("amplitude", w.amplitude, Range{0, 0.5});
  n.get("phase", w.phase, Range{-7, 7});
}
void read(const Node& n, TerrainSpec::Ledge& l) {
  n.require("x", l.x);
  n.require("height", l.height, Range{-1, 1});
  n.get("width", l.width, Range{0.01, 10});
}
void read(const Node& n, TerrainSpec& t) {
  n.get("x_min", t.x_min);
  n.get("x_max", t.x_max);
  n.get("y_min", t.y_min);
  n.get("y_max", t.y_max);
  n.get("cell_size", t.cell_size, Range{0.01, 0.5});
  n.get("z0", t.z0);
  n.get("profile_start", t.profile_start);
  n.get("segments", t.segments);
  n.get("bumps", t.bumps);
  n.get("frozen_depth", t.frozen_depth);
  n.get("waves", t.waves);
  n.get("ledges", t.ledges);
  n.get("track_samples", t.track_samples, Range{0, 50});
  n.get("roughness", t.roughness, non_negative());
  n.get("roughness_length", t.roughness_length, positive());
  n.get("window", t.window, Range{0, 2000});
}
void read(const Node& n, RouteSpec& r) {
  n.get("passes", r.passes, Range{0, 1000});  // 0: no route (the key absent)
  n.get("length", r.length, Range{1, 10000});
  n.get("spacing", r.spacing, Range{0.5, 1000});
  n.get("turn_radius", r.turn_radius, Range{1, 100});
  n.get("work_start", r.work_start, non_negative());
  n.get("work_end", r.work_end, non_negative());
  n.get("back_up", r.back_up, Range{0, 1000});
  n.get("lower_distance", r.lower_distance, non_negative());
  n.get("raise_beta", r.raise_beta, Range{-1.5, 1.5});
  n.get("lookahead", r.lookahead, Range{0.5, 50});
  n.get("max_track_difference", r.max_track_difference, Range{0.01, 2});
}
void read(const Node& n, SteeringEvent& e) {
  n.require("start_distance", e.start_distance, non_negative());
  n.require("length", e.length, positive());
  n.require("track_speed_difference", e.track_speed_difference, Range{-1, 1});
}
void read(const Node& n, ValveStep& v) {
  n.require("t", v.t, non_negative());
  n.require("u", v.u, Range{-1, 1});
}
void read(const Node& n, OperatorScript& d) {
  n.get("speed", d.speed, Range{-3, 3});
  n.get("start_delay", d.start_delay, non_negative());
  n.get("steering", d.steering);
  n.get("engage_distance", d.engage_distance, non_negative());
  n.get("target_c_ld", d.target_c_ld, Range{0, 1});
  n.get("feedforward", d.feedforward);
  n.get("initial_beta", d.initial_beta, Range{-1.5, 1.5});
  n.get("open_loop_valve", d.open_loop_valve);
  n.get("passes", d.passes, Range{1, 50});
  n.get("lateral_offset", d.lateral_offset, Range{-20, 20});
  n.get("reverse_speed", d.reverse_speed, Range{0.05, 3});
  n.get("lift_clearance", d.lift_clearance, Range{0, 1.5});
  n.get("return_after_last", d.return_after_last);
}
void read(const Node& n, SceneObject& o) {
  n.get("shape", o.shape);
  n.require("centre", o.centre_I);
  n.get("size_x", o.size_x, Range{0.01, 50});
  n.get("size_y", o.size_y, Range{0.01, 50});
  n.get("radius", o.radius, Range{0.01, 25});
  n.get("height", o.height, Range{0.01, 20});
  n.get("appear", o.appear, non_negative());
  n.get("leave", o.leave, positive());
}
void read(const Node& n, ScenarioFile& f) {
  Scenario& s = f.scenario;
  n.require("name", s.name);
  n.get("machine", f.machine);
  n.get("seed", s.seed);
  n.get("terrain", s.terrain);
  n.get("soil", s.soil);
  n.get("driver", s.driver);
  n.get("start_I", s.start_I);
  n.get("start_yaw", s.start_yaw, Range{-7, 7});
  n.get("duration", s.duration, positive());
  n.get("pass_length", s.pass_length, positive());
  n.get("sensors", f.sensors);
  n.get("objects", s.objects);
  n.get("soil_zones", s.soil_zones);
  n.get("route", s.route);
  n.get("design", f.design);
}

ScenarioFile load_scenario(const std::filesystem::path& file, const dozer::config::Overrides& overrides) {
  auto s = dozer::config::load_file<ScenarioFile>(file, overrides);
  validate(s.scenario);
  return s;
}

ScenarioFile load_scenario_string(const std::string& yaml, const std::string& name) {
  auto s = dozer::config::load_string<ScenarioFile>(yaml, name);
  validate(s.scenario);
  return s;
}

}  // namespace dozer::sim
