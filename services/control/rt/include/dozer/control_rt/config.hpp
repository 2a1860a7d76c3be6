// dozer-control's whole config file (config/control.yaml): the shell's sections (dds, log,
// health), the control cores' `control:`, the real-time shell's `rt:`, the path check's
// `map_check:` and the design surface's `design_check:`. The service and the in-process closed loop read it with the same reader, so a
// key means the same in both (docs/control.md lists every key).
#pragma once

#include "dozer/config/config.hpp"
#include "dozer/control/params.hpp"
#include "dozer/control_rt/design_intake.hpp"
#include "dozer/control_rt/map_mirror.hpp"
#include "dozer/control_rt/rt_loop.hpp"
#include "dozer/machine/machine_config.hpp"
#include "dozer/service/shell.hpp"

namespace dozer::control_rt {

struct ControlConfig : service::CommonConfig {
  std::string machine = "config/machine/dh13k.yaml";  // machine description (control::apply)
  machine::Override machine_override;                 // the controller's model ≠ the machine
  control::ControlParams control;  // `control:` section (docs/control.md)
  RtConfig rt;                     // `rt:` transports and scheduling
  MapCheckParams map_check;        // `map_check:` nominal path vs map mirror
  DesignCheckParams design_check;  // `design_check:` the design surface's bounds (docs/design.md)
};
void read(const config::Node& n, ControlConfig& c);

}  // namespace dozer::control_rt
