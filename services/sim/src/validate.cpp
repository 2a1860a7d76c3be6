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
