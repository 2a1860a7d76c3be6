// The simulator in-process for the mapping tests: the `gentle` scenario's plant, the YVT-35LX
// lidar model (with its ground-truth labels) and the mapping parameters of config/mapping.yaml
// with the machine description it names (lidar mount, self-filter boxes).
// Times are plant seconds; vehicle states are the plant's true pose (zero covariance).
#pragma once

#include <string>

#include "dozer/config/config.hpp"
#include "dozer/mapping/cloud_msg.hpp"
#include "dozer/mapping/config.hpp"
#include "dozer/mapping/machine_model.hpp"
#include "dozer/mapping/service_config.hpp"
#include "dozer/mapping/pose_history.hpp"
#include "dozer/sim/plant.hpp"
#include "dozer/sim/sensors/lidar.hpp"
#include "dozer/sim/sensors/noise.hpp"
#include "dozer/sim/sim_config.hpp"

namespace dozer::mapping::test {

inline std::string repo(const std::string& rel) { return std::string(DOZER_SOURCE_DIR) + "/" + rel; }

inline MappingParams shipped_params() {
  const auto c = config::load_file<ServiceConfig>(repo("config/mapping.yaml"));
  MappingParams p = c.mapping;
  apply(machine::load_machine(repo(c.machine), c.machine_override), p);
  return p;
}

inline VehicleSample sample_of(const sim::PlantState& s) {
  VehicleSample v;
  v.t = s.t;
  v.p_IV_I = s.p_IV_I;
  v.q_IV = s.q_IV;
  v.p_IE_I = s.p_IE_I;
  v.q_IE = s.q_IE;
  return v;
}

inline void to_buffer(const sim::sensors::LidarFrame& f, CloudBuffer& out) {
  out.stamp = f.t0;
  out.x.clear();
  out.y.clear();
  out.z.clear();
  out.t.clear();
  out.prefilter.clear();
  for (const auto& p : f.points) {
    out.x.push_back(p.p_s.x());
    out.y.push_back(p.p_s.y());
    out.z.push_back(p.p_s.z());
    out.t.push_back(p.t);
  }
}

struct SimRig {
  sim::ScenarioFile file;
  sim::MachineParams machine;
  sim::Plant plant;
  sim::sensors::Lidar lidar;
  sim::sensors::LidarFrame frame;

  explicit SimRig(std::uint64_t seed = 2, const std::string& scenario = "config/scenarios/gentle.yaml",
                  const sim::sensors::LidarParams& lidar_params = {})
      : file(sim::load_scenario(repo(scenario))),
        machine(sim::load_machine(repo(file.machine))),
        plant(machine, file.scenario, seed),
        lidar(lidar_params, machine, sim::sensors::make_rng(seed, 11)) {}

  // Steps the plant by 10 ms; `on_state` gets every state, returns true when a lidar frame
  // completed (in `frame`).
  template <class F>
  bool step(F&& on_state) {
    plant.step(0.01);
    on_state(plant.state());
    return lidar.step(plant.state(), plant.terrain(), frame);
  }
};

}  // namespace dozer::mapping::test
