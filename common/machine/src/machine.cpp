#include "dozer/machine/machine.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include "dozer/geometry/rotation.hpp"
#include "dozer/machine/checks.hpp"

namespace dozer::machine {

void require(bool ok, const std::string& field, double value, const char* rule) {
  if (ok) return;
  std::ostringstream msg;
  msg << field << " = " << value << ": must be " << rule;
  throw std::invalid_argument(msg.str());
}
void require_positive(const std::string& f, double v) {
  require(std::isfinite(v) && v > 0.0, f, v, "> 0");
}
void require_non_negative(const std::string& f, double v) {
  require(std::isfinite(v) && v >= 0.0, f, v, ">= 0");
}

namespace {

void positive(const std::string& f, double v) { require_positive(f, v); }
void non_negative(const std::string& f, double v) { require_non_negative(f, v); }
void boxes(const std::string& f, const std::vector<Box>& b) {
  for (std::size_t i = 0; i < b.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      require(b[i].min[k] <= b[i].max[k], f + "[" + std::to_string(i) + "].max", b[i].max[k],
              ">= min on every axis");
    }
  }
}

}  // namespace

Eigen::Isometry3d LidarMount::X_VS() const {
  return geometry::pose_from_xyz_rpy(p_VS_V, rpy_VS);
}

void validate(const MachineDescription& m) {
  positive("body.mass", m.body.mass);
  positive("body.cg_height", m.body.cg_height);
  positive("track.length_on_ground", m.track.length_on_ground);
  positive("track.width", m.track.width);
  positive("track.gauge", m.track.gauge);
  positive("track.wheel_radius", m.track.wheel_radius);
  positive("track.speed_lag", m.track.speed_lag);
  positive("track.max_speed", m.track.max_speed);
  require(m.track.samples_per_track >= 2, "track.samples_per_track", m.track.samples_per_track,
          ">= 2");
  positive("track.suspension_frequency", m.track.suspension_frequency);
  positive("track.suspension_damping", m.track.suspension_damping);
  require(m.linkage.beta_min < m.linkage.beta_max, "linkage.beta_min", m.linkage.beta_min,
          "< linkage.beta_max");
  positive("linkage.arm_y", m.linkage.arm_y);
  require(m.valve.deadband >= 0.0 && m.valve.deadband < 1.0, "valve.deadband", m.valve.deadband,
          "in [0, 1)");
  positive("valve.lag", m.valve.lag);
  positive("valve.rated_flow", m.valve.rated_flow);
  positive("valve.max_flow", m.valve.max_flow);
  positive("valve.piston_area", m.valve.piston_area);
  positive("valve.annulus_area", m.valve.annulus_area);
  require(m.valve.cylinders >= 1, "valve.cylinders", m.valve.cylinders, ">= 1");
  positive("valve.command_timeout", m.valve.command_timeout);
  positive("hst.gear_ratio", m.hst.gear_ratio);
  require(m.hst.relative_displacement > 0.0 && m.hst.relative_displacement <= 1.0,
          "hst.relative_displacement", m.hst.relative_displacement, "in (0, 1]");
  positive("hst.max_displacement", m.hst.max_displacement);
  require(m.hst.hydromech_efficiency > 0.0 && m.hst.hydromech_efficiency <= 1.0,
          "hst.hydromech_efficiency", m.hst.hydromech_efficiency, "in (0, 1]");
  positive("hst.pressure_lag", m.hst.pressure_lag);
  positive("hst.relief_pressure", m.hst.relief_pressure);
  positive("blade.width", m.blade.width);
  positive("blade.height", m.blade.height);
  positive("blade.capacity", m.blade.capacity);
  non_negative("blade.mast_height", m.blade.mast_height);
  require(m.mounts.gnss.baseline_V.allFinite() && m.mounts.gnss.baseline_V.norm() > 0.0,
          "mounts.gnss.baseline_V norm", m.mounts.gnss.baseline_V.norm(), "> 0");
  boxes("self_filter.boxes_V", m.self_filter.boxes_V);
  boxes("self_filter.boxes_E", m.self_filter.boxes_E);
  require(std::abs(m.origin.lat_deg) <= 90.0, "origin.lat_deg", m.origin.lat_deg, "in [-90, 90]");
  require(std::abs(m.origin.lon_deg) <= 180.0, "origin.lon_deg", m.origin.lon_deg,
          "in [-180, 180]");
}

}  // namespace dozer::machine
