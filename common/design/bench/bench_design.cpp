// bench_design: the design lookup the 5 ms loop makes (DesignGrid::at, bilinear on the
// rasterised grid) against its peer, the exact TIN lookup by a search over the faces (what the
// loop would do without the grid), and the off-loop rasterisation of a site-sized TIN.
// Fixture: a 200 m × 200 m wavy design as a regular TIN of 5 m triangles (1 681 vertices, 3 200
// faces), rasterised at 0.25 m (641 601 nodes). Prints ratio = TIN search / grid lookup.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <random>
#include <vector>

#include "dozer/design/grid.hpp"

namespace {

using dozer::design::DesignGrid;
using dozer::design::Tin;

Tin wavy(double size, double step) {
  Tin t;
  t.name = "wavy";
  const int n = static_cast<int>(size / step) + 1;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const double x = i * step, y = j * step;
      t.p_I.emplace_back(x, y, 100.0 + 0.5 * std::sin(x / 17.0) + 0.3 * std::cos(y / 11.0) + 0.01 * x);
    }
  }
  for (int j = 0; j + 1 < n; ++j) {
    for (int i = 0; i + 1 < n; ++i) {
      const auto a = static_cast<std::uint32_t>(j * n + i);
      const auto b = a + 1, c = a + static_cast<std::uint32_t>(n) + 1, d = a + static_cast<std::uint32_t>(n);
      t.faces.push_back({a, b, c});
      t.faces.push_back({a, c, d});
    }
  }
  return t;
}

const Tin& tin() {
  static const Tin t = wavy(200.0, 5.0);
  return t;
}

const DesignGrid& grid() {
  static const DesignGrid g = [] {
    DesignGrid d;
    d.build(tin(), {0.25, 1u << 22}, 1);
    return d;
  }();
  return g;
}

std::vector<Eigen::Vector2d> points() {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(1.0, 199.0);
  std::vector<Eigen::Vector2d> p(1024);
  for (auto& q : p) q = {u(rng), u(rng)};
  return p;
}

// The peer: the exact elevation by a linear search for the face containing the point.
double tin_search(const Tin& t, double x, double y) {
  for (const auto& f : t.faces) {
    const Eigen::Vector3d& a = t.p_I[f[0]];
    const Eigen::Vector3d& b = t.p_I[f[1]];
    const Eigen::Vector3d& c = t.p_I[f[2]];
    const double d = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
    const double w1 = ((x - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (y - a.y())) / d;
    const double w2 = ((b.x() - a.x()) * (y - a.y()) - (x - a.x()) * (b.y() - a.y())) / d;
    if (w1 >= 0 && w2 >= 0 && w1 + w2 <= 1) return a.z() + w1 * (b.z() - a.z()) + w2 * (c.z() - a.z());
  }
  return std::nan("");
}

void BM_GridLookup(benchmark::State& state) {
  const DesignGrid& g = grid();
  const auto p = points();
  std::size_t k = 0;
  for (auto _ : state) {
    const auto& q = p[k++ & 1023];
    benchmark::DoNotOptimize(g.at(q.x(), q.y()));
  }
}
BENCHMARK(BM_GridLookup);

void BM_TinSearch(benchmark::State& state) {
  const Tin& t = tin();
  const auto p = points();
  std::size_t k = 0;
  for (auto _ : state) {
    const auto& q = p[k++ & 1023];
    benchmark::DoNotOptimize(tin_search(t, q.x(), q.y()));
  }
}
BENCHMARK(BM_TinSearch);

// Both in one loop, for the side-by-side ratio (TIN search time / grid lookup time).
void BM_Ratio(benchmark::State& state) {
  const DesignGrid& g = grid();
  const Tin& t = tin();
  const auto p = points();
  double grid_s = 0.0, tin_s = 0.0, max_dz = 0.0;
  for (auto _ : state) {
    auto t0 = std::chrono::steady_clock::now();
    double sg = 0.0;
    for (const auto& q : p) sg += g.at(q.x(), q.y()).z;
    auto t1 = std::chrono::steady_clock::now();
    double st = 0.0;
    for (const auto& q : p) st += tin_search(t, q.x(), q.y());
    auto t2 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(sg + st);
    grid_s += std::chrono::duration<double>(t1 - t0).count();
    tin_s += std::chrono::duration<double>(t2 - t1).count();
  }
  for (const auto& q : p) max_dz = std::max(max_dz, std::abs(g.at(q.x(), q.y()).z - tin_search(t, q.x(), q.y())));
  const double n = static_cast<double>(state.iterations()) * static_cast<double>(p.size());
  state.counters["grid_ns"] = grid_s / n * 1e9;
  state.counters["tin_search_ns"] = tin_s / n * 1e9;
  state.counters["ratio"] = tin_s / grid_s;
  state.counters["max_abs_dz_mm"] = max_dz * 1e3;  // grid vs exact TIN at the sampled points
}
BENCHMARK(BM_Ratio)->Unit(benchmark::kMillisecond);

void BM_Rasterise(benchmark::State& state) {
  for (auto _ : state) {
    DesignGrid g;
    g.build(tin(), {0.25, 1u << 22}, 1);
    benchmark::DoNotOptimize(g.nodes_inside());
  }
  state.counters["nodes"] = static_cast<double>(grid().nx()) * grid().ny();
}
BENCHMARK(BM_Rasterise)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
