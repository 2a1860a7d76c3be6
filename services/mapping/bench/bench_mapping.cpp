// bench_mapping — throughput of the mapping core against its peer (issue 4, DESIGN §11):
//   ElevationMap_Frame/N        full per-point update (pose interpolation, variance propagation,
//                               gating, fusion, forgetfulness), single thread, N points/frame
//   OctoMap_InsertPointCloud/N  octomap::OcTree::insertPointCloud at 0.2 m, 20 m max range, on
//                               the same clouds (in I)
//   ElevationMap_NominalPathFit/rows:1  one nominal-path fit (8 m, default PathParams: N = 13,
//                               ±0.6 m) as dozer-mapping fits it (each line of cells across read
//                               once, shared by the N windows on it); /rows:0 the full refit that
//                               reads every window afresh (the reference); the ratio is printed
//   ElevationMap_TileEncode / TileDecode  codec MB/s (of raw float32 elevation + variance) and
//                               compression_ratio against that raw size, the codec's default
//                               format (v3, 16 variance codes/octave: what the map store keeps);
//                               the encoder also reports the bytes of each stream (bytes_bitmap,
//                               bytes_z, bytes_var, bytes_age, bytes_header) and the elevation
//                               predictor chosen. …Var8: v3 at 8 codes/octave, what dozer-mapping
//                               publishes by default (publish.variance_codes_per_octave);
//                               …V2: the zstd format v2
// Frames: a YVT-35LX-like fan (37 lines × 70 = 2590 points) and a dense 128 × 1024 = 131 072
// point frame, from a lidar 2.1 m above undulating terrain (the `undulating` scenario's profile),
// vehicle moving at 0.4 m/s. At the end the ElevationMap/OctoMap ratios are printed.
#include <benchmark/benchmark.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "dozer/mapping/integrator.hpp"
#include "dozer/mapping/nominal_path.hpp"
#include "dozer/maptile/codec.hpp"

namespace {

using namespace dozer::mapping;

// The `undulating` scenario's profile: gradient segments from x = 3 m, two bumps, roughness.
double undulating(double x, double y) {
  const double seg_len[5] = {6, 6, 7, 6, 20};
  const double grad[5] = {0.04, -0.03, 0.05, -0.04, 0.0};
  double z = 0.0;
  double s = 3.0;
  for (int i = 0; i < 5 && x > s; ++i) {
    z += grad[i] * std::min(x - s, seg_len[i]);
    s += seg_len[i];
  }
  z += 0.05 * std::exp(-std::pow((x - 9.0) / 1.25, 2)) - 0.04 * std::exp(-std::pow((x - 23.0) / 1.5, 2));
  z += 0.015 * std::sin(12.6 * x + 1.0) * std::cos(9.7 * y);
  return z;
}

struct Scene {
  std::vector<float> x, y, z, t;
  octomap::Pointcloud cloud_I;
  octomap::point3d origin;
  PoseHistory history;
  MappingParams params;
  Eigen::Isometry3d X_VS;
};

Scene make_scene(int lines, int per_line) {
  Scene sc;
  sc.params.noise.variance_max = 0.01;
  sc.X_VS = sc.params.mount.X_VS();
  for (double t = 0.0; t <= 2.0; t += 0.01) {
    VehicleSample v;
    v.t = t;
    v.p_IV_I = Eigen::Vector3d(5.0 + 0.4 * t, 0.0, 0.8 + undulating(5.0 + 0.4 * t, 0.0));
    v.pose_covariance.diagonal() << 1e-4, 1e-4, 4e-4, 1e-5, 1e-5, 1e-4;
    v.p_IE_I = v.p_IV_I + Eigen::Vector3d(3.0, 0.0, -0.8);
    sc.history.push(v);
  }
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, 0.015);
  const int n = lines * per_line;
  for (int l = 0; l < lines; ++l) {
    const double el = (20.0 - 40.0 * (l + 0.5) / lines) * std::numbers::pi / 180.0;  // ±20° about the axis
    for (int b = 0; b < per_line; ++b) {
      const double az = (-105.0 + 210.0 * (b + 0.5) / per_line) * std::numbers::pi / 180.0;
      const auto tp = static_cast<float>(0.05 * (l * per_line + b) / n);
      const auto v = *sc.history.at(1.0 + static_cast<double>(tp));
      const Eigen::Isometry3d X_IS = v.X_IV() * sc.X_VS;
      const Eigen::Vector3d d_s(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      const Eigen::Vector3d d_I = X_IS.linear() * d_s;
      const Eigen::Vector3d o = X_IS.translation();
      double r = std::numeric_limits<double>::quiet_NaN();
      if (d_I.z() < -1e-3) {
        // Plane at the local ground height, then one Newton step onto the surface.
        const double z0 = undulating(o.x(), o.y());
        r = (z0 - o.z()) / d_I.z();
        const Eigen::Vector3d p = o + r * d_I;
        r += (undulating(p.x(), p.y()) - p.z()) / d_I.z();
        if (!(r > 0.3 && r < 35.0)) r = std::numeric_limits<double>::quiet_NaN();
      }
      if (std::isfinite(r)) r += noise(rng);
      const Eigen::Vector3d p_s = r * d_s;
      sc.x.push_back(static_cast<float>(p_s.x()));
      sc.y.push_back(static_cast<float>(p_s.y()));
      sc.z.push_back(static_cast<float>(p_s.z()));
      sc.t.push_back(tp);
      if (std::isfinite(r)) {
        const Eigen::Vector3d p_I = X_IS * p_s;
        sc.cloud_I.push_back(static_cast<float>(p_I.x()), static_cast<float>(p_I.y()), static_cast<float>(p_I.z()));
      }
    }
  }
  const Eigen::Vector3d o = (*sc.history.at(1.025)).X_IV() * sc.X_VS.translation();
  sc.origin = octomap::point3d(static_cast<float>(o.x()), static_cast<float>(o.y()), static_cast<float>(o.z()));
  return sc;
}

const Scene& scene(int points) {
  static std::map<int, Scene> scenes;
  auto it = scenes.find(points);
  if (it == scenes.end()) {
    it = scenes.emplace(points, points == 2590 ? make_scene(37, 70) : make_scene(128, 1024)).first;
  }
  return it->second;
}

void ElevationMap_Frame(benchmark::State& state) {
  const Scene& sc = scene(static_cast<int>(state.range(0)));
  ElevationMap map(sc.params.grid, sc.params.forget);
  CloudIntegrator integ(sc.params);
  double stamp = 1.0;
  std::uint64_t fused = 0;
  for (auto _ : state) {
    const CloudView view{stamp, sc.x, sc.y, sc.z, sc.t, {}};
    const FrameResult r = integ.integrate(view, sc.history, map);
    fused += r.counters.fused;
    benchmark::DoNotOptimize(r);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(sc.x.size()));
  state.counters["fused_fraction"] = static_cast<double>(fused) / (static_cast<double>(state.iterations()) * static_cast<double>(sc.x.size()));
}
BENCHMARK(ElevationMap_Frame)->Arg(2590)->Arg(131072)->Unit(benchmark::kMicrosecond);

void OctoMap_InsertPointCloud(benchmark::State& state) {
  const Scene& sc = scene(static_cast<int>(state.range(0)));
  octomap::OcTree tree(0.2);
  for (auto _ : state) {
    tree.insertPointCloud(sc.cloud_I, sc.origin, 20.0);
  }
  // Same denominator as ElevationMap_Frame: every point of the frame.
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(sc.x.size()));
}
BENCHMARK(OctoMap_InsertPointCloud)->Arg(2590)->Arg(131072)->Unit(benchmark::kMicrosecond);

void ElevationMap_NominalPathFit(benchmark::State& state) {
  const Scene& sc = scene(131072);
  ElevationMap map(sc.params.grid, sc.params.forget);
  CloudIntegrator integ(sc.params);
  for (int i = 0; i < 20; ++i) integ.integrate(CloudView{1.0 + 0.05 * i, sc.x, sc.y, sc.z, sc.t, {}}, sc.history, map);
  NominalPathFitter fitter(sc.params.path, state.range(0) != 0 ? WindowSampling::kRows : WindowSampling::kWindows);
  const Eigen::Vector3d e = sc.history.at(1.0)->p_IE_I;
  int k = 0;
  for (auto _ : state) {
    const NominalPath& p = fitter.fit(map, 1.0 + 0.01 * k, e + Eigen::Vector3d(0.004 * (k % 50), 0, 0), 0.0);
    benchmark::DoNotOptimize(p.confidence);
    ++k;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));  // fits
  state.counters["valid"] = fitter.last().valid ? 1.0 : 0.0;
  if (!fitter.last().valid) std::fprintf(stderr, "path invalid: %s\n", fitter.last().invalid_reason.c_str());
}
BENCHMARK(ElevationMap_NominalPathFit)->ArgName("rows")->Arg(1)->Arg(0)->Unit(benchmark::kMicrosecond);

// A tile of the map after 2 s of dense frames (fresh range noise in each) of the undulating
// terrain from a standing machine: the cells the lidar saw; the rest NaN.
dozer::maptile::TileLayers mapped_tile() {
  const Scene& sc = scene(131072);
  ElevationMap map(sc.params.grid, sc.params.forget);
  CloudIntegrator integ(sc.params);
  PoseHistory still;
  VehicleSample v = *sc.history.at(1.0);
  for (double t = 0.0; t <= 4.0; t += 0.01) {  // within PoseHistory::kCapacity
    v.t = t;
    still.push(v);
  }
  std::mt19937 rng(2);
  std::normal_distribution<float> noise(0.0F, 0.015F);
  std::vector<float> x = sc.x, y = sc.y, z = sc.z;
  for (int i = 0; i < 40; ++i) {
    for (std::size_t k = 0; k < x.size(); ++k) {
      const float r = std::sqrt(sc.x[k] * sc.x[k] + sc.y[k] * sc.y[k] + sc.z[k] * sc.z[k]);
      const float f = 1.0F + noise(rng) / r;
      x[k] = sc.x[k] * f;
      y[k] = sc.y[k] * f;
      z[k] = sc.z[k] * f;
    }
    integ.integrate(CloudView{1.0 + 0.05 * i, x, y, z, sc.t, {}}, still, map);
  }
  const Tile* best = nullptr;
  std::size_t best_n = 0;
  map.for_each_tile([&](const Tile& t) {
    std::size_t n = 0;
    for (const Cell& c : t.cells) n += c.observed() ? 1 : 0;
    if (n > best_n) {
      best_n = n;
      best = &t;
    }
  });
  dozer::maptile::TileLayers L;
  L.resize(kTileCells, kTileCells);
  if (best == nullptr) return L;
  for (int i = 0; i < kCellsPerTile; ++i) {
    const Cell& c = best->cells[static_cast<std::size_t>(i)];
    if (!c.observed()) continue;
    L.z[static_cast<std::size_t>(i)] = c.z;
    L.variance[static_cast<std::size_t>(i)] = c.variance;
    L.age[static_cast<std::size_t>(i)] = 3.0F - c.t;
  }
  return L;
}

constexpr double kRawBytes = kCellsPerTile * 8.0;  // float32 elevation + variance

const dozer::maptile::TileLayers& the_mapped_tile() {
  static const dozer::maptile::TileLayers tile = mapped_tile();
  return tile;
}

// Encode of the mapped tile with `opt`; counters: compression_ratio (raw float32 z + variance
// of all cells / encoded bytes), ratio_observed (the same for the observed cells only), and
// where the bytes go (bytes_bitmap, bytes_z, bytes_var, bytes_age: v2 — each stream's zstd
// block, v3 — each stream's share of the range-coded stream; bytes_header: the 24-byte header,
// in v3 with the coded predictor weights) and the predictors chosen (v3: 0 = least squares).
void tile_encode(benchmark::State& state, const dozer::maptile::EncodeOptions& opt) {
  const auto& L = the_mapped_tile();
  std::vector<std::uint8_t> data;
  std::uint32_t crc = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(dozer::maptile::encode(L, data, crc, opt));
  }
  dozer::maptile::EncodeStats st;
  dozer::maptile::encode(L, data, crc, opt, &st);
  state.counters["bytes_bitmap"] = st.compressed[0];
  state.counters["bytes_z"] = st.compressed[1];
  state.counters["bytes_var"] = st.compressed[2];
  state.counters["bytes_age"] = st.compressed[3];
  state.counters["bytes_header"] = static_cast<double>(st.header) + st.header_coded;  // v3: + weights
  state.counters["z_predictor"] = static_cast<double>(st.z_predictor);
  if (opt.version == 3) {
    state.counters["var_predictor"] = static_cast<double>(st.var_predictor);
    state.counters["age_predictor"] = static_cast<double>(st.age_predictor);
  }
  std::size_t observed = 0;
  for (float z : L.z) observed += std::isnan(z) ? 0 : 1;
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * kRawBytes));
  state.counters["compression_ratio"] = kRawBytes / static_cast<double>(data.size());
  state.counters["observed_cells"] = static_cast<double>(observed);
  // Against raw float32 elevation + variance of the observed cells only (the stricter figure).
  state.counters["ratio_observed"] = static_cast<double>(observed) * 8.0 / static_cast<double>(data.size());
}

void tile_decode(benchmark::State& state, const dozer::maptile::EncodeOptions& opt) {
  const auto& L = the_mapped_tile();
  std::vector<std::uint8_t> data;
  std::uint32_t crc = 0;
  dozer::maptile::encode(L, data, crc, opt);
  dozer::maptile::TileLayers out;
  for (auto _ : state) {
    benchmark::DoNotOptimize(dozer::maptile::decode(data, crc, out));
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * kRawBytes));
  state.counters["compression_ratio"] = kRawBytes / static_cast<double>(data.size());
}

// The default format (v3, 16 variance codes per octave).
void ElevationMap_TileEncode(benchmark::State& state) { tile_encode(state, {}); }
BENCHMARK(ElevationMap_TileEncode);
void ElevationMap_TileDecode(benchmark::State& state) { tile_decode(state, {}); }
BENCHMARK(ElevationMap_TileDecode);
// v3 at 8 variance codes per octave (≤ 4.4 % in variance, 2.2 % in σ): the published tiles.
void ElevationMap_TileEncodeVar8(benchmark::State& state) { tile_encode(state, {.version = 3, .var_codes_per_octave = 8}); }
BENCHMARK(ElevationMap_TileEncodeVar8);
void ElevationMap_TileDecodeVar8(benchmark::State& state) { tile_decode(state, {.version = 3, .var_codes_per_octave = 8}); }
BENCHMARK(ElevationMap_TileDecodeVar8);
// The previous format (v2, zstd), for comparison.
void ElevationMap_TileEncodeV2(benchmark::State& state) { tile_encode(state, {.version = 2}); }
BENCHMARK(ElevationMap_TileEncodeV2);
void ElevationMap_TileDecodeV2(benchmark::State& state) { tile_decode(state, {.version = 2}); }
BENCHMARK(ElevationMap_TileDecodeV2);

// Google Benchmark's own display reporter (console, json or csv as --benchmark_format asks),
// with the points/s of each run kept for the ratio; --benchmark_out works as usual.
class RatioReporter : public benchmark::BenchmarkReporter {
 public:
  RatioReporter() : display_(benchmark::CreateDefaultDisplayReporter()) {}
  bool ReportContext(const Context& context) override {
    display_->SetOutputStream(&GetOutputStream());
    display_->SetErrorStream(&GetErrorStream());
    return display_->ReportContext(context);
  }
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      // With --benchmark_repetitions the median stands for the run (under its plain name).
      if (r.run_type == Run::RT_Aggregate && r.aggregate_name != "median") continue;
      const auto it = r.counters.find("items_per_second");
      if (it != r.counters.end()) rate_[r.run_name.str()] = it->second.value;
    }
    display_->ReportRuns(runs);
  }
  void Finalize() override { display_->Finalize(); }
  // The ratios on stderr: stdout carries only the reporter's format (json stays parseable).
  void print_ratios() const {
    for (const char* n : {"2590", "131072"}) {
      const auto a = rate_.find(std::string("ElevationMap_Frame/") + n);
      const auto b = rate_.find(std::string("OctoMap_InsertPointCloud/") + n);
      if (a == rate_.end() || b == rate_.end() || b->second <= 0.0) continue;
      std::fprintf(stderr, "ratio ElevationMap/OctoMap at %s points/frame: %.1f× (%.2f M points/s vs %.3f M points/s)\n",
                   n, a->second / b->second, a->second * 1e-6, b->second * 1e-6);
    }
    const auto rows = rate_.find("ElevationMap_NominalPathFit/rows:1");
    const auto full = rate_.find("ElevationMap_NominalPathFit/rows:0");
    if (rows != rate_.end() && full != rate_.end() && rows->second > 0.0 && full->second > 0.0) {
      std::fprintf(stderr,
                   "ratio nominal-path fit full/shared rows: %.1f× (%.1f µs vs %.1f µs CPU per fit; at 10 Hz "
                   "%.2f %% of a core)\n",
                   rows->second / full->second, 1e6 / rows->second, 1e6 / full->second, 10.0 * 100.0 / rows->second);
    }
  }

 private:
  std::unique_ptr<benchmark::BenchmarkReporter> display_;
  std::map<std::string, double> rate_;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.print_ratios();
  benchmark::Shutdown();
  return 0;
}
