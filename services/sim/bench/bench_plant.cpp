// bench_sim: in-process plant stepping on the `gentle` scenario with a fixed dig (DigDriver: 6 cm
// below the initial surface, lift at x = 28 m).
// Reports `realtime_factor` = simulated seconds per CPU second of the benchmark thread (the plant
// alone; issue 17 asks ≥ 100× of the simulator with its lidar, so the plant is a small part of
// that budget) and `goal_ratio` = realtime_factor / 100. The runner cases (lidar off / inline /
// threaded, bench_runner.cpp) and the closed loop give wall and CPU factors of the whole
// process. This file owns main(); other bench_sim cases (the lidar, added from
// services/sim/sensors with target_sources) only register BENCHMARKs.
#include "dozer/sim/dig_driver.hpp"
#include "dozer/sim/plant.hpp"
#include "dozer/sim/sim_config.hpp"

#include <benchmark/benchmark.h>

#include <memory>
#include <string>

namespace {

using dozer::sim::Plant;

struct Gentle {
  dozer::sim::MachineParams machine;
  dozer::sim::ScenarioFile file;
};

const Gentle& gentle() {
  static const Gentle g = [] {
    const std::string root = DOZER_SOURCE_DIR;
    Gentle out{dozer::sim::load_machine(root + "/config/machine/dh13k.yaml"),
               dozer::sim::load_scenario(root + "/config/scenarios/gentle.yaml")};
    out.file.scenario.driver.initial_beta = 0.0;
    return out;
  }();
  return g;
}

const dozer::sim::DigDriver kDig{0.06, 28.0, 0.3, 3.0};

// One iteration = 10 simulated seconds of the pass (plant construction excluded).
void BM_PlantGentle(benchmark::State& state) {
  const Gentle& g = gentle();
  auto plant = std::make_unique<Plant>(g.machine, g.file.scenario, g.file.scenario.seed);
  double simulated = 0.0;
  for (auto _ : state) {
    if (plant->finished()) {
      state.PauseTiming();
      plant = std::make_unique<Plant>(g.machine, g.file.scenario, g.file.scenario.seed);
      state.ResumeTiming();
    }
    for (int i = 0; i < 2000; ++i) {  // 5 ms control period
      kDig.apply(*plant);
      plant->step(0.005);
    }
    simulated += 10.0;
    benchmark::DoNotOptimize(plant->state().p_IV_I);
  }
  state.counters["realtime_factor"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
  state.counters["goal_ratio"] = benchmark::Counter(simulated / 100.0, benchmark::Counter::kIsRate);
  state.counters["pile_m3"] = plant->state().pile_volume;
}
BENCHMARK(BM_PlantGentle)->Unit(benchmark::kMillisecond);

// Building the plant (terrain from the scenario, 1201 × 241 nodes).
void BM_PlantConstruct(benchmark::State& state) {
  const Gentle& g = gentle();
  for (auto _ : state) {
    Plant p(g.machine, g.file.scenario, g.file.scenario.seed);
    benchmark::DoNotOptimize(p.state().p_IV_I);
  }
}
BENCHMARK(BM_PlantConstruct)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
