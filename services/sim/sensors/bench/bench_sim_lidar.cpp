// Lidar frame generation: one 2590-point YVT-35LX frame ray-cast onto a 60 m × 12 m terrain
// (0.05 m cells, the simulator's resolution) with the blade, masts, arms and dust.
#include <benchmark/benchmark.h>

#include <cmath>

#include "dozer/sim/sensors/lidar.hpp"

namespace {

using dozer::sim::MachineParams;
using dozer::sim::PlantState;
using dozer::sim::Terrain;
using namespace dozer::sim::sensors;

Terrain rolling_terrain() {
  Terrain t(Eigen::Vector2d(-10.0, -6.0), 0.05, 1201, 241, 0.3);
  for (int iy = 0; iy < t.ny(); ++iy) {
    for (int ix = 0; ix < t.nx(); ++ix) {
      const Eigen::Vector2d q = t.position({ix, iy});
      const double z = 0.3 * std::sin(0.3 * q.x()) + 0.05 * std::sin(1.7 * q.x() + 0.9 * q.y());
      t.set_node({ix, iy}, z, z - 0.3);
    }
  }
  t.refresh_block_bounds();
  return t;
}

PlantState parked_on(const Terrain& t) {
  PlantState s;
  s.p_IV_I = Eigen::Vector3d(0.0, 0.0, t.surface_height(0.0, 0.0) + 1.8);
  s.p_IE_I = Eigen::Vector3d(3.35, 0.0, t.surface_height(3.35, 0.0));
  return s;
}

void BM_LidarFrame(benchmark::State& state) {
  const Terrain terrain = rolling_terrain();
  const PlantState s = parked_on(terrain);
  Lidar lidar(LidarParams{}, MachineParams{}, make_rng(1, 7));
  LidarFrame f;
  double t0 = 0.0;
  for (auto _ : state) {
    lidar.generate_frame(s, terrain, t0, f);
    t0 += 0.05;
    benchmark::DoNotOptimize(f.points.data());
  }
  state.counters["points_per_frame"] = static_cast<double>(f.points.size());
  state.counters["returns"] = static_cast<double>(f.returns);
  state.counters["points_per_s"] =
      benchmark::Counter(static_cast<double>(f.points.size()), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_LidarFrame)->Unit(benchmark::kMillisecond);

// Streaming: the frame cast in 50 steps of 1 ms, as the simulator does (per-point pose).
void BM_LidarStreaming(benchmark::State& state) {
  const Terrain terrain = rolling_terrain();
  PlantState s = parked_on(terrain);
  Lidar lidar(LidarParams{}, MachineParams{}, make_rng(1, 7));
  LidarFrame f;
  int k = 0;
  for (auto _ : state) {
    for (int i = 0; i < 50; ++i, ++k) {
      s.t = k * 1e-3;
      benchmark::DoNotOptimize(lidar.step(s, terrain, f));
    }
  }
}
BENCHMARK(BM_LidarStreaming)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
