// Parameters of the simulated machine: the machine description of common/machine
// (dozer::machine::MachineDescription, config/machine/*.yaml), the same struct dozer-control and
// dozer-mapping take their model from. The plant uses it as it is; the names below are the
// simulator's spellings of the same types (no second definition). Frames: V is the vehicle body
// at the cabin IMU (x forward, y left, z up); e is the blade cutting-edge centre. SI units.
#pragma once

#include "dozer/machine/machine.hpp"

namespace dozer::sim {

using BodyParams = machine::Body;
using TrackParams = machine::Track;
using LinkageParams = machine::Linkage;
using ValveParams = machine::Valve;
using HstParams = machine::Hst;
using BladeParams = machine::Blade;
using MachineParams = machine::MachineDescription;

// Throws std::invalid_argument naming the offending field and value.
using machine::validate;

}  // namespace dozer::sim
