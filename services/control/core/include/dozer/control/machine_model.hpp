// The controller's model of the machine, taken from the machine description
// (config/machine/*.yaml, dozer::machine::MachineDescription): the one way machine values enter
// ControlParams, so the control cores stay pure (they take params; the service shell, the
// in-process loop and tests call apply() with the description they loaded).
//
// apply() sets, and nothing else:
//   drive:        hst.gear_ratio, relative_displacement, max_displacement, hydromech_efficiency;
//                 track.wheel_radius, gauge, p_VT_V() (→ r_VT_V [m]); body.mass [kg]
//   localization: mounts.gnss.p_VA_V (→ r_VA_V [m]), mounts.gnss.baseline_V,
//                 track.p_VT_V() (→ r_VN_V [m], the nonholonomic point)
//   linkage:      the machine's linkage (p_VP, r_PE, p_VC, r_PD [m], beta_min/max [rad])
//   valve:        the machine's valve (deadband [-], lag [s], flows [m³/s], areas [m²], cylinders)
//   modes:        beta_min/max from the linkage
// Frames: V at the IMU (DESIGN §4). Does not throw (the description is validated when loaded).
#pragma once

#include "dozer/control/params.hpp"
#include "dozer/machine/machine.hpp"

namespace dozer::control {

void apply(const machine::MachineDescription& m, ControlParams& p);

// ControlParams{} with apply(m) (tests, tools).
ControlParams params_for(const machine::MachineDescription& m, ControlParams p = {});

}  // namespace dozer::control
