#include "dozer/mapping/integrator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "synthetic.hpp"

namespace dozer::mapping {
namespace {

using test::Frame;

MappingParams params() {
  MappingParams p;
  p.noise.variance_max = 0.01;
  return p;
}

PoseHistory history_still(const Eigen::Vector3d& p_IV, double t0 = 0.0, double t1 = 2.0) {
  PoseHistory h;
  for (double t = t0; t <= t1 + 1e-9; t += 0.01) h.push(test::still(t, p_IV));
  return h;
}

std::uint64_t sum(const PointCounters& c) {
  return c.fused + c.not_finite + c.range + c.self + c.outlier + c.variance + c.obstacle +
         c.no_pose + c.no_tile;
}

TEST(Integrator, FlatGroundLandsAtZeroAndEveryPointIsCounted) {
  const MappingParams p = params();
  ElevationMap map(p.grid, p.forget);
  CloudIntegrator integ(p);
  const auto hist = history_still(Eigen::Vector3d(0, 0, 0.8));
  const Frame f = test::scan([](double, double) { return 0.0; },
                             [&](double t) { return *hist.at(t); }, integ.X_VS(), 1.0);
  const FrameResult r = integ.integrate(f.view(1.0), hist, map);
  ASSERT_TRUE(r.pose_ok);
  EXPECT_EQ(r.counters.in, f.x.size());
  EXPECT_EQ(sum(r.counters), r.counters.in);
  EXPECT_GT(r.counters.fused, 1500U);
  int checked = 0;
  map.for_each_tile([&](const Tile& t) {
    for (const Cell& c : t.cells) {
      if (!c.observed()) continue;
      EXPECT_NEAR(c.z, 0.0F, 1e-4F);
      ++checked;
    }
  });
  EXPECT_GT(checked, 500);
}

// obstacle.clear_cell: of the ground points within max_range, one per clear_cell column of I
// per frame clears its ray (the first in scan order), instead of every clear_stride-th.
TEST(Integrator, ClearCellKeepsOneClearingPointPerColumnPerFrame) {
  MappingParams p = params();
  p.obstacle.max_range = 10.0;
  const auto hist = history_still(Eigen::Vector3d(0, 0, 0.8));
  // The dense fan of a 128-beam lidar's size class: 128 lines × 400 points.
  const Frame f = test::scan([](double, double) { return 0.0; }, [&](double t) { return *hist.at(t); },
                             CloudIntegrator(p).X_VS(), 1.0, 128, 400);
  auto run = [&](double clear_cell, int frames) {
    MappingParams q = p;
    q.obstacle.clear_cell = clear_cell;
    ElevationMap map(q.grid, q.forget);
    CloudIntegrator integ(q);
    std::vector<ObstaclePoint> out;
    for (int k = 0; k < frames; ++k) integ.integrate(f.view(1.0), hist, map, &out);
    return out;  // of the last frame
  };
  const std::vector<ObstaclePoint> strided = run(0.0, 1);
  const std::vector<ObstaclePoint> cells = run(0.4, 1);
  ASSERT_GT(strided.size(), 1000U);
  std::set<std::pair<int, int>> columns;
  for (const ObstaclePoint& o : cells) {
    ASSERT_FALSE(o.above_ground);  // flat ground: nothing stands above it
    ASSERT_LE(o.p_I.head<2>().norm(), 11.0F);  // within max_range of the sensor (x = 0.8 m in V)
    const auto key = std::make_pair(static_cast<int>(std::floor(o.p_I.x() / 0.4F)),
                                    static_cast<int>(std::floor(o.p_I.y() / 0.4F)));
    EXPECT_TRUE(columns.insert(key).second) << "two clearing points in column " << key.first << ", " << key.second;
  }
  // Every column the strided points reach within the range gets its ray.
  std::set<std::pair<int, int>> reached;
  for (const ObstaclePoint& o : strided) {
    reached.insert({static_cast<int>(std::floor(o.p_I.x() / 0.4F)), static_cast<int>(std::floor(o.p_I.y() / 0.4F))});
  }
  for (const auto& c : reached) EXPECT_TRUE(columns.count(c) == 1) << c.first << ", " << c.second;
  EXPECT_LT(cells.size(), strided.size());
  // The next frame starts afresh: the same columns again, not none.
  EXPECT_EQ(run(0.4, 3).size(), cells.size());
}

TEST(Integrator, NanRangeAndOutliersAreRejectedAndCounted) {
  const MappingParams p = params();
  ElevationMap map(p.grid, p.forget);
  CloudIntegrator integ(p);
  const auto hist = history_still(Eigen::Vector3d(0, 0, 0.8));
  Frame f = test::scan([](double, double) { return 0.0; }, [&](double t) { return *hist.at(t); },
                       integ.X_VS(), 1.0);
  // Baseline: the clean frame (a few grazing-angle range peaks near ±90° azimuth already
  // look isolated to the test).
  std::uint64_t baseline = 0;
  {
    ElevationMap m2(p.grid, p.forget);
    CloudIntegrator i2(p);
    baseline = i2.integrate(f.view(1.0), hist, m2).counters.outlier;
  }
  // Find three consecutive returns in the middle of a scan line.
  std::size_t i = 20 * 70 + 35;
  ASSERT_TRUE(std::isfinite(f.x[i - 1]) && std::isfinite(f.x[i]) && std::isfinite(f.x[i + 1]));
  // Dust: point i pulled 60 % of the way towards the sensor.
  f.x[i] *= 0.4F;
  f.y[i] *= 0.4F;
  f.z[i] *= 0.4F;
  // Infinity and a point beyond range_max.
  f.x[i + 5] = std::numeric_limits<float>::infinity();
  f.x[i + 10] = 100.0F;
  const FrameResult r = integ.integrate(f.view(1.0), hist, map);
  EXPECT_EQ(r.counters.outlier, baseline + 1);
  EXPECT_GE(r.counters.not_finite, 1U);
  EXPECT_GE(r.counters.range, 1U);
  EXPECT_EQ(sum(r.counters), r.counters.in);
  map.for_each_tile([&](const Tile& t) {
    for (const Cell& c : t.cells) {
      if (c.observed()) {
        EXPECT_NEAR(c.z, 0.0F, 1e-4F);  // the dust point never landed
      }
    }
  });
}

TEST(Integrator, SelfFilterBoxesInVAndInEKeepMachinePointsOut) {
  MappingParams p = params();
  // Body box in V, and a blade box in e that follows the blade.
  p.filter.boxes_V.push_back(Box{Eigen::Vector3d(-3, -1.5, -2), Eigen::Vector3d(1.5, 1.5, 3)});
  p.filter.boxes_E.push_back(Box{Eigen::Vector3d(-0.5, -2, -0.2), Eigen::Vector3d(0.5, 2, 2.5)});
  ElevationMap map(p.grid, p.forget);
  CloudIntegrator integ(p);
  auto hist = history_still(Eigen::Vector3d(0, 0, 0.8));
  // Points in s: one inside the body box, one on the blade (e at V + (3, 0, −1.2)), one on
  // the ground 8 m ahead; padded so the outlier test has neighbours that agree.
  const Eigen::Isometry3d X_SV = integ.X_VS().inverse();
  Frame f;
  auto add_V = [&](const Eigen::Vector3d& p_V) { f.push(X_SV * p_V, 0.0F); };
  add_V(Eigen::Vector3d(0.5, 0.0, 0.6));    // cab
  add_V(Eigen::Vector3d(3.0, 0.5, 0.0));    // blade plate, 1.2 m above e
  add_V(Eigen::Vector3d(8.0, 0.0, -0.8));   // ground
  add_V(Eigen::Vector3d(8.2, 0.0, -0.8));   // ground: a neighbour that agrees
  const FrameResult r = integ.integrate(f.view(1.0), hist, map);
  EXPECT_EQ(r.counters.self, 2U);
  EXPECT_EQ(r.counters.fused, 2U);
  // Lift the blade 1 m: the same blade point (now 0.2 m above e) is still inside the e box.
  PoseHistory lifted;
  for (double t = 0.0; t <= 2.0; t += 0.01) {
    VehicleSample s = test::still(t, Eigen::Vector3d(0, 0, 0.8));
    s.p_IE_I.z() += 1.0;
    lifted.push(s);
  }
  Frame g;
  g.push(X_SV * Eigen::Vector3d(3.0, 0.0, 0.0), 0.0F);
  g.push(X_SV * Eigen::Vector3d(3.0, -0.3, 0.0), 0.0F);
  g.push(X_SV * Eigen::Vector3d(3.0, -0.6, 0.0), 0.0F);
  EXPECT_EQ(integ.integrate(g.view(1.0), lifted, map).counters.self, 3U);
}

// A dust return beside the blade's end whose scan neighbours are all blade returns (the
// self filter takes them): they do not vouch for it in the outlier test, so it has no neighbour
// and is isolated by definition (the leak SimMapping.BladeMastAndArmPointsNeverEnterTheMapAnd-
// DustIsRejected found: one such return 1.13 m up was the only return of its cell). Both loops,
// the core's own self filter and the PCL adapter's verdicts, the dust in each of the four lanes.
TEST(Integrator, SelfFilteredNeighboursDoNotVouchForADustReturn) {
  MappingParams p = params();
  p.filter.boxes_E.push_back(Box{Eigen::Vector3d(-0.5, -2, -0.2), Eigen::Vector3d(0.5, 2, 2.5)});
  const auto hist = history_still(Eigen::Vector3d(0, 0, 0.8));  // e at V + (3, 0, −1.2)
  const Eigen::Isometry3d X_SV = CloudIntegrator(p).X_VS().inverse();
  for (const auto loop : {CloudIntegrator::Loop::kFast, CloudIntegrator::Loop::kReference}) {
    for (const bool prefilter : {false, true}) {
      for (int shift = 0; shift < 4; ++shift) {
        SCOPED_TRACE(testing::Message() << (loop == CloudIntegrator::Loop::kFast ? "fast" : "reference")
                                        << (prefilter ? " prefilter" : " own filter") << " shift " << shift);
        // One scan line, all at one time: 8 ground points 7.5–8.9 m from s (agreeing with
        // each other), 8 + shift blade points at 3.2–2.9 m (inside the e box, 1.2 m above e),
        // the dust just past the blade's end (y 2.1 m, outside the box, 0.8 m above the
        // ground) at 3.31 m, 8 more blade points from 3.18 m, 8 more ground points. The dust is
        // within the jump (0.3 m) of its blade neighbours; its cell holds no other return.
        Frame f;
        std::vector<Prefilter> pf;
        auto add = [&](const Eigen::Vector3d& p_V, Prefilter v) {
          f.push(X_SV * p_V, 0.0F);
          pf.push_back(v);
        };
        for (int k = 0; k < 8; ++k) add(Eigen::Vector3d(8.0 + 0.2 * k, 0.0, -0.8), Prefilter::kKeep);
        for (int k = 0; k < 8 + shift; ++k) add(Eigen::Vector3d(3.0, 1.9 - 0.05 * k, 0.0), Prefilter::kSelf);
        const std::size_t dust = f.x.size();
        add(Eigen::Vector3d(3.0, 2.1, 0.0), Prefilter::kKeep);
        for (int k = 0; k < 8; ++k) add(Eigen::Vector3d(3.0, 1.9 - 0.05 * k, 0.0), Prefilter::kSelf);
        for (int k = 0; k < 8; ++k) add(Eigen::Vector3d(9.6 + 0.2 * k, 0.0, -0.8), Prefilter::kKeep);
        ASSERT_EQ(dust % 4, static_cast<std::size_t>(shift));
        ElevationMap map(p.grid, p.forget);
        CloudIntegrator integ(p);
        integ.set_loop(loop);
        CloudView view = f.view(1.0);
        if (prefilter) view.prefilter = pf;
        const FrameResult r = integ.integrate(view, hist, map);
        EXPECT_EQ(r.counters.self, 16U + static_cast<unsigned>(shift));
        EXPECT_EQ(r.counters.outlier, 1U) << "the dust return";
        EXPECT_EQ(r.counters.fused, 16U) << "the ground points";
        EXPECT_EQ(sum(r.counters), r.counters.in);
        const Cell* c = map.find_cell(index_of(Eigen::Vector2d(3.0, 2.1), p.grid.resolution));
        EXPECT_TRUE(c == nullptr || !c->observed()) << "dust fused at z = " << (c != nullptr ? c->z : 0.0F);
      }
    }
  }
}

TEST(Integrator, PoseIsTakenAtEachPointsOwnTime) {
  // The vehicle rises at 1 m/s (an exaggerated motion): with the stamp's pose the flat ground
  // would smear over 5 cm within the 50 ms frame; with per-point poses it stays at z = 0.
  const MappingParams p = params();
  ElevationMap map(p.grid, p.forget);
  CloudIntegrator integ(p);
  PoseHistory hist;
  for (double t = 0.0; t <= 2.0; t += 0.01) hist.push(test::still(t, Eigen::Vector3d(0.5 * t, 0, 0.8 + t)));
  const Frame f = test::scan([](double, double) { return 0.0; }, [&](double t) { return *hist.at(t); },
                             integ.X_VS(), 1.0);
  const FrameResult r = integ.integrate(f.view(1.0), hist, map);
  EXPECT_GT(r.counters.fused, 1500U);
  double worst = 0.0;
  map.for_each_tile([&](const Tile& t) {
    for (const Cell& c : t.cells) {
      if (c.observed()) worst = std::max(worst, std::fabs(static_cast<double>(c.z)));
    }
  });
  EXPECT_LT(worst, 1e-3);
}

// Registration (RegistrationParams, docs/mapping.md "Registration"): the localization's pitch is
// 4 mrad nose-down wrong (within 2σ of its reported 2.3 mrad; multipass seed 1's back-up had
// +3 to +4 mrad for 20 s) while the machine backs up looking at ground the map knows from 18 s
// before. Without the correction the frames put the ground 3–13 m ahead 2.6 cm low on average
// (the forgetting has grown the old estimate's variance, so the new frames win) and the ground
// only they see 10 cm low; with it each frame is first fitted to the cells last updated at least
// min_age before it (the ground entering the view), which halves the first and takes three
// quarters of the second out. Not all of it: the frames' own cells, newer than min_age, are not
// references, so later frames have only the ground newly in view to fit to.
struct TiltCase {
  double mean_far = 0.0;   // [m] mean error of the cells 6–13 m ahead of V (x 12–19 m) after the tilted frames
  double worst_far = 0.0;  // [m] largest |error| there
  double mean_new = 0.0;   // [m] mean error of the cells only the tilted frames saw (x 32–40 m)
  int registered = 0;
  int cells_far = 0;
  int cells_new = 0;
};

TiltCase run_tilt(bool registration) {
  MappingParams p = params();
  p.registration.enabled = registration;
  p.mount.rpy_VS = Eigen::Vector3d(0.0, 0.06, 0.0);  // 3.4° down: the fan's top lines reach 30 m
  ElevationMap map(p.grid, p.forget);
  CloudIntegrator integ(p);
  const auto ground = [](double x, double y) { return 0.03 * std::sin(0.4 * x) + 0.02 * std::cos(0.3 * y); };
  Matrix6d cov = Matrix6d::Zero();
  cov.diagonal() << 1e-4, 1e-4, 1e-4, 2.3e-3 * 2.3e-3, 2.3e-3 * 2.3e-3, 3e-3 * 3e-3;
  auto state = [&](double t, double x, double pitch_error) {
    VehicleSample s = test::still(t, Eigen::Vector3d(x, 0.0, 0.8 + ground(x, 0.0)));
    s.q_IV = s.q_IV * Eigen::Quaterniond(Eigen::AngleAxisd(pitch_error, Eigen::Vector3d::UnitY()));
    s.pose_covariance = cov;
    return s;
  };
  // Phase 1: the ground seen with the true pose while driving from x = −4 to 10 (7 m/s: the scan
  // lines sweep it in 40 frames), up to 20 m (the ground beyond x ≈ 31 m stays new).
  const auto x1 = [](double t) { return -4.0 + 7.0 * (t - 1.0); };
  PoseHistory h1;
  for (double t = 0.9; t <= 3.2 + 1e-9; t += 0.01) h1.push(state(t, x1(t), 0.0));
  for (int k = 0; k < 40; ++k) {
    const double t0 = 1.0 + 0.05 * k;
    const Frame f = test::scan(ground, [&](double t) { return state(t, x1(t), 0.0); }, integ.X_VS(), t0, 37, 70, 0.0,
                               nullptr, 20.0);
    integ.integrate(f.view(t0), h1, map);
  }
  // Phase 2, 18 s later, backing up from x = 9 to 6: the lidar sees the true ground, the states
  // say 4 mrad nose down.
  const auto x2 = [](double t) { return 9.0 - 3.0 * (t - 21.0); };
  PoseHistory h2;
  for (double t = 20.9; t <= 22.2 + 1e-9; t += 0.01) h2.push(state(t, x2(t), 0.004));
  TiltCase out;
  for (int k = 0; k < 20; ++k) {
    const double t0 = 21.0 + 0.05 * k;
    const Frame f = test::scan(ground, [&](double t) { return state(t, x2(t), 0.0); }, integ.X_VS(), t0);
    const FrameResult r = integ.integrate(f.view(t0), h2, map);
    out.registered += r.registered ? 1 : 0;
  }
  map.for_each_tile([&](const Tile& t) {
    for (int j = 0; j < kTileCells * kTileCells; ++j) {
      const Cell& c = t.cells[static_cast<std::size_t>(j)];
      if (!c.observed()) continue;
      const CellIndex c0 = first_cell(t.key);
      const Position pc = center_of({c0.ix + j % kTileCells, c0.iy + j / kTileCells}, p.grid.resolution);
      if (std::abs(pc.y()) > 4.0) continue;
      const double e = static_cast<double>(c.z) - ground(pc.x(), pc.y());
      if (pc.x() > 12.0 && pc.x() < 19.0) {
        out.mean_far += e;
        out.worst_far = std::max(out.worst_far, std::abs(e));
        ++out.cells_far;
      } else if (pc.x() > 32.0 && pc.x() < 40.0) {
        out.mean_new += e;
        ++out.cells_new;
      }
    }
  });
  if (out.cells_far > 0) out.mean_far /= out.cells_far;
  if (out.cells_new > 0) out.mean_new /= out.cells_new;
  return out;
}

TEST(Integrator, TiltedPoseLeavesTheFarGroundLowWithoutRegistration) {
  const TiltCase r = run_tilt(false);
  ASSERT_GT(r.cells_far, 200);
  ASSERT_GT(r.cells_new, 10);
  EXPECT_EQ(r.registered, 0);
  EXPECT_LT(r.mean_far, -0.020);  // the bias the registration is for (−2.6 cm on this build)
  EXPECT_LT(r.mean_new, -0.07);   // (−9.7 cm)
}

TEST(Integrator, RegistrationTakesOutAPitchErrorWithinThePoseCovariance) {
  const TiltCase r = run_tilt(true);
  ASSERT_GT(r.cells_far, 200);
  ASSERT_GT(r.cells_new, 10);
  EXPECT_GE(r.registered, 12);             // of 20 (16 on this build)
  EXPECT_LT(std::abs(r.mean_far), 0.016);  // without: −2.6 cm (−1.2 cm on this build)
  EXPECT_LT(std::abs(r.mean_new), 0.040);  // without: −9.7 cm (−2.7 cm)
}

// A scan of flat ground from the poses of `hist`, its point times changed by `retime` when given,
// integrated into a fresh map with the default params (registration on).
FrameResult integrate_flat(const PoseHistory& hist, void (*retime)(Frame&) = nullptr) {
  const MappingParams p = params();
  EXPECT_TRUE(p.registration.enabled);
  ElevationMap map(p.grid, p.forget);
  CloudIntegrator integ(p);
  Frame f = test::scan([](double, double) { return 0.0; },
                       [&](double t) { return *hist.at(t); }, integ.X_VS(), 1.0);
  if (retime != nullptr) retime(f);
  return integ.integrate(f.view(1.0), hist, map);
}

// Found by fuzz_mapping_intake (UBSan: 1.4e174 outside the range of int in index_of, from
// mark_worked): a state whose edge is finite but absurdly far from V. The frame is fused as any
// other, and nothing overflows (the sanitizer stage runs this test under UBSan).
TEST(Integrator, AStateWithItsEdgeFarFromTheVehicleIsFusedWithoutMarkingWorkedCells) {
  PoseHistory hist;
  for (double t = 0.0; t <= 2.0 + 1e-9; t += 0.01) {
    VehicleSample s = test::still(t, Eigen::Vector3d(0, 0, 0.8));
    s.p_IE_I = Eigen::Vector3d(1.36549e174, -3.0e200, 0.0);
    hist.push(s);
  }
  const FrameResult r = integrate_flat(hist);
  ASSERT_TRUE(r.pose_ok);
  EXPECT_EQ(sum(r.counters), r.counters.in);
  EXPECT_GT(r.counters.fused, 1500U);
}

// Found by fuzz_mapping_intake (UBSan: NaN converted to int in FramePoses::blend): a frame whose
// point times span a denormal (kKnots / span overflows to ∞, and a point at t_lo blended at
// 0 · ∞). The frame is taken as one without a span.
TEST(Integrator, AFrameWhoseTimesSpanADenormalIsFusedAtOnePose) {
  const FrameResult r = integrate_flat(history_still(Eigen::Vector3d(0, 0, 0.8)), [](Frame& f) {
    const float tiny = std::numeric_limits<float>::denorm_min();
    for (std::size_t i = 0; i < f.t.size(); ++i) f.t[i] = i % 2 == 0 ? 0.0F : tiny;
  });
  ASSERT_TRUE(r.pose_ok);
  EXPECT_EQ(sum(r.counters), r.counters.in);
  EXPECT_GT(r.counters.fused, 100U);
}

// The frame's time span comes from its ends (frame_span): its first and last point's times,
// checked against a sample of at most 2048 times. The vehicle rises at 1 m/s as in
// PoseIsTakenAtEachPointsOwnTime; z of every observed cell, worst |z|, and the fused count.
struct RisingScan {
  MappingParams p = params();
  PoseHistory hist;
  RisingScan() {
    for (double t = 0.0; t <= 2.0; t += 0.01) hist.push(test::still(t, Eigen::Vector3d(0.5 * t, 0, 0.8 + t)));
  }
  Frame scan(int lines = 37) const {
    CloudIntegrator integ(p);
    return test::scan([](double, double) { return 0.0; }, [&](double t) { return *hist.at(t); }, integ.X_VS(), 1.0,
                      lines);
  }
  std::pair<FrameResult, double> integrate(const Frame& f, CloudIntegrator::Loop loop = CloudIntegrator::Loop::kFast) const {
    ElevationMap map(p.grid, p.forget);
    CloudIntegrator integ(p);
    integ.set_loop(loop);
    const FrameResult r = integ.integrate(f.view(1.0), hist, map);
    double worst = 0.0;
    map.for_each_tile([&](const Tile& t) {
      for (const Cell& c : t.cells) {
        if (c.observed()) worst = std::max(worst, std::fabs(static_cast<double>(c.z)));
      }
    });
    return {r, worst};
  }
};

TEST(Integrator, PointsBeyondTheFramesEndsArePosedByExtrapolatingTheEndIntervals) {
  // The ends moved inside the frame (0.0125 and 0.0375 s of its 0.05 s; the two points made
  // returns-less): every other point lies within one span of them, so it is kept and posed on
  // the first or last knot interval extended, exactly for this constant-velocity motion.
  const RisingScan rs;
  Frame f = rs.scan();
  const auto [r0, worst0] = rs.integrate(f);
  const std::uint64_t ends_were_returns = (std::isnan(f.x.front()) ? 0U : 1U) + (std::isnan(f.x.back()) ? 0U : 1U);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  f.x.front() = f.y.front() = f.z.front() = nan;
  f.x.back() = f.y.back() = f.z.back() = nan;
  f.t.front() = 0.0125F;
  f.t.back() = 0.0375F;
  const FrameSpan fs = frame_span(f.view(1.0));
  EXPECT_EQ(fs.t_lo, 0.0125F);
  EXPECT_EQ(fs.t_hi, 0.0375F);
  for (const auto loop : {CloudIntegrator::Loop::kFast, CloudIntegrator::Loop::kReference}) {
    const auto [r, worst] = rs.integrate(f, loop);
    ASSERT_TRUE(r.pose_ok);
    EXPECT_EQ(r.counters.not_finite, r0.counters.not_finite + ends_were_returns) << "only the returns-less points";
    EXPECT_GT(r.counters.fused, 1500U);
    EXPECT_LT(worst, 1e-3) << "the extrapolated poses hold the ground at z = 0";
  }
}

TEST(Integrator, FramesStoredOutOfTimeOrderTakeTheSpanOfEveryTime) {
  // Sorted by azimuth from the middle of the sweep: the frame starts at 0.025 s, runs to its
  // end, then wraps to 0 and ends just before 0.025 s. The ends give a span of 14 µs; the sample
  // finds times outside it, so every time's span is taken and nothing is lost.
  const RisingScan rs;
  const Frame f = rs.scan();
  Frame w;
  const std::size_t n = f.t.size();
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = (k + n / 2) % n;
    w.x.push_back(f.x[i]);
    w.y.push_back(f.y[i]);
    w.z.push_back(f.z[i]);
    w.t.push_back(f.t[i]);
  }
  const FrameSpan fs = frame_span(w.view(1.0));
  EXPECT_EQ(fs.t_lo, 0.0F);
  EXPECT_EQ(fs.t_hi, f.t.back());
  const auto [r0, worst0] = rs.integrate(f);
  const auto [r, worst] = rs.integrate(w);
  ASSERT_TRUE(r.pose_ok);
  EXPECT_EQ(r.counters.not_finite, r0.counters.not_finite);
  EXPECT_NEAR(static_cast<double>(r.counters.fused), static_cast<double>(r0.counters.fused), 4.0)
      << "the same points but for the outlier test's neighbours at the seam";
  EXPECT_LT(worst, 1e-3);
}

TEST(Integrator, AnUnsampledTimeFarOutsideTheFramesSpanIsNotFinite) {
  // 74 lines of 70: 5180 points, the span's sample reads every second time. A time of 0.5 s
  // (ten spans beyond the frame's end) on a point the sample skips is no usable time: that point
  // is counted not finite and the rest is fused. On a point the sample reads, the span becomes
  // every time's (0 .. 0.5 s) and that point is posed at its own time like the others.
  const RisingScan rs;
  const Frame f = rs.scan(74);
  ASSERT_EQ(f.t.size(), 5180U);
  const std::size_t odd = 1001, even = 1000;  // two returns in the middle of the frame
  ASSERT_FALSE(std::isnan(f.x[odd]));
  ASSERT_FALSE(std::isnan(f.x[even]));
  const auto [r0, worst0] = rs.integrate(f);
  Frame skipped = f;
  skipped.t[odd] = 0.5F;
  // Points past the filters and the outlier test (fused, gated, obstacle or too uncertain).
  auto posed = [](const PointCounters& c) { return c.in - c.not_finite - c.range - c.self - c.outlier; };
  const auto [r1, worst1] = rs.integrate(skipped);
  ASSERT_TRUE(r1.pose_ok);
  EXPECT_EQ(r1.counters.not_finite, r0.counters.not_finite + 1);
  EXPECT_EQ(posed(r1.counters) + 1, posed(r0.counters));
  EXPECT_LT(worst1, 1e-3);
  Frame sampled = f;
  sampled.t[even] = 0.5F;
  EXPECT_EQ(frame_span(sampled.view(1.0)).t_hi, 0.5F);
  const auto [r2, worst2] = rs.integrate(sampled);
  ASSERT_TRUE(r2.pose_ok);
  EXPECT_EQ(r2.counters.not_finite, r0.counters.not_finite);
  EXPECT_EQ(posed(r2.counters), posed(r0.counters)) << "the point is posed at its own time, 0.5 s";
}

TEST(Integrator, FramesOutsideTheStateHistoryAreDropped) {
  const MappingParams p = params();
  ElevationMap map(p.grid, p.forget);
  CloudIntegrator integ(p);
  const auto hist = history_still(Eigen::Vector3d(0, 0, 0.8), 0.0, 1.0);
  Frame f;
  f.push(Eigen::Vector3d(5, 0, -2), 0.0F);
  const FrameResult r = integ.integrate(f.view(3.0), hist, map);
  EXPECT_FALSE(r.pose_ok);
  EXPECT_EQ(r.counters.no_pose, 1U);
}

// Elevation of a point in I as a function of every perturbation the variance model covers.
struct Perturb {
  double dr = 0;
  Eigen::Vector3d beam = Eigen::Vector3d::Zero();   // rotation of the beam in s
  Eigen::Vector3d calib = Eigen::Vector3d::Zero();  // rotation of R_VS, in V
  Eigen::Vector3d calib_p = Eigen::Vector3d::Zero();
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();    // δp_IV in I
  Eigen::Vector3d att = Eigen::Vector3d::Zero();    // δθ in I: R_IV ← exp(δθ) R_IV
};

Eigen::Matrix3d expm(const Eigen::Vector3d& w) {
  const double a = w.norm();
  return a < 1e-300 ? Eigen::Matrix3d::Identity() : Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

double height(const Eigen::Vector3d& p_s, const Eigen::Isometry3d& X_VS, const VehicleSample& v, const Perturb& d) {
  const Eigen::Vector3d u = p_s.normalized();
  const Eigen::Vector3d ps = expm(d.beam) * ((p_s.norm() + d.dr) * u);
  const Eigen::Vector3d pV = expm(d.calib) * X_VS.linear() * ps + X_VS.translation() + d.calib_p;
  const Eigen::Vector3d pI = expm(d.att) * v.q_IV.toRotationMatrix() * pV + v.p_IV_I + d.pos;
  return pI.z();
}

TEST(Integrator, VarianceMatchesFirstOrderPropagationByFiniteDifferences) {
  MappingParams p = params();
  p.noise.sigma_calib_pos = Eigen::Vector3d(0.004, 0.006, 0.008);
  ElevationMap map(p.grid, p.forget);
  CloudIntegrator integ(p);
  VehicleSample v = test::still(1.0, Eigen::Vector3d(2.0, -1.0, 0.8), 0.3);
  v.q_IV = v.q_IV * Eigen::Quaterniond(Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY()));
  Matrix6d S;
  S << 4e-4, 1e-5, 2e-5, 1e-6, -2e-6, 0,
       1e-5, 5e-4, -1e-5, 3e-6, 1e-6, 0,
       2e-5, -1e-5, 9e-4, 4e-6, -5e-6, 1e-6,
       1e-6, 3e-6, 4e-6, 3e-5, 2e-6, 0,
       -2e-6, 1e-6, -5e-6, 2e-6, 4e-5, 0,
       0, 0, 1e-6, 0, 0, 1e-4;
  v.pose_covariance = S;
  PoseHistory hist;
  hist.push(v);
  const Eigen::Vector3d p_s(9.0, 2.5, -3.0);
  // Scan neighbours 0.5 m to either side (other cells, ranges within the outlier threshold):
  // a lone return would be isolated.
  Frame f;
  f.push(p_s + Eigen::Vector3d(0.0, 0.5, 0.0), 0.0F);
  f.push(p_s, 0.0F);
  f.push(p_s - Eigen::Vector3d(0.0, 0.5, 0.0), 0.0F);
  ASSERT_EQ(integ.integrate(f.view(1.0), hist, map).counters.fused, 3U);
  const Eigen::Vector3d p_I = v.X_IV() * integ.X_VS() * p_s;
  const Cell* c = map.find_cell(index_of(p_I.head<2>(), 0.2));
  ASSERT_NE(c, nullptr);

  // J Σ Jᵀ with J by central differences, Σ block-diagonal over the groups.
  const double h = 1e-6;
  auto d = [&](auto set) {
    Perturb a, b;
    set(a, h);
    set(b, -h);
    return (height(p_s, integ.X_VS(), v, a) - height(p_s, integ.X_VS(), v, b)) / (2 * h);
  };
  double var = 0.0;
  var += std::pow(d([](Perturb& q, double e) { q.dr = e; }) * p.noise.sigma_range, 2);
  for (int k = 0; k < 3; ++k) {
    var += std::pow(d([&](Perturb& q, double e) { q.beam[k] = e; }), 2) * std::pow(p.noise.sigma_angle, 2);
    var += std::pow(d([&](Perturb& q, double e) { q.calib[k] = e; }), 2) * std::pow(p.noise.sigma_calib_angle, 2);
    var += std::pow(d([&](Perturb& q, double e) { q.calib_p[k] = e; }) * p.noise.sigma_calib_pos[k], 2);
  }
  Eigen::Matrix<double, 1, 6> J;
  for (int k = 0; k < 3; ++k) {
    J(k) = d([&](Perturb& q, double e) { q.pos[k] = e; });
    J(3 + k) = d([&](Perturb& q, double e) { q.att[k] = e; });
  }
  var += (J * S * J.transpose())(0, 0);
  EXPECT_NEAR(static_cast<double>(c->variance), var, 1e-3 * var);
  EXPECT_NEAR(static_cast<double>(c->z), p_I.z(), 1e-5);
}

}  // namespace
}  // namespace dozer::mapping
