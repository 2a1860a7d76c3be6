// The mapper's model of the machine, taken from the machine description
// (config/machine/*.yaml, dozer::machine::MachineDescription): the lidar mount X_VS
// (mounts.lidar: p_VS_V [m], rpy_VS [rad]) and the self-filter boxes (self_filter.boxes_V in V,
// boxes_E in e [m]). The one way machine values enter MappingParams; the service shell, the
// in-process loop and tests call it with the description they loaded. Does not throw.
#pragma once

#include "dozer/machine/machine.hpp"
#include "dozer/mapping/params.hpp"

namespace dozer::mapping {

void apply(const machine::MachineDescription& m, MappingParams& p);

}  // namespace dozer::mapping
