#include "dozer/sim/machine.hpp"
#include "dozer/sim/scenario.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "dozer/machine/checks.hpp"

namespace dozer::sim {
namespace {

using machine::require;
void positive(const std::string& f, double v) { machine::require_positive(f, v); }
void non_negative(const std::string& f, double v) { machine::require_non_negative(f, v); }
std::string at(const char* list, std::size_t i, const char* key) {
  return std::string(list) + "[" + std::to_string(i) + "]." + key;
}

void validate_features(const TerrainSpec& t) {
  for (std::size_t i = 0; i < t.frozen_depth.size(); ++i) {
    if (i > 0) {
      require(t.frozen_depth[i].x >= t.frozen_depth[i - 1].x, at("terrain.frozen_depth", i, "x"),
              t.frozen_depth[i].x, ">= the x of the point before (points in increasing x)");
    }
  }
  constexpr double kTwoPi = 6.283185307179586;
  for (std::size_t i = 0; i < t.waves.size(); ++i) {
    const TerrainSpec::Wave& w = t.waves[i];
    require(std::isfinite(w.x_start), at("terrain.waves", i, "x_start"), w.x_start, "finite");
    require(w.wavelength >= 0.5 && w.wavelength <= 100.0, at("terrain.waves", i, "wavelength"),
            w.wavelength, "in [0.5, 100] m");
    require(w.amplitude >= 0.0 && w.amplitude <= 0.5, at("terrain.waves", i, "amplitude"),
            w.amplitude, "in [0, 0.5] m");
    require(std::isfinite(w.x_end) && w.x_end - w.x_start >= 0.5 * w.wavelength,
            at("terrain.waves", i, "x_end"), w.x_end,
            ">= x_start + wavelength/2 (room for the quarter-wavelength taper at each end)");
    require(kTwoPi * w.amplitude / w.wavelength < 1.0, at("terrain.waves", i, "amplitude"),
            w.amplitude, "< wavelength/(2π) (steepest slope 2π·A/λ below 1, like a gradient)");
    require(std::isfinite(w.phase), at("terrain.waves", i, "phase"), w.phase, "finite");
  }
  for (std::size_t i = 0; i < t.ledges.size(); ++i) {
    const TerrainSpec::Ledge& l = t.ledges[i];
    require(std::isfinite(l.x), at("terrain.ledges", i, "x"), l.x, "finite");
    require(std::abs(l.height) <= 1.0, at("terrain.ledges", i, "height"), l.height,
            "in [-1, 1] m");
    require(l.width >= t.cell_size && l.width <= 10.0, at("terrain.ledges", i, "width"), l.width,
            "in [terrain.cell_size, 10] m (the grid must resolve the step)");
  }
}

void validate_soil_zones(const std::vector<SoilZone>& zones) {
  for (std::size_t i = 0; i < zones.size(); ++i) {
    const SoilZone& z = zones[i];
    require(std::isfinite(z.x), at("soil_zones", i, "x"), z.x, "finite");
    if (i > 0) {
      require(z.x > zones[i - 1].x, at("soil_zones", i, "x"), z.x,
              "> the x of the zone point before (points in strictly increasing x)");
    }
    require(z.hardness >= 0.1 && z.hardness <= 10.0, at("soil_zones", i, "hardness"), z.hardness,
            "in [0.1, 10] (factor on the soil: section)");
  }
}

// The worksite window and the route (docs/simulator.md §1 "Worksite window", §8 "Route").
void validate_worksite(const Scenario& s) {
  const TerrainSpec& t = s.terrain;
  require(t.window == 0.0 || (t.window >= 40.0 && t.window <= 2000.0), "terrain.window", t.window,
          "0 (one dense grid) or in [40, 2000] m (room for the machine and its lidar)");
  const RouteSpec& r = s.route;
  if (r.passes == 0) return;
  require(r.passes >= 1 && r.passes <= 1000, "route.passes", r.passes, "in [1, 1000]");
  require(r.turn_radius >= 1.0, "route.turn_radius", r.turn_radius, ">= 1 m");
  require(r.spacing >= 2.0 * r.turn_radius, "route.spacing", r.spacing,
          ">= 2 × route.turn_radius (two quarter turns and a straight between passes)");
  require(r.back_up >= r.turn_radius, "route.back_up", r.back_up,
          ">= route.turn_radius (a shorter back-up turns the blade into the pile it left)");
  // Passes after the first start where the turn lands, back_up + work_end short of the line's end.
  const double later = r.passes > 1 ? r.back_up + r.work_end : 0.0;
  require(r.work_start + r.work_end + later < r.length, "route.length", r.length,
          r.passes > 1 ? "> route.work_start + 2 × route.work_end + route.back_up (room for AUTO in "
                         "each pass after a turn)"
                       : "> route.work_start + route.work_end (room for AUTO in the pass)");
  require(r.lower_distance <= r.work_start + 2.0 * r.turn_radius, "route.lower_distance",
          r.lower_distance, "<= route.work_start + 2 × route.turn_radius");
  positive("route.lookahead", r.lookahead);
  positive("route.max_track_difference", r.max_track_difference);
}

}  // namespace

void validate(const Scenario& s) {
  const TerrainSpec& t = s.terrain;
  require(t.x_max > t.x_min, "terrain.x_max", t.x_max, "> terrain.x_min");
  require(t.y_max > t.y_min, "terrain.y_max", t.y_max, "> terrain.y_min");
  require(t.cell_size >= 0.01 && t.cell_size <= 0.5, "terrain.cell_size", t.cell_size,
          "in [0.01, 0.5]");
  for (const auto& seg : t.segments) {
    non_negative("terrain.segments[].length", seg.length);
    require(std::abs(seg.gradient) < 1.0, "terrain.segments[].gradient", seg.gradient,
            "in (-1, 1)");
  }
  for (const auto& b : t.bumps) positive("terrain.bumps[].length", b.length);
  for (const auto& f : t.frozen_depth) non_negative("terrain.frozen_depth[].depth", f.depth);
  validate_features(t);
  require(t.track_samples == 0 || (t.track_samples >= 2 && t.track_samples <= 50),
          "terrain.track_samples", t.track_samples, "0 (the machine's) or in [2, 50]");
  non_negative("terrain.roughness", t.roughness);
  positive("terrain.roughness_length", t.roughness_length);
  const SoilParams& so = s.soil;
  positive("soil.bank_density", so.bank_density);
  require(so.swell >= 1.0 && so.swell <= 2.0, "soil.swell", so.swell, "in [1, 2]");
  non_negative("soil.cohesion", so.cohesion);
  require(so.friction_angle > 0.0 && so.friction_angle < 1.2, "soil.friction_angle",
          so.friction_angle, "in (0, 1.2) rad");
  positive("soil.shear_modulus_k", so.shear_modulus_k);
  non_negative("soil.cutting_resistance", so.cutting_resistance);
  non_negative("soil.n_gamma", so.n_gamma);
  non_negative("soil.pile_friction", so.pile_friction);
  require(so.repose_angle > 0.1 && so.repose_angle < 1.2, "soil.repose_angle", so.repose_angle,
          "in (0.1, 1.2) rad");
  non_negative("soil.rolling_resistance", so.rolling_resistance);
  non_negative("soil.lateral_resistance", so.lateral_resistance);
  positive("soil.steer_rate_ref", so.steer_rate_ref);
  non_negative("soil.frozen_contact", so.frozen_contact);
  positive("soil.frozen_release", so.frozen_release);
  positive("soil.track_sinkage", so.track_sinkage);
  require(so.track_sinkage_max > so.track_sinkage, "soil.track_sinkage_max",
          so.track_sinkage_max, "> soil.track_sinkage");
  const OperatorScript& d = s.driver;
  require(std::isfinite(d.speed) && std::abs(d.speed) <= 3.0, "driver.speed", d.speed,
          "in [-3, 3] m/s");
  non_negative("driver.start_delay", d.start_delay);
  for (const auto& e : d.steering) {
    non_negative("driver.steering[].start_distance", e.start_distance);
    positive("driver.steering[].length", e.length);
  }
  require(d.target_c_ld >= 0.0 && d.target_c_ld <= 1.0, "driver.target_c_ld", d.target_c_ld,
          "in [0, 1]");
  for (const auto& v : d.open_loop_valve) {
    require(v.u >= -1.0 && v.u <= 1.0, "driver.open_loop_valve[].u", v.u, "in [-1, 1]");
  }
  require(d.passes >= 1 && d.passes <= 50, "driver.passes", d.passes, "in [1, 50]");
  require(std::isfinite(d.lateral_offset) && std::abs(d.lateral_offset) <= 20.0,
          "driver.lateral_offset", d.lateral_offset, "in [-20, 20] m");
  require(d.reverse_speed > 0.0 && d.reverse_speed <= 3.0, "driver.reverse_speed",
          d.reverse_speed, "in (0, 3] m/s");
  require(d.lift_clearance >= 0.0 && d.lift_clearance <= 1.5, "driver.lift_clearance",
          d.lift_clearance, "in [0, 1.5] m");
  validate_soil_zones(s.soil_zones);
  validate_worksite(s);
  positive("duration", s.duration);
  positive("pass_length", s.pass_length);
  for (const SceneObject& o : s.objects) {
    require(o.centre_I.allFinite(), "objects[].centre", o.centre_I.x(), "finite");
    positive("objects[].size_x", o.size_x);
    positive("objects[].size_y", o.size_y);
    positive("objects[].radius", o.radius);
    positive("objects[].height", o.height);
    non_negative("objects[].appear", o.appear);
    require(o.leave > o.appear, "objects[].leave", o.leave, "> objects[].appear");
  }
}

}  // namespace dozer::sim
