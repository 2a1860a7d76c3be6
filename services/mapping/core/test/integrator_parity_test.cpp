// CloudIntegrator's fast loop (Loop::kFast) against its reference loop (Loop::kReference) on
// random frames with fixed seeds: the same cells bit for bit, the same tile revisions, the same
// counters and the same obstacle list, frame after frame, for spinning-lidar columns (one time
// per column) and per-point times, with the self filter, outliers, obstacles, the gate, the
// range gate, non-finite points and the PCL adapter's prefilter verdicts all exercised, the
// points as SoA vectors and as a PointCloud2 lays them out.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <random>
#include <vector>

#include "dozer/mapping/integrator.hpp"
#include "synthetic.hpp"

namespace dozer::mapping {
namespace {

struct Case {
  bool columns;        // one time per 64-point column (a spinning lidar) or one per point
  double clear_cell;   // obstacle routing: 0 = the stride
  bool prefilter;      // the PCL adapter's verdicts instead of the core's own tests
  unsigned seed;
  bool packed = false;  // the points as a PointCloud2 lays them out (x, y, z, intensity, t: 20 bytes)
};

MappingParams make_params(const Case& c) {
  MappingParams p;
  p.filter.boxes_V.push_back(Box{Eigen::Vector3d(-3, -1.5, -2), Eigen::Vector3d(1.5, 1.5, 3)});
  p.filter.boxes_V.push_back(Box{Eigen::Vector3d(1.5, -0.3, 0.0), Eigen::Vector3d(2.0, 0.3, 0.8)});
  p.filter.boxes_E.push_back(Box{Eigen::Vector3d(-0.5, -2, -0.2), Eigen::Vector3d(0.5, 2, 2.5)});
  p.obstacle.clear_cell = c.clear_cell;
  p.grid.max_tiles = 24;  // small: some frames run out of tiles (no_tile)
  return p;
}

// A vehicle driving and turning, with a covariance that grows along the way.
PoseHistory make_history() {
  PoseHistory h;
  for (int k = 0; k <= 400; ++k) {  // 4 s: within PoseHistory::kCapacity
    const double t = 0.01 * k;
    VehicleSample s = test::still(t, Eigen::Vector3d(0.5 * t, 0.1 * t * t, 0.8 + 0.02 * std::sin(t)),
                                  0.15 * t);
    s.pose_covariance.diagonal() << 1e-4, 1e-4, 2e-4 + 1e-5 * t, 1e-5, 2e-5, 1e-4;
    s.pose_covariance(2, 3) = s.pose_covariance(3, 2) = 1e-6;
    s.pose_covariance(3, 4) = s.pose_covariance(4, 3) = -2e-7;
    s.p_IE_I.z() += 0.3 * std::sin(2.0 * t);  // the blade moves
    h.push(s);
  }
  return h;
}

struct RandomFrame {
  test::Frame f;
  std::vector<Prefilter> pf;
};

// n points in s around the sensor: ground-like returns at 0.3..40 m with noise, sky (NaN),
// dust (pulled towards the sensor), tall points (obstacles; above the gate), points on the
// machine (self boxes), infinities and non-finite times.
RandomFrame make_frame(std::mt19937& rng, const Case& c, std::size_t n) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  RandomFrame r;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::size_t per_column = 64;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t col = i / per_column;
    const auto tp = static_cast<float>(c.columns ? 0.1 * static_cast<double>(col) * per_column / static_cast<double>(n)
                                                 : 0.1 * static_cast<double>(i) / static_cast<double>(n));
    const double az = 2.0 * 3.14159265 * static_cast<double>(col * per_column) / static_cast<double>(n) +
                      (c.columns ? 0.0 : 0.01 * u(rng));
    const double el = -0.05 - 0.6 * static_cast<double>(i % per_column) / per_column;
    double range = 2.1 / std::max(0.05, -std::sin(el - 0.4)) + 0.02 * (u(rng) - 0.5);
    const double kind = u(rng);
    Eigen::Vector3d p_s(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    if (kind < 0.25) {  // sky
      r.f.x.push_back(nan);
      r.f.y.push_back(nan);
      r.f.z.push_back(nan);
      r.f.t.push_back(tp);
      r.pf.push_back(Prefilter::kNotFinite);
      continue;
    }
    if (kind < 0.27) {
      range *= 0.3 + 0.5 * u(rng);  // dust
    } else if (kind < 0.30) {
      p_s.z() += 1.5;  // stands up (an obstacle, or gated)
    } else if (kind < 0.33) {
      range = 0.2 + 2.5 * u(rng);  // near: the machine or below range_min
    } else if (kind < 0.34) {
      range = 60.0 * u(rng);
    }
    p_s *= range;
    float t = tp;
    if (kind > 0.998) t = nan;
    if (kind > 0.995 && kind <= 0.998) p_s.x() = std::numeric_limits<double>::infinity();
    r.f.push(p_s, t);
    const double pk = u(rng);
    r.pf.push_back(pk < 0.8 ? Prefilter::kKeep : (pk < 0.9 ? Prefilter::kRange : Prefilter::kSelf));
    if (!std::isfinite(p_s.x()) || !std::isfinite(t)) r.pf.back() = Prefilter::kNotFinite;
  }
  return r;
}

void expect_same_counters(const PointCounters& a, const PointCounters& b, int frame) {
  EXPECT_EQ(a.in, b.in) << frame;
  EXPECT_EQ(a.fused, b.fused) << frame;
  EXPECT_EQ(a.not_finite, b.not_finite) << frame;
  EXPECT_EQ(a.range, b.range) << frame;
  EXPECT_EQ(a.self, b.self) << frame;
  EXPECT_EQ(a.outlier, b.outlier) << frame;
  EXPECT_EQ(a.gated, b.gated) << frame;
  EXPECT_EQ(a.variance, b.variance) << frame;
  EXPECT_EQ(a.obstacle, b.obstacle) << frame;
  EXPECT_EQ(a.no_pose, b.no_pose) << frame;
  EXPECT_EQ(a.no_tile, b.no_tile) << frame;
}

// Frame `frame` through both loops: the same FrameResult, obstacle list and map, bit for bit
// (cells, revision, dirty flag, newest time of every tile). Returns the tiles compared.
std::size_t expect_same_frame(const FrameResult& a, const FrameResult& b, const std::vector<ObstaclePoint>& obst_a,
                              const std::vector<ObstaclePoint>& obst_b, const ElevationMap& map_a,
                              const ElevationMap& map_b, int frame) {
  expect_same_counters(a.counters, b.counters, frame);
  EXPECT_EQ(std::memcmp(&a.t_first, &b.t_first, sizeof(double)), 0) << frame;
  EXPECT_EQ(std::memcmp(&a.t_last, &b.t_last, sizeof(double)), 0) << frame;
  EXPECT_EQ(a.pose_ok, b.pose_ok) << frame;
  EXPECT_EQ(obst_a.size(), obst_b.size()) << frame;
  for (std::size_t i = 0; i < std::min(obst_a.size(), obst_b.size()); ++i) {
    EXPECT_EQ(std::memcmp(obst_a[i].p_I.data(), obst_b[i].p_I.data(), 3 * sizeof(float)), 0) << frame << " " << i;
    EXPECT_EQ(obst_a[i].above_ground, obst_b[i].above_ground) << frame << " " << i;
  }
  EXPECT_EQ(map_a.resident_tiles(), map_b.resident_tiles()) << frame;
  std::size_t tiles = 0;
  map_a.for_each_tile([&](const Tile& t) {
    const Tile* u = map_b.find_tile(t.key);
    if (u == nullptr) {
      ADD_FAILURE() << "frame " << frame << ": tile " << t.key.tx << ", " << t.key.ty << " only in one map";
      return;
    }
    EXPECT_EQ(std::memcmp(t.cells.data(), u->cells.data(), sizeof(t.cells)), 0)
        << "frame " << frame << " tile " << t.key.tx << ", " << t.key.ty;
    EXPECT_EQ(t.revision, u->revision) << frame;
    EXPECT_EQ(t.dirty, u->dirty) << frame;
    EXPECT_EQ(std::memcmp(&t.newest_t, &u->newest_t, sizeof(float)), 0) << frame;
    ++tiles;
  });
  return tiles;
}

class IntegratorParity : public ::testing::TestWithParam<Case> {};

TEST_P(IntegratorParity, FastLoopEqualsReferenceBitForBit) {
  const Case c = GetParam();
  const MappingParams p = make_params(c);
  const PoseHistory hist = make_history();
  ElevationMap map_ref(p.grid, p.forget), map_fast(p.grid, p.forget);
  CloudIntegrator ref(p), fast(p);
  ref.set_loop(CloudIntegrator::Loop::kReference);
  ASSERT_EQ(fast.loop(), CloudIntegrator::Loop::kFast);
  std::vector<ObstaclePoint> obst_ref, obst_fast;
  std::mt19937 rng(c.seed);
  std::uint64_t fused = 0, obstacles = 0, self = 0, outliers = 0, gated = 0;
  for (int k = 0; k < 12; ++k) {
    // Sizes that are and are not multiples of the block, one smaller than a block.
    const std::size_t n = k == 3 ? 77 : 4096 + 61 * static_cast<std::size_t>(k);
    RandomFrame fr = make_frame(rng, c, n);
    const double stamp = 0.5 + 0.1 * k;
    CloudView view = fr.f.view(stamp);
    std::vector<unsigned char> bytes;
    if (c.packed) {
      constexpr std::size_t kStep = 20;
      bytes.resize(kStep * n);
      for (std::size_t i = 0; i < n; ++i) {
        const float v[5] = {fr.f.x[i], fr.f.y[i], fr.f.z[i], 0.5F, fr.f.t[i]};
        std::memcpy(bytes.data() + kStep * i, v, sizeof v);
      }
      view.x = FieldView(bytes.data(), n, kStep);
      view.y = FieldView(bytes.data() + 4, n, kStep);
      view.z = FieldView(bytes.data() + 8, n, kStep);
      view.t = FieldView(bytes.data() + 16, n, kStep);
    }
    if (c.prefilter) view.prefilter = fr.pf;
    const FrameResult a = ref.integrate(view, hist, map_ref, &obst_ref);
    const FrameResult b = fast.integrate(view, hist, map_fast, &obst_fast);
    EXPECT_GT(expect_same_frame(a, b, obst_ref, obst_fast, map_ref, map_fast, k), 0U);
    fused += a.counters.fused;
    obstacles += a.counters.obstacle;
    self += a.counters.self;
    outliers += a.counters.outlier;
    gated += a.counters.gated;
    if (k % 4 == 3) {  // as the pipeline does between frames
      EXPECT_EQ(map_ref.take_dirty(), map_fast.take_dirty());
    }
  }
  EXPECT_EQ(map_ref.counters().tile_pool_full, map_fast.counters().tile_pool_full);
  // The frames reach every branch the loops have.
  EXPECT_GT(fused, 10000U);
  EXPECT_GT(obstacles, 10U);
  EXPECT_GT(self, 10U);
  EXPECT_GT(outliers, 10U);
  EXPECT_GT(gated, 0U);
  if (!c.prefilter) {
    EXPECT_GT(fast.totals().range, 10U);
  }
}

INSTANTIATE_TEST_SUITE_P(Frames, IntegratorParity,
                         ::testing::Values(Case{true, 0.0, false, 1}, Case{true, 0.4, false, 2},
                                           Case{false, 0.0, false, 3}, Case{false, 0.4, false, 4},
                                           Case{true, 0.0, true, 5}, Case{false, 0.4, true, 6},
                                           Case{true, 0.2, false, 7}, Case{true, 0.0, false, 8, true},
                                           Case{false, 0.4, false, 9, true}, Case{true, 0.0, true, 10, true}));

// The fast loop's window pass takes each block's ranges with a look-ahead and carries its tail
// into the next block, so a point's outlier test may read neighbours across a block boundary:
// dust, machine (self filter) returns and points without a return placed on both sides of block
// boundaries and of the frame's ends, in frames whose sizes end just before, on and after a
// block and a quad; times per point and per column, with infinite, NaN and negative-zero times
// (the span's 4-wide scan and its per-point fall-back).
TEST(IntegratorParity, BlockBoundariesInsideOutlierWindows) {
  const Case c{true, 0.4, false, 11};
  const MappingParams p = make_params(c);
  const PoseHistory hist = make_history();
  ElevationMap map_ref(p.grid, p.forget), map_fast(p.grid, p.forget);
  CloudIntegrator ref(p), fast(p);
  ref.set_loop(CloudIntegrator::Loop::kReference);
  std::vector<ObstaclePoint> obst_ref, obst_fast;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  constexpr std::size_t B = CloudIntegrator::kBlock;
  const std::size_t sizes[] = {1, 2, 3, 5, B - 1, B, B + 1, B + 2, B + 3, B + 4, B + 5, 2 * B, 2 * B + 1,
                               2 * B + 4, 1000, 4099, 3 * B, 3 * B + 2};
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  PointCounters total;
  int k = 0;
  for (const std::size_t n : sizes) {
    for (int variant = 0; variant < 4; ++variant, ++k) {
      test::Frame f;
      const bool per_point = variant % 2 == 1;
      for (std::size_t i = 0; i < n; ++i) {
        const std::size_t col = i / 64;  // columns of 64: block boundaries fall inside columns
        const auto tp = static_cast<float>(per_point ? 0.1 * static_cast<double>(i) / static_cast<double>(n)
                                                     : 0.002 * static_cast<double>(col));
        const double az = 0.05 * static_cast<double>(col);
        const double el = -0.1 - 0.5 * static_cast<double>(i % 64) / 64.0;
        const double range = 2.1 / std::max(0.05, -std::sin(el - 0.4)) + 0.01 * (u(rng) - 0.5);
        f.push(range * Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)),
               tp);
      }
      // Around every block boundary and both ends of the frame: one of five patterns.
      auto set_range = [&](std::size_t i, double scale) {
        f.x[i] = static_cast<float>(static_cast<double>(f.x[i]) * scale);
        f.y[i] = static_cast<float>(static_cast<double>(f.y[i]) * scale);
        f.z[i] = static_cast<float>(static_cast<double>(f.z[i]) * scale);
      };
      auto no_return = [&](std::size_t i) { f.x[i] = f.y[i] = f.z[i] = nan; };
      auto machine = [&](std::size_t i) {  // 1.2 m along its beam: inside the body box
        const Eigen::Vector3d p_s(static_cast<double>(f.x[i]), static_cast<double>(f.y[i]), static_cast<double>(f.z[i]));
        const double r = p_s.norm();
        set_range(i, 1.2 / r);
      };
      std::vector<std::size_t> spots{0, n - 1};
      for (std::size_t b = B; b < n; b += B) spots.push_back(b);
      int pattern = variant;
      for (const std::size_t b : spots) {
        const auto at = [&](std::ptrdiff_t d) -> std::optional<std::size_t> {
          const auto j = static_cast<std::ptrdiff_t>(b) + d;
          if (j < 0 || j >= static_cast<std::ptrdiff_t>(n)) return std::nullopt;
          return static_cast<std::size_t>(j);
        };
        switch (pattern++ % 5) {
          case 0:  // dust at the boundary's first point
            if (auto j = at(0)) set_range(*j, 0.5);
            break;
          case 1:  // dust at the previous block's last point, its other neighbour the machine
            if (auto j = at(-1)) set_range(*j, 0.5);
            if (auto j = at(-2)) machine(*j);
            break;
          case 2:  // dust with no return before it, across the boundary
            if (auto j = at(-1)) no_return(*j);
            if (auto j = at(0)) set_range(*j, 0.6);
            break;
          case 3:  // the machine at the boundary, dust on both sides of it
            if (auto j = at(0)) machine(*j);
            if (auto j = at(-1)) set_range(*j, 0.5);
            if (auto j = at(1)) set_range(*j, 0.55);
            break;
          default:  // two dust returns side by side across the boundary (they vouch for each other)
            if (auto j = at(-1)) set_range(*j, 0.5);
            if (auto j = at(0)) set_range(*j, 0.5);
            break;
        }
      }
      // Times the span scan must handle: ±inf, NaN, −0 (the first column's time is 0 otherwise).
      if (n > 8) {
        if (k % 7 == 2) f.t[n / 2] = inf;
        if (k % 7 == 4) f.t[n / 3] = -inf;
        if (k % 7 == 5) f.t[spots.back() - 1] = nan;
        if (k % 5 == 3) {
          for (std::size_t i = 0; i < std::min<std::size_t>(n, 64); ++i) {
            if (f.t[i] == 0.0F) f.t[i] = -0.0F;
          }
        }
      }
      const CloudView view = f.view(0.5 + 0.05 * k);
      const FrameResult a = ref.integrate(view, hist, map_ref, &obst_ref);
      const FrameResult r = fast.integrate(view, hist, map_fast, &obst_fast);
      expect_same_frame(a, r, obst_ref, obst_fast, map_ref, map_fast, k);
      total += a.counters;
    }
  }
  // The patterns reached the tests they are for.
  EXPECT_GT(total.outlier, 50U);
  EXPECT_GT(total.self, 20U);
  EXPECT_GT(total.fused, 5000U);
  EXPECT_GT(total.not_finite, 20U);
}

}  // namespace
}  // namespace dozer::mapping
