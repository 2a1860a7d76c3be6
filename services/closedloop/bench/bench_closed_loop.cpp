// bench_sim case: the whole in-process closed loop on the `gentle` scenario — plant, sensors and
// their CAN/NMEA encoders, the lidar packed as PointCloud2, dozer-mapping's pipeline (filter,
// fusion, obstacles, tiles encoded), dozer-control's node (intake, control step, valve frame)
// and its map mirror and path check — one full pass per iteration. `realtime_factor` =
// simulated seconds per CPU second (issue 11 goal: ≥ 25×). Linked into bench_sim, whose main()
// is in services/sim/bench/bench_plant.cpp.
#include <benchmark/benchmark.h>

#include <string>

#include "dozer/closedloop/closed_loop.hpp"

namespace {

void BM_ClosedLoopGentle(benchmark::State& state) {
  const std::string root = DOZER_SOURCE_DIR;
  dozer::closedloop::ClosedLoopOptions o;
  o.scenario = root + "/config/scenarios/gentle.yaml";
  o.machine = root + "/config/machine/dh13k.yaml";
  o.control_config = root + "/config/control.yaml";
  o.mapping_config = root + "/config/mapping.yaml";
  double simulated = 0.0;
  for (auto _ : state) {
    const auto r = dozer::closedloop::run_closed_loop(o);
    simulated += r.sim_time;
    benchmark::DoNotOptimize(r.summary.load_rms_error);
  }
  state.counters["realtime_factor"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ClosedLoopGentle)->Unit(benchmark::kMillisecond)->Iterations(2);

}  // namespace
