// Hand-built plant states for the sensor tests: the machine parked on level ground.
#pragma once

#include "dozer/sim/machine.hpp"
#include "dozer/sim/plant.hpp"

namespace dozer::sim::sensors::test {

// V 1.8 m above flat ground at z = 0 (TrackParams::ground_z_V), heading +x_I, blade edge on the
// ground at beta = 0: p_VE = p_VP + r_PE = (0.4 + 2.95, -1.4 - 0.4) = (3.35, -1.8) in V.
inline PlantState parked(double x = 0.0, double y = 0.0, double yaw = 0.0) {
  PlantState s;
  s.q_IV = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  s.p_IV_I = Eigen::Vector3d(x, y, 1.8);
  s.f_IV_V = Eigen::Vector3d(0.0, 0.0, 9.81);
  s.q_IE = s.q_IV;
  s.p_IE_I = s.p_IV_I + s.q_IV * Eigen::Vector3d(3.35, 0.0, -1.8);
  s.yaw = yaw;
  return s;
}

}  // namespace dozer::sim::sensors::test
