// bench_sim case: the whole in-process closed loop on the `gentle` scenario — plant, sensors and
// their CAN/NMEA encoders, the lidar packed as PointCloud2, dozer-mapping's pipeline (filter,
// fusion, obstacles, tiles encoded), dozer-control's node (intake, control step, valve frame)
// and its map mirror and path check — one full pass per iteration, with the mapping on its worker
// thread as in the in-process loop, and the lidar on the runner's lidar thread (the default) or on
// the stepping thread (lidar_inline; the same run). Counters: `realtime_factor` = simulated
// seconds per wall second (measure it on an otherwise idle machine), `goal_ratio` =
// realtime_factor / 100 (issue 17's goal for the simulator; issue 11 asked ≥ 25× of this loop),
// `cpu_factor` = simulated seconds per CPU second of all the process's threads (the cost,
// independent of the second core). Linked into bench_sim, whose main() is in
// services/sim/bench/bench_plant.cpp.
#include <benchmark/benchmark.h>
#include <time.h>

#include <chrono>
#include <string>

#include "dozer/closedloop/closed_loop.hpp"

namespace {

double process_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void BM_ClosedLoopGentle(benchmark::State& state, bool lidar_thread) {
  const std::string root = DOZER_SOURCE_DIR;
  dozer::closedloop::ClosedLoopOptions o;
  o.scenario = root + "/config/scenarios/gentle.yaml";
  o.machine = root + "/config/machine/dh13k.yaml";
  o.control_config = root + "/config/control.yaml";
  o.mapping_config = root + "/config/mapping.yaml";
  o.lidar_thread = lidar_thread;
  double simulated = 0.0, wall = 0.0, cpu = 0.0;
  for (auto _ : state) {
    const auto w0 = std::chrono::steady_clock::now();
    const double c0 = process_cpu_s();
    const auto r = dozer::closedloop::run_closed_loop(o);
    cpu += process_cpu_s() - c0;
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    simulated += r.sim_time;
    benchmark::DoNotOptimize(r.summary.load_rms_error);
  }
  state.counters["realtime_factor"] = simulated / wall;
  state.counters["goal_ratio"] = simulated / wall / 100.0;
  state.counters["cpu_factor"] = simulated / cpu;
}
BENCHMARK_CAPTURE(BM_ClosedLoopGentle, lidar_threaded, true)
    ->Unit(benchmark::kMillisecond)->Iterations(2)->UseRealTime();
BENCHMARK_CAPTURE(BM_ClosedLoopGentle, lidar_inline, false)
    ->Unit(benchmark::kMillisecond)->Iterations(2)->UseRealTime();

}  // namespace
