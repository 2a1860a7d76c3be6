// All parameters of the control cores. The tuning is read from the `control:` section of
// config/control.yaml (dozer::config: unknown keys are errors, ranges checked, the bad value in
// the message); the machine's part (linkage, valve, drive/HST, track geometry, mass, GNSS
// antenna) is not a key there: control::apply (machine_model.hpp) fills it from the machine
// description, config/machine/*.yaml. Defaults are dozer::machine's (the dh13k file).
#pragma once

#include "dozer/config/config.hpp"
#include "dozer/control/blade_law.hpp"
#include "dozer/control/blade_position.hpp"
#include "dozer/control/design_law.hpp"
#include "dozer/control/localization.hpp"
#include "dozer/control/modes.hpp"
#include "dozer/control/traction.hpp"

namespace dozer::control {

struct ControlParams {
  double period = 0.005;         // [s] control cycle
  double c_Ld_default = 0.55;    // [-] target load before the operator sets one
  double c_Ld_max = 0.7;         // [-] operator targets are clamped to this
  int nhc_every = 10;            // apply the nonholonomic update every N IMU samples
  double init_accel_tau = 0.2;   // [s] low-pass of f_V used to level the filter at start
  double max_reference_lead = 0.15;  // [m] |z_d − z_edge| limit: z_d waits for a stalled edge
  LocalizationParams localization;
  DriveParams drive;
  LoadFilterParams load_filter;
  SlipParams slip;
  BladeLawParams blade;
  LinkageModel linkage;  // machine (apply)
  ValveModel valve;      // machine (apply)
  PositionControlParams position;
  ModeParams modes;      // beta_min/max: the machine's linkage (apply)
  DesignLawParams design;  // blade_width: the machine's blade (apply); docs/design.md
};

void read(const config::Node& n, LocalizationParams& p);
void read(const config::Node& n, DriveParams& p);
void read(const config::Node& n, LoadFilterParams& p);
void read(const config::Node& n, SlipParams& p);
void read(const config::Node& n, BladeLawParams& p);
void read(const config::Node& n, PositionControlParams& p);
void read(const config::Node& n, ModeParams& p);
void read(const config::Node& n, DesignLawParams& p);
void read(const config::Node& n, ControlParams& p);

}  // namespace dozer::control
