// bench_sim cases: the simulated machine as the in-process loop steps it (sim::Runner: plant, every
// sensor, valve driver; no sink, no encoders) on the `gentle` scenario under the fixed 6 cm dig of
// BM_PlantGentle, for 20 s of plant time per iteration, with the lidar off, cast on the stepping
// thread (kInline) or cast on the runner's lidar thread while the plant steps (kThreaded, the
// in-process mode; the same frames). Counters: `realtime_factor` = simulated seconds per wall
// second (the second core helps only kThreaded; measure on an otherwise idle machine),
// `goal_ratio` = realtime_factor / 100 (issue 17: ≥ 100× with the lidar), `cpu_factor` =
// simulated seconds per CPU second of all the process's threads (the cost, independent of load
// from other processes as long as this one gets its cores). Linked into bench_sim, whose main()
// is in services/sim/bench/bench_plant.cpp.
#include <benchmark/benchmark.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <string>

#include "dozer/sim/runner.hpp"

namespace {

using dozer::sim::LidarMode;

double process_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void BM_RunnerGentle(benchmark::State& state, LidarMode mode) {
  const std::string root = DOZER_SOURCE_DIR;
  dozer::sim::RunnerInputs in = dozer::sim::load_runner_inputs(
      root + "/config/scenarios/gentle.yaml", root + "/config/machine/dh13k.yaml");
  in.scenario.scenario.driver.initial_beta = 0.0;
  dozer::sim::RunnerOptions o;
  o.lidar = mode;
  o.duration = 20.0;
  // DigDriver (dig_driver.hpp) through the runner's valve: 6 cm below the initial surface, lift
  // at x = 28 m.
  constexpr double kDepth = 0.06, kXLift = 28.0, kLift = 0.3, kGain = 3.0;
  double simulated = 0.0, wall = 0.0, cpu = 0.0;
  std::uint64_t frames = 0;
  for (auto _ : state) {
    dozer::sim::Runner r(in, o, nullptr);  // construction (terrain build) not timed
    const auto w0 = std::chrono::steady_clock::now();
    const double c0 = process_cpu_s();
    while (!r.finished()) {
      const auto& s = r.plant().state();
      const double ground = r.plant().initial_terrain().surface_height(s.p_IE_I.x(), s.p_IE_I.y());
      const double z_ref = s.p_IE_I.x() < kXLift ? ground - kDepth : ground + kLift;
      r.set_valve_command(std::clamp(kGain * (z_ref - s.p_IE_I.z()), -1.0, 1.0));
      r.step();
    }
    cpu += process_cpu_s() - c0;
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    simulated += r.time();
    frames += r.lidar_frames();
    state.SetIterationTime(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count());
  }
  state.counters["realtime_factor"] = simulated / wall;
  state.counters["goal_ratio"] = simulated / wall / 100.0;
  state.counters["cpu_factor"] = simulated / cpu;
  state.counters["lidar_frames_per_sim_s"] = static_cast<double>(frames) / simulated;
}
BENCHMARK_CAPTURE(BM_RunnerGentle, lidar_off, LidarMode::kOff)
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime()
    ->MinTime(2.0);
BENCHMARK_CAPTURE(BM_RunnerGentle, lidar_inline, LidarMode::kInline)
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime()
    ->MinTime(2.0);
BENCHMARK_CAPTURE(BM_RunnerGentle, lidar_threaded, LidarMode::kThreaded)
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime()
    ->MinTime(2.0);

}  // namespace
