#include "dozer/control/machine_model.hpp"

namespace dozer::control {

void apply(const machine::MachineDescription& m, ControlParams& p) {
  DriveParams& d = p.drive;
  d.gear_ratio = m.hst.gear_ratio;
  d.relative_displacement = m.hst.relative_displacement;
  d.max_displacement = m.hst.max_displacement;
  d.hydromech_efficiency = m.hst.hydromech_efficiency;
  d.wheel_radius = m.track.wheel_radius;
  d.gauge = m.track.gauge;
  d.r_VT_V = m.track.p_VT_V();
  d.track_length = m.track.length_on_ground;
  d.mass = m.body.mass;
  p.localization.r_VA_V = m.mounts.gnss.p_VA_V;
  p.localization.baseline_V = m.mounts.gnss.baseline_V;
  p.localization.r_VN_V = m.track.p_VT_V();
  static_cast<machine::Linkage&>(p.linkage) = m.linkage;
  p.valve = m.valve;
  p.modes.beta_min = m.linkage.beta_min;
  p.modes.beta_max = m.linkage.beta_max;
  p.design.blade_width = m.blade.width;
}

ControlParams params_for(const machine::MachineDescription& m, ControlParams p) {
  apply(m, p);
  return p;
}

}  // namespace dozer::control
