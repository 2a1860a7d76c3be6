#include "dozer/sim/sensors/lidar.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>

#include "dozer/sim/sensors/raycast.hpp"
#include "test_state.hpp"

namespace dozer::sim::sensors {
namespace {

// 60 m × 40 m of flat ground at z = 0 in 0.1 m cells, the machine near its middle-left.
Terrain flat_terrain() { return Terrain(Eigen::Vector2d(-20.0, -20.0), 0.1, 601, 401, 0.3); }

Eigen::Isometry3d X_IV_of(const PlantState& s) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = s.q_IV.toRotationMatrix();
  X.translation() = s.p_IV_I;
  return X;
}

std::map<LidarLabel, int> count_labels(const LidarFrame& f) {
  std::map<LidarLabel, int> n;
  for (const LidarPoint& p : f.points) ++n[p.label];
  return n;
}

TEST(Lidar, FrameHas2590PointsWithTimesWithin50Ms) {
  const Terrain terrain = flat_terrain();
  Lidar lidar(LidarParams{}, MachineParams{}, make_rng(1, 7));
  LidarFrame f;
  lidar.generate_frame(test::parked(), terrain, 2.0, f);
  ASSERT_EQ(f.points.size(), 2590U);
  EXPECT_EQ(f.t0, 2.0);
  for (const LidarPoint& p : f.points) {
    EXPECT_GE(p.t, 0.0F);
    EXPECT_LT(p.t, 0.05F);
    if (p.label == LidarLabel::kNone) {
      EXPECT_TRUE(std::isnan(p.p_s.x()));
    } else {
      EXPECT_LE(p.p_s.norm(), 35.1F);
      EXPECT_GE(p.intensity, 0.0F);
      EXPECT_LE(p.intensity, 1.0F);
    }
  }
  const auto n = count_labels(f);
  // Looking 25° down with ±20° vertical FoV the upper beams are 5° below the horizon: from 3.1 m
  // up they meet the ground 3.1 / tan 5° = 35.4 m away, beyond range_max (no return).
  EXPECT_GT(n.at(LidarLabel::kNone), 0);
  EXPECT_GT(n.at(LidarLabel::kGround), 1000);
  EXPECT_EQ(f.returns, 2590 - n.at(LidarLabel::kNone));
}

// The 128-beam spinning model through the same caster: one revolution per 0.1 s frame, the
// forward half (pitched 25° down) on the ground, the backward half in the sky.
TEST(Lidar, SpinningFrameHas131072PointsOverOneRevolutionInTenthOfASecond) {
  const Terrain terrain = flat_terrain();
  LidarParams p;
  p.pattern = spinning_pattern();
  p.dust.rate_hz = 0.0;
  Lidar lidar(p, MachineParams{}, make_rng(1, 7));
  LidarFrame f;
  lidar.generate_frame(test::parked(), terrain, 2.0, f);
  ASSERT_EQ(f.points.size(), 131072U);
  int front_ground = 0, back_ground = 0;
  for (std::size_t i = 0; i < f.points.size(); ++i) {
    const LidarPoint& pt = f.points[i];
    ASSERT_GE(pt.t, 0.0F);
    ASSERT_LT(pt.t, 0.1F);
    if (pt.label != LidarLabel::kGround) continue;
    const std::size_t column = i / 128;
    // Columns 256..767 face forward (azimuth within ±90°).
    if (column >= 256 && column < 768) {
      ++front_ground;
    } else {
      ++back_ground;
    }
  }
  // Forward the channels span el − 25°·cos(azimuth) below V's horizon, el in ±22.5°; from
  // 3.1 m up the ground lies within 35 m from 5.1° down: (25°·cos a + 17.4°)/45° of the
  // channels, 94 % straight ahead, 39 % sideways, 74 % averaged over ±90° (48 500 beams), less
  // what the blade and masts take.
  EXPECT_GT(front_ground, 512 * 128 * 6 / 10);
  EXPECT_LT(front_ground, 512 * 128 * 8 / 10);
  // Backward and sideways the field tilts up: the lower channels of the side columns only.
  EXPECT_LT(back_ground, front_ground / 2);
  EXPECT_EQ(f.returns, 131072 - count_labels(f)[LidarLabel::kNone]);
}

TEST(Lidar, RangeErrorOnFlatGroundMatchesConfiguredNoise) {
  const Terrain terrain = flat_terrain();
  LidarParams p;
  p.sigma_angle = 0.0;  // pure range noise: the point stays on the nominal beam
  p.range_bias = 0.01;
  p.dust.rate_hz = 0.0;
  Lidar lidar(p, MachineParams{}, make_rng(2, 7));
  const PlantState s = test::parked();
  const Eigen::Isometry3d X_IS = X_IV_of(s) * lidar.X_VS();
  double sum = 0, sum2 = 0;
  int n = 0;
  LidarFrame f;
  for (int k = 0; k < 20; ++k) {
    lidar.generate_frame(s, terrain, 0.05 * k, f);
    for (const LidarPoint& pt : f.points) {
      if (pt.label != LidarLabel::kGround) continue;
      // The nominal beam in I meets z = 0 at r = -o_z / d_z.
      const Eigen::Vector3d d_I = X_IS.linear() * pt.p_s.cast<double>().normalized();
      const double r_true = -X_IS.translation().z() / d_I.z();
      const double e = pt.p_s.cast<double>().norm() - r_true;
      sum += e;
      sum2 += e * e;
      ++n;
    }
  }
  ASSERT_GT(n, 20000);
  const double mean = sum / n;
  const double std = std::sqrt(sum2 / n - mean * mean);
  // Terrain intersection is refined to 1 mm along the ray, float storage adds < 0.01 mm.
  EXPECT_NEAR(mean, 0.01, 0.001);
  EXPECT_NEAR(std, 0.015, 0.015 * 0.03);
}

TEST(Lidar, GroundPointsLieOnASlopedSurfaceWithinTheNoise) {
  Terrain terrain = flat_terrain();
  // A 10 % ramp rising along x from x = 5 m, plus a 0.3 m bump across at x = 10 m.
  for (int iy = 0; iy < terrain.ny(); ++iy) {
    for (int ix = 0; ix < terrain.nx(); ++ix) {
      const Eigen::Vector2d q = terrain.position({ix, iy});
      double z = q.x() > 5.0 ? 0.1 * (q.x() - 5.0) : 0.0;
      if (std::abs(q.x() - 10.0) < 1.0) z += 0.15 * (1.0 + std::cos(std::numbers::pi * (q.x() - 10.0)));
      terrain.set_node({ix, iy}, z, z - 0.3);
    }
  }
  LidarParams p;  // default noise: 15 mm range, 0.5 mrad angle
  Lidar lidar(p, MachineParams{}, make_rng(3, 7));
  const PlantState s = test::parked(0.0, 0.0, 0.2);
  const Eigen::Isometry3d X_IS = X_IV_of(s) * lidar.X_VS();
  LidarFrame f;
  lidar.generate_frame(s, terrain, 0.0, f);
  int n = 0;
  for (const LidarPoint& pt : f.points) {
    if (pt.label != LidarLabel::kGround) continue;
    const Eigen::Vector3d p_I = X_IS * pt.p_s.cast<double>();
    const double r = pt.p_s.cast<double>().norm();
    // Per point: 5 σ of range noise plus the offset of 5 σ of pointing jitter on each axis,
    // which on a surface sloped up to ~25° moves the point off it by at most r·|δ|·(1 + tan).
    const double tol = 5.0 * (p.sigma_range + r * p.sigma_angle * std::sqrt(2.0) * 1.5) + 0.002;
    EXPECT_NEAR(p_I.z(), terrain.surface_height(p_I.x(), p_I.y()), tol) << "r = " << r;
    ++n;
  }
  EXPECT_GT(n, 1000);
}

TEST(Lidar, SeesTheBladeAndMastsWhereTheyAre) {
  const Terrain terrain = flat_terrain();
  LidarParams p;
  p.dust.rate_hz = 0.0;
  const MachineParams m;
  Lidar lidar(p, m, make_rng(4, 7));
  PlantState s = test::parked();
  s.p_IE_I.z() += 0.3;  // blade raised 0.3 m: its plate is clear of the ground
  const MachineSilhouette sil = machine_silhouette(s, m);
  const Eigen::Isometry3d X_IS = X_IV_of(s) * lidar.X_VS();
  LidarFrame f;
  lidar.generate_frame(s, terrain, 0.0, f);
  const auto n = count_labels(f);
  ASSERT_GT(n.count(LidarLabel::kBlade) ? n.at(LidarLabel::kBlade) : 0, 20);
  ASSERT_GT(n.count(LidarLabel::kMast) ? n.at(LidarLabel::kMast) : 0, 2);
  const double tol = 5.0 * p.sigma_range + 5.0 * 5.0 * p.sigma_angle * std::sqrt(2.0);
  const Eigen::Vector3d normal = sil.blade.edge_u.cross(sil.blade.edge_v).normalized();
  for (const LidarPoint& pt : f.points) {
    const Eigen::Vector3d p_I = X_IS * pt.p_s.cast<double>();
    if (pt.label == LidarLabel::kBlade) {
      // On the plate: near its plane, inside its width, between edge and top.
      const Eigen::Vector3d rel = p_I - sil.blade.corner;
      EXPECT_NEAR(rel.dot(normal), 0.0, tol);
      const double a = rel.dot(sil.blade.edge_u) / sil.blade.edge_u.squaredNorm();
      const double b = rel.dot(sil.blade.edge_v) / sil.blade.edge_v.squaredNorm();
      EXPECT_GT(a, -0.02);
      EXPECT_LT(a, 1.02);
      EXPECT_GT(b, -0.05);
      EXPECT_LT(b, 1.05);
      EXPECT_GT(p_I.z(), 0.25);  // above the ground, where the raised blade is
    } else if (pt.label == LidarLabel::kMast) {
      // On a mast: at the mast radius from its axis.
      double best = 1e9;
      for (const Capsule& c : sil.masts) {
        const Eigen::Vector3d ab = c.b - c.a;
        const double h = std::clamp((p_I - c.a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
        best = std::min(best, (p_I - (c.a + h * ab)).norm());
      }
      EXPECT_NEAR(best, m.blade.mast_radius, tol);
    }
  }
}

TEST(Lidar, DustPointsAreInTheAirInFrontOfTheBlade) {
  const Terrain terrain = flat_terrain();
  LidarParams p;
  p.dust.rate_hz = 200.0;  // 10 per frame on average
  const MachineParams m;
  Lidar lidar(p, m, make_rng(5, 7));
  const PlantState s = test::parked();
  const Eigen::Isometry3d X_IS = X_IV_of(s) * lidar.X_VS();
  int dust = 0;
  LidarFrame f;
  for (int k = 0; k < 100; ++k) {
    lidar.generate_frame(s, terrain, 0.05 * k, f);
    for (const LidarPoint& pt : f.points) {
      if (pt.label != LidarLabel::kDust) continue;
      ++dust;
      const Eigen::Vector3d p_I = X_IS * pt.p_s.cast<double>();
      // Blade edge at x = 3.35 on the ground; dust box 0.3–4 m ahead, 0.3–2.5 m up (± noise).
      EXPECT_GT(p_I.z(), 0.25);
      EXPECT_LT(p_I.z(), 2.55);
      EXPECT_GT(p_I.x(), 3.35 + 0.25);
      EXPECT_LT(p_I.x(), 3.35 + 4.05);
      EXPECT_LT(std::abs(p_I.y()), 0.5 * m.blade.width + p.dust.margin_y + 0.05);
    }
  }
  // Poisson with mean 1000 over 100 frames: ±4 σ = ±126 (a few beams may be blocked first).
  EXPECT_NEAR(dust, 1000, 130);
}

TEST(Lidar, StreamingFramesUseThePoseAtEachPointsTime) {
  const Terrain terrain = flat_terrain();
  LidarParams p;
  p.dust.rate_hz = 0.0;
  p.sigma_angle = 0.0;
  Lidar lidar(p, MachineParams{}, make_rng(6, 7));
  // The machine rises at 2 m/s (a test motion): within a 50 ms frame V moves 10 cm up.
  LidarFrame f;
  std::vector<LidarFrame> frames;
  std::vector<double> delivered_at;
  for (int k = 0; k <= 120; ++k) {
    PlantState s = test::parked();
    s.t = k * 1e-3;
    s.p_IV_I.z() += 2.0 * s.t;
    s.p_IE_I.z() += 2.0 * s.t;
    if (lidar.step(s, terrain, f)) {
      frames.push_back(f);
      delivered_at.push_back(s.t);
    }
  }
  ASSERT_EQ(frames.size(), 2U);
  EXPECT_DOUBLE_EQ(frames[0].t0, 0.0);
  EXPECT_DOUBLE_EQ(frames[1].t0, 0.05);
  EXPECT_NEAR(delivered_at[0], 0.050, 1e-9);  // the last beam fires at 49.98 ms
  double worst_own = 0.0, worst_start = 0.0;
  for (const LidarPoint& pt : frames[1].points) {
    if (pt.label != LidarLabel::kGround) continue;
    auto z_with_pose_at = [&](double t) {
      // Beams were cast at the step that reached them (1 ms steps): pose at ceil(t, 1 ms).
      PlantState s = test::parked();
      s.p_IV_I.z() += 2.0 * t;
      return (X_IV_of(s) * lidar.X_VS() * pt.p_s.cast<double>()).z();
    };
    const double t_cast = std::ceil((frames[1].t0 + static_cast<double>(pt.t)) * 1000.0 - 1e-6) / 1000.0;
    worst_own = std::max(worst_own, std::abs(z_with_pose_at(t_cast)));
    worst_start = std::max(worst_start, std::abs(z_with_pose_at(frames[1].t0)));
  }
  EXPECT_LT(worst_own, 5.0 * p.sigma_range + 0.002);
  EXPECT_GT(worst_start, 0.09);  // late beams are ~10 cm off with the frame-start pose
}

TEST(Lidar, OutageSkipsFrames) {
  const Terrain terrain = flat_terrain();
  LidarParams p;
  p.outages = {{0.04, 0.09}};  // swallows the frame starting at 0.05
  Lidar lidar(p, MachineParams{}, make_rng(7, 7));
  LidarFrame f;
  std::vector<double> t0;
  for (int k = 0; k <= 200; ++k) {
    PlantState s = test::parked();
    s.t = k * 1e-3;
    if (lidar.step(s, terrain, f)) t0.push_back(f.t0);
  }
  ASSERT_EQ(t0.size(), 3U);
  EXPECT_NEAR(t0[0], 0.0, 1e-12);
  EXPECT_NEAR(t0[1], 0.10, 1e-12);
  EXPECT_NEAR(t0[2], 0.15, 1e-12);
}

TEST(Lidar, SameSeedSameFrame) {
  const Terrain terrain = flat_terrain();
  Lidar a(LidarParams{}, MachineParams{}, make_rng(8, 7));
  Lidar b(LidarParams{}, MachineParams{}, make_rng(8, 7));
  LidarFrame fa, fb;
  a.generate_frame(test::parked(), terrain, 0.0, fa);
  b.generate_frame(test::parked(), terrain, 0.0, fb);
  for (std::size_t i = 0; i < fa.points.size(); ++i) {
    if (fa.points[i].label == LidarLabel::kNone) continue;
    ASSERT_EQ(fa.points[i].p_s, fb.points[i].p_s);
  }
}

// A person-sized box 8 m ahead of the parked machine (its centre on the pass line): the lidar
// returns from it, every such point lies on the box's surface in I, and the ground behind it
// outside its time window the box is not there.
TEST(Lidar, SeesASceneObjectOnlyInsideItsTimeWindow) {
  const Terrain terrain = flat_terrain();
  SceneObject person;
  person.centre_I = Eigen::Vector2d(8.0, 0.0);
  person.size_x = 0.5;
  person.size_y = 0.5;
  person.height = 1.8;
  person.appear = 5.0;
  person.leave = 10.0;
  LidarParams p;
  p.dust.rate_hz = 0.0;
  Lidar lidar(p, MachineParams{}, make_rng(1, 7));
  lidar.set_objects({person});
  PlantState s = test::parked();
  const Eigen::Isometry3d X_IS = X_IV_of(s) * lidar.X_VS();
  LidarFrame f;
  for (const double t : {1.0, 6.0, 12.0}) {
    s.t = t;
    lidar.generate_frame(s, terrain, t, f);
    const auto n = count_labels(f);
    const int hits = n.count(LidarLabel::kObject) ? n.at(LidarLabel::kObject) : 0;
    if (!person.present(t)) {
      EXPECT_EQ(hits, 0) << "t = " << t << ": the object is not in the scene";
      continue;
    }
    // 0.5 m wide at 8 m is ~3.6°: several of the 70 columns (1.6° apart at the interlace), each
    // with rows 0.5° to 1° apart over 1.8 m of height.
    EXPECT_GE(hits, 10) << "t = " << t;
    for (const LidarPoint& pt : f.points) {
      if (pt.label != LidarLabel::kObject) continue;
      const Eigen::Vector3d q = X_IS * pt.p_s.cast<double>();
      EXPECT_GE(q.x(), 7.75 - 0.1) << "on the face towards the machine or on top";
      EXPECT_LE(q.x(), 8.25 + 0.1);
      EXPECT_LE(std::abs(q.y()), 0.25 + 0.05);
      EXPECT_GE(q.z(), -0.05);
      EXPECT_LE(q.z(), 1.85);
    }
  }
}

TEST(Lidar, SeesACylinderFromTheSide) {
  const Terrain terrain = flat_terrain();
  SceneObject post;
  post.shape = SceneObject::Shape::kCylinder;
  post.centre_I = Eigen::Vector2d(7.0, 0.0);
  post.radius = 0.3;
  post.height = 1.5;
  LidarParams p;
  p.dust.rate_hz = 0.0;
  Lidar lidar(p, MachineParams{}, make_rng(1, 7));
  lidar.set_objects({post});
  const PlantState s = test::parked();
  const Eigen::Isometry3d X_IS = X_IV_of(s) * lidar.X_VS();
  LidarFrame f;
  lidar.generate_frame(s, terrain, 0.0, f);
  int hits = 0;
  for (const LidarPoint& pt : f.points) {
    if (pt.label != LidarLabel::kObject) continue;
    ++hits;
    const Eigen::Vector3d q = X_IS * pt.p_s.cast<double>();
    const double r = (q.head<2>() - post.centre_I).norm();
    if (q.z() < 1.45) {
      EXPECT_NEAR(r, 0.3, 0.08) << "on the mantle";
    } else {
      EXPECT_LE(r, 0.3 + 0.05) << "on the top cap";
      EXPECT_NEAR(q.z(), 1.5, 0.05);
    }
  }
  EXPECT_GE(hits, 5);
}

// Counter-based beam noise: a frame cast in 1 ms steps at a frozen pose (the plant's stepping)
// equals the same frame cast in one go, bit for bit, and the next frame's noise differs.
TEST(Lidar, BeamNoiseDependsOnSeedFrameAndBeamNotOnHowTheFrameIsCast) {
  const Terrain terrain = flat_terrain();
  LidarParams p;
  p.dust.rate_hz = 0.0;  // the dust beams come from the frame-start draw: same here, but off
  Lidar once(p, MachineParams{}, make_rng(9, 7));
  Lidar stepped(p, MachineParams{}, make_rng(9, 7));
  LidarFrame f_once, f_stepped, f_next;
  once.generate_frame(test::parked(), terrain, 0.0, f_once);
  once.generate_frame(test::parked(), terrain, 0.05, f_next);
  bool delivered = false;
  for (int k = 0; k <= 50 && !delivered; ++k) {
    PlantState s = test::parked();
    s.t = k * 1e-3;
    delivered = stepped.step(s, terrain, f_stepped);
  }
  ASSERT_TRUE(delivered);
  ASSERT_EQ(f_once.points.size(), f_stepped.points.size());
  int returns = 0, moved = 0;
  for (std::size_t i = 0; i < f_once.points.size(); ++i) {
    ASSERT_EQ(f_once.points[i].label, f_stepped.points[i].label) << "beam " << i;
    if (f_once.points[i].label == LidarLabel::kNone) continue;
    ++returns;
    ASSERT_EQ(f_once.points[i].p_s, f_stepped.points[i].p_s) << "beam " << i;
    const LidarPoint& next = f_next.points[i];
    if (next.label != LidarLabel::kNone && next.p_s != f_once.points[i].p_s) ++moved;
  }
  EXPECT_GT(returns, 1000);
  EXPECT_GT(moved, returns * 9 / 10);  // a new frame, new noise
}

// The small-angle jitter against the exact direction beam_direction(a + da, e + de): within
// 1.5·(da² + de²) rad for steps up to 5 mrad, over the whole field (including ±85° elevation).
TEST(Lidar, JitteredDirectionMatchesTheExactOneToSecondOrder) {
  Rng rng = make_rng(10, 1);
  std::uniform_real_distribution<double> az(-3.1, 3.1), el(-1.48, 1.48), step(-0.005, 0.005);
  double worst = 0.0;
  for (int k = 0; k < 10000; ++k) {
    const double a = az(rng), e = el(rng), da = step(rng), de = step(rng);
    const Eigen::Vector3d got = jittered(beam_direction(a, e), da, de);
    const Eigen::Vector3d want = beam_direction(a + da, e + de);
    ASSERT_NEAR(got.norm(), 1.0, 1e-9);  // 3ε²/8, ε = (c·da)² + de² <= 5·10⁻⁵
    const double angle = std::asin(std::min(1.0, got.cross(want).norm()));
    worst = std::max(worst, angle / (da * da + de * de));
  }
  EXPECT_LT(worst, 1.5);
  // The lidar's own scale: 5σ of 0.5 mrad on both axes is off by < 2·10⁻⁶ rad (0.07 mm at 35 m,
  // against σ_range = 15 mm).
  const Eigen::Vector3d d = jittered(beam_direction(0.3, -0.2), 0.0025, 0.0025);
  EXPECT_LT(d.cross(beam_direction(0.3025, -0.1975)).norm(), 2e-6);
}

}  // namespace
}  // namespace dozer::sim::sensors
