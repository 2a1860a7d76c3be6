// A fixed open-loop dig for plant studies, tests and benchmarks (not the product's controller):
// it holds the true cutting edge at `depth` below the initial (pre-pass) surface until the edge
// reaches x_lift along the pass, then raises it to `lift` above that surface. Proportional on
// the true edge elevation in I, through the valve: u = clamp(gain·(z_ref − z_E), −1, 1).
#pragma once

#include "dozer/sim/plant.hpp"

#include <algorithm>

namespace dozer::sim {

struct DigDriver {
  double depth = 0.06;    // [m] below the initial surface
  double x_lift = 25.0;   // edge x in I where the blade is raised [m]
  double lift = 0.3;      // [m] above the initial surface after x_lift
  double gain = 3.0;      // [1/m] (higher gains limit-cycle with the valve lag and body pitch)

  // Sends one valve command for the plant's current state (call once per control period).
  void apply(Plant& p) const {
    const PlantState& s = p.state();
    const double ground = p.initial_terrain().surface_height(s.p_IE_I.x(), s.p_IE_I.y());
    const double z_ref = s.p_IE_I.x() < x_lift ? ground - depth : ground + lift;
    p.set_valve_command(std::clamp(gain * (z_ref - s.p_IE_I.z()), -1.0, 1.0), s.t);
  }
};

}  // namespace dozer::sim
