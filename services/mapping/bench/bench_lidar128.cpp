// bench_mapping, the 128-beam spinning lidar (issue 17 item 2): one second of data at a time.
//
// Frames: 1024 columns × 128 channels at 10 Hz (360° × 45°, the simulator's `model: spinning`,
// 1.31 M points/s), from the lidar mount of the shipped machine (config/machine/dh13k.yaml,
// 2.1 m above ground, pitched 25° down) over the `undulating` profile, the vehicle moving at
// 0.4 m/s. Each frame is a PointCloud2 exactly as dozer-sim packs it with keep_no_return
// (x, y, z, intensity, t float32, 20-byte points, beams without a return as NaN), so all
// 131 072 points of each frame are input; about half return (the other half is sky).
//
//   Lidar128_Pipeline/<filter>_<clearing>  dozer-mapping's MappingPipeline with the shipped
//       config (config/mapping.yaml) but intake.filter fast or pcl, and the obstacle layer's
//       clearing rays as shipped (stride4: every 4th ground point) or per 0.4 m column
//       (cell04: mapping.obstacle.clear_cell 0.4, the dense-lidar setting): per iteration 10 frames through
//       integrate(PointCloud2) — decode in place, filters, map update, obstacle layer,
//       eviction — plus the tile messages every 0.5 s (take_tiles, maptile v3) and the 1 Hz
//       nominal-path fit. Counters: cpu_pct_core (thread CPU time per second of data, in % of
//       one core), goal_ratio = 10 % / cpu_pct_core (≥ 1: the goal is met),
//       frame_ms (CPU per frame), and the CPU per second of data of each part: integrate_ms
//       (decode + map + obstacles), tiles_ms, fit_ms.
//   Lidar128_MapUpdateVsBare  the elevation-map update alone (view_msg + CloudIntegrator on the
//       shipped params, no obstacle list) against a bare loop on the same PointCloud2 bytes:
//       read x, y, z in place, transform with the frame's middle pose, index a flat grid,
//       scalar Kalman fusion with a constant variance — the least a map update must do per
//       point. Both run in every iteration, alternately, on the same thread. Counters:
//       update_ns_per_point, bare_ns_per_point, bare_ratio = bare / update (goal ≥ 0.5: the
//       real update within 2× of the bare bound). /fast runs the integrator's default loop,
//       /reference its reference loop (CloudIntegrator::Loop, the same output bit for bit).
#include <benchmark/benchmark.h>
#include <time.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "dozer/config/config.hpp"
#include "dozer/machine/machine_config.hpp"
#include "dozer/mapping/cloud_msg.hpp"
#include "dozer/mapping/integrator.hpp"
#include "dozer/mapping/machine_model.hpp"
#include "dozer/mapping/pipeline.hpp"
#include "dozer/mapping/service_config.hpp"
#include "sensor_msgs/msg/PointField.h"

namespace {

using namespace dozer::mapping;

constexpr int kColumns = 1024;
constexpr int kChannels = 128;
constexpr double kPeriod = 0.1;       // [s] 10 Hz
constexpr int kFramesPerSecond = 10;  // one iteration = one second of data
constexpr double kT0 = 1.0;           // [s] first frame's stamp

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// The `undulating` scenario's profile (as bench_mapping.cpp's scenes).
double ground(double x, double y) {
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

struct Data {
  ServiceConfig cfg;
  MappingParams params;
  PoseHistory history;
  std::vector<dozer_msgs::msg::VehicleState> states;
  std::vector<sensor_msgs::msg::PointCloud2> frames;  // one second
  std::size_t returns = 0;                            // points with a return, all frames
};

void set_field(sensor_msgs::msg::PointField& f, const char* name, std::uint32_t offset) {
  f.name(name);
  f.offset(offset);
  f.datatype(sensor_msgs::msg::PointField_Constants::FLOAT32);
  f.count(1);
}

Data make_data() {
  Data d;
  const std::string root = DOZER_SOURCE_DIR;
  d.cfg = dozer::config::load_file<ServiceConfig>(root + "/config/mapping.yaml");
  d.params = d.cfg.mapping;
  apply(dozer::machine::load_machine(root + "/" + d.cfg.machine, d.cfg.machine_override), d.params);
  const Eigen::Isometry3d X_VS = d.params.mount.X_VS();
  // 100 Hz states over 3 s; the vehicle 0.8 m above the ground under it (V at the IMU).
  for (int k = 0; k <= 300; ++k) {
    VehicleSample v;
    v.t = 0.01 * k;
    const double x = 5.0 + 0.4 * v.t;
    v.p_IV_I = Eigen::Vector3d(x, 0.0, 0.8 + ground(x, 0.0));
    v.pose_covariance.diagonal() << 1e-4, 1e-4, 4e-4, 1e-5, 1e-5, 1e-4;
    v.p_IE_I = v.p_IV_I + Eigen::Vector3d(3.0, 0.0, -0.8);
    v.q_IE = v.q_IV;
    d.history.push(v);
  }
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, 0.015);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int f = 0; f < kFramesPerSecond; ++f) {
    const double stamp = kT0 + kPeriod * f;
    sensor_msgs::msg::PointCloud2 m;
    m.header().stamp().sec(static_cast<std::int32_t>(std::floor(stamp)));
    m.header().stamp().nanosec(static_cast<std::uint32_t>(std::llround((stamp - std::floor(stamp)) * 1e9)));
    m.header().frame_id(d.cfg.intake.frame_id);
    m.fields().resize(5);
    set_field(m.fields()[0], "x", 0);
    set_field(m.fields()[1], "y", 4);
    set_field(m.fields()[2], "z", 8);
    set_field(m.fields()[3], "intensity", 12);
    set_field(m.fields()[4], "t", 16);
    const std::size_t n = static_cast<std::size_t>(kColumns) * kChannels;
    m.height(1);
    m.width(static_cast<std::uint32_t>(n));
    m.point_step(20);
    m.row_step(static_cast<std::uint32_t>(20 * n));
    m.is_dense(false);
    m.data().resize(20 * n);
    std::size_t i = 0;
    for (int c = 0; c < kColumns; ++c) {
      const double az = -std::numbers::pi + (c + 0.5) * 2.0 * std::numbers::pi / kColumns;
      const double tp = c * kPeriod / kColumns;
      const VehicleSample v = *d.history.at(stamp + tp);
      const Eigen::Isometry3d X_IS = v.X_IV() * X_VS;
      const Eigen::Vector3d o = X_IS.translation();
      for (int ch = 0; ch < kChannels; ++ch, ++i) {
        const double el = (22.5 - 45.0 * ch / (kChannels - 1)) * std::numbers::pi / 180.0;
        const Eigen::Vector3d d_s(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
        const Eigen::Vector3d d_I = X_IS.linear() * d_s;
        double r = nan;
        if (d_I.z() < -1e-3) {
          // Plane at the local ground height, then one Newton step onto the surface.
          r = (ground(o.x(), o.y()) - o.z()) / d_I.z();
          const Eigen::Vector3d p = o + r * d_I;
          r += (ground(p.x(), p.y()) - p.z()) / d_I.z();
          if (!(r > 0.3 && r < 35.0)) r = nan;
        }
        if (std::isfinite(r)) {
          r += noise(rng);
          ++d.returns;
        }
        const float values[5] = {static_cast<float>(r * d_s.x()), static_cast<float>(r * d_s.y()),
                                 static_cast<float>(r * d_s.z()), std::isfinite(r) ? 0.3F : 0.0F,
                                 static_cast<float>(tp)};
        std::memcpy(m.data().data() + 20 * i, values, 20);
      }
    }
    d.frames.push_back(std::move(m));
  }
  return d;
}

const Data& data() {
  static const Data d = make_data();
  return d;
}

void Lidar128_Pipeline(benchmark::State& state, FilterBackend backend, double clear_cell) {
  const Data& d = data();
  MappingParams params = d.params;
  params.obstacle.clear_cell = clear_cell;
  MappingPipeline pipeline(params, backend);
  pipeline.set_lidar_frame(d.cfg.intake.frame_id);
  pipeline.start(0.0);
  for (int k = 0; k <= 300; ++k) {
    const auto s = d.history.at(0.01 * k);
    pipeline.add_state(*s);
  }
  dozer::maptile::EncodeOptions encode;
  encode.var_codes_per_octave = static_cast<std::uint8_t>(d.cfg.publish.variance_codes_per_octave);
  std::vector<dozer_msgs::msg::MapTile> tiles;
  double cpu_integrate = 0.0, cpu_tiles = 0.0, cpu_fit = 0.0;
  std::string refused;
  for (auto _ : state) {
    for (int f = 0; f < kFramesPerSecond; ++f) {
      const double a = thread_cpu_s();
      refused = pipeline.integrate(d.frames[static_cast<std::size_t>(f)]);
      const double b = thread_cpu_s();
      cpu_integrate += b - a;
      if (f % 5 == 4) {  // tiles every 0.5 s
        tiles.clear();
        pipeline.take_tiles(tiles, encode);
        benchmark::DoNotOptimize(tiles.data());
        cpu_tiles += thread_cpu_s() - b;
      }
    }
    const double c = thread_cpu_s();
    benchmark::DoNotOptimize(pipeline.fit_path());
    cpu_fit += thread_cpu_s() - c;
  }
  if (!refused.empty()) state.SkipWithError(("frame refused: " + refused).c_str());
  const double seconds = static_cast<double>(state.iterations());  // of data
  const double cpu = cpu_integrate + cpu_tiles + cpu_fit;
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * kFramesPerSecond * kColumns * kChannels);
  state.counters["cpu_pct_core"] = 100.0 * cpu / seconds;
  state.counters["goal_ratio"] = 10.0 / (100.0 * cpu / seconds);
  state.counters["frame_ms"] = 1e3 * cpu / (seconds * kFramesPerSecond);
  state.counters["integrate_ms"] = 1e3 * cpu_integrate / seconds;
  state.counters["tiles_ms"] = 1e3 * cpu_tiles / seconds;
  state.counters["fit_ms"] = 1e3 * cpu_fit / seconds;
  const PointCounters& pc = pipeline.counters().points;
  state.counters["fused_pct"] = 100.0 * static_cast<double>(pc.fused) / static_cast<double>(pc.in);
  state.counters["returns_pct"] = 100.0 * static_cast<double>(d.returns) / (kFramesPerSecond * kColumns * kChannels);
}
// The shipped obstacle settings (clear_stride 4), then the dense-lidar one (clear_cell 0.4 m).
BENCHMARK_CAPTURE(Lidar128_Pipeline, fast_stride4, FilterBackend::kFast, 0.0)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK_CAPTURE(Lidar128_Pipeline, fast_cell04, FilterBackend::kFast, 0.4)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK_CAPTURE(Lidar128_Pipeline, pcl_cell04, FilterBackend::kPcl, 0.4)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// The bare bound: x, y, z read in place, one pose per frame, a flat grid, scalar Kalman fusion.
struct BareGrid {
  static constexpr int kSide = 512;  // cells (102.4 m at 0.2 m), centred on the first pose
  std::vector<float> z = std::vector<float>(kSide * kSide, 0.0F);
  std::vector<float> P = std::vector<float>(kSide * kSide, 1.0F);
  float x0 = 0.0F, y0 = 0.0F;  // [m] corner
  float inv_res = 5.0F;
};

std::size_t bare_frame(const sensor_msgs::msg::PointCloud2& m, const Eigen::Isometry3d& X_IS, BareGrid& g) {
  const std::size_t n = static_cast<std::size_t>(m.width()) * m.height();
  const std::size_t step = m.point_step();
  const unsigned char* p = m.data().data();
  Eigen::Matrix3f R = X_IS.linear().cast<float>();
  Eigen::Vector3f t = X_IS.translation().cast<float>();
  constexpr float kVar = 2.5e-4F;  // [m²]
  std::size_t fused = 0;
  for (std::size_t i = 0; i < n; ++i, p += step) {
    float v[3];
    std::memcpy(v, p, sizeof v);
    if (!(v[0] == v[0])) continue;
    const float x = R(0, 0) * v[0] + R(0, 1) * v[1] + R(0, 2) * v[2] + t.x();
    const float y = R(1, 0) * v[0] + R(1, 1) * v[1] + R(1, 2) * v[2] + t.y();
    const float h = R(2, 0) * v[0] + R(2, 1) * v[1] + R(2, 2) * v[2] + t.z();
    const int ix = static_cast<int>((x - g.x0) * g.inv_res);
    const int iy = static_cast<int>((y - g.y0) * g.inv_res);
    if (static_cast<unsigned>(ix) >= BareGrid::kSide || static_cast<unsigned>(iy) >= BareGrid::kSide) continue;
    const std::size_t c = static_cast<std::size_t>(iy) * BareGrid::kSide + static_cast<std::size_t>(ix);
    const float K = g.P[c] / (g.P[c] + kVar);
    g.z[c] += K * (h - g.z[c]);
    g.P[c] = (1.0F - K) * g.P[c];
    ++fused;
  }
  return fused;
}

void Lidar128_MapUpdateVsBare(benchmark::State& state, CloudIntegrator::Loop loop) {
  const Data& d = data();
  ElevationMap map(d.params.grid, d.params.forget);
  CloudIntegrator integ(d.params);
  integ.set_loop(loop);
  CloudBuffer scratch;
  BareGrid grid;
  const Eigen::Vector3d p0 = d.history.at(kT0)->p_IV_I;
  grid.x0 = static_cast<float>(p0.x()) - 0.5F * BareGrid::kSide / grid.inv_res;
  grid.y0 = static_cast<float>(p0.y()) - 0.5F * BareGrid::kSide / grid.inv_res;
  std::vector<Eigen::Isometry3d> X_IS;
  for (int f = 0; f < kFramesPerSecond; ++f) {
    X_IS.push_back(d.history.at(kT0 + kPeriod * (f + 0.5))->X_IV() * d.params.mount.X_VS());
  }
  double cpu_update = 0.0, cpu_bare = 0.0;
  std::uint64_t fused = 0, fused_bare = 0;
  for (auto _ : state) {
    for (int f = 0; f < kFramesPerSecond; ++f) {
      const auto& m = d.frames[static_cast<std::size_t>(f)];
      const double a = thread_cpu_s();
      CloudView view;
      view_msg(m, scratch, view);
      fused += integ.integrate(view, d.history, map).counters.fused;
      const double b = thread_cpu_s();
      fused_bare += bare_frame(m, X_IS[static_cast<std::size_t>(f)], grid);
      cpu_update += b - a;
      cpu_bare += thread_cpu_s() - b;
    }
  }
  benchmark::DoNotOptimize(grid.z.data());
  const double points = static_cast<double>(state.iterations()) * kFramesPerSecond * kColumns * kChannels;
  state.SetItemsProcessed(static_cast<std::int64_t>(points));
  state.counters["update_ns_per_point"] = 1e9 * cpu_update / points;
  state.counters["bare_ns_per_point"] = 1e9 * cpu_bare / points;
  state.counters["bare_ratio"] = cpu_bare / cpu_update;
  state.counters["update_pct_core"] = 100.0 * cpu_update / static_cast<double>(state.iterations());
  state.counters["fused_update"] = static_cast<double>(fused) / points;
  state.counters["fused_bare"] = static_cast<double>(fused_bare) / points;
}
// `fast`: the integrator's default loop; `reference`: its one-point-at-a-time reference loop
// (CloudIntegrator::Loop::kReference, the loop before issue 17's fast path), same output.
BENCHMARK_CAPTURE(Lidar128_MapUpdateVsBare, fast, CloudIntegrator::Loop::kFast)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK_CAPTURE(Lidar128_MapUpdateVsBare, reference, CloudIntegrator::Loop::kReference)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace
