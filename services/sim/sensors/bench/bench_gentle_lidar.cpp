// bench_sim case: the in-process `gentle` pass with the lidar — the plant under the same fixed
// dig as BM_PlantGentle plus one 2590-point YVT-35LX frame ray-cast every 50 ms (20 Hz) on the
// terrain the blade is cutting, all on one thread. `realtime_factor` = simulated seconds per CPU
// second, `goal_ratio` = realtime_factor / 100 (issue 17: the simulator with the lidar >= 100x;
// BM_RunnerGentle/lidar_threaded casts on a second thread). Linked into bench_sim, whose main()
// is in bench/bench_plant.cpp.
#include <benchmark/benchmark.h>

#include <memory>
#include <string>

#include "dozer/sim/dig_driver.hpp"
#include "dozer/sim/plant.hpp"
#include "dozer/sim/sensors/lidar.hpp"
#include "dozer/sim/sim_config.hpp"

namespace {

using dozer::sim::Plant;
using namespace dozer::sim::sensors;

// One iteration = 10 simulated seconds: 2000 control periods of 5 ms, a lidar frame every 10.
void BM_GentleWithLidar(benchmark::State& state) {
  const std::string root = DOZER_SOURCE_DIR;
  const auto machine = dozer::sim::load_machine(root + "/config/machine/dh13k.yaml");
  auto file = dozer::sim::load_scenario(root + "/config/scenarios/gentle.yaml");
  file.scenario.driver.initial_beta = 0.0;
  const dozer::sim::DigDriver dig{0.06, 28.0, 0.3, 3.0};
  auto plant = std::make_unique<Plant>(machine, file.scenario, file.scenario.seed);
  Lidar lidar(LidarParams{}, machine, make_rng(file.scenario.seed, 7));
  LidarFrame frame;
  double simulated = 0.0;
  std::int64_t frames = 0;
  for (auto _ : state) {
    if (plant->finished()) {
      state.PauseTiming();
      plant = std::make_unique<Plant>(machine, file.scenario, file.scenario.seed);
      state.ResumeTiming();
    }
    for (int i = 0; i < 2000; ++i) {
      dig.apply(*plant);
      plant->step(0.005);
      if (i % 10 == 9) {
        plant->terrain_mut().refresh_block_bounds();
        lidar.generate_frame(plant->state(), plant->terrain(), plant->state().t, frame);
        ++frames;
      }
    }
    simulated += 10.0;
    benchmark::DoNotOptimize(frame.points.data());
  }
  state.counters["realtime_factor"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
  state.counters["goal_ratio"] = benchmark::Counter(simulated / 100.0, benchmark::Counter::kIsRate);
  state.counters["lidar_frames_per_s"] =
      benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_GentleWithLidar)->Unit(benchmark::kMillisecond);

}  // namespace
