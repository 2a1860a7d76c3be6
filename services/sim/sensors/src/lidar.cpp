#include "dozer/sim/sensors/lidar.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>

#include "dozer/sim/sensors/raycast.hpp"

namespace dozer::sim::sensors {

namespace {

Eigen::Isometry3d pose_of(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = q.normalized().toRotationMatrix();
  X.translation() = p;
  return X;
}

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// A ball that holds a shape, to skip the exact intersection of rays that miss it.
using Ball = detail::CullBall;  // r2 a little generous against rounding
// Parallelogram: its corners lie at ±(u + v)/2, ±(u − v)/2 from its centre.
Ball ball_of(const Quad& q) {
  const double r2 =
      0.25 * std::max((q.edge_u + q.edge_v).squaredNorm(), (q.edge_u - q.edge_v).squaredNorm());
  return {q.corner + 0.5 * (q.edge_u + q.edge_v), r2 * (1.0 + 1e-9) + 1e-12};
}
// Capsule: radius |b − a|/2 + r, bounded without a square root by (x + y)² <= 2(x² + y²).
Ball ball_of(const Capsule& k) {
  const double r2 = 2.0 * (0.25 * (k.b - k.a).squaredNorm() + k.radius * k.radius);
  return {0.5 * (k.a + k.b), r2 * (1.0 + 1e-9) + 1e-12};
}
// False when the ray o + t·d (unit d, t > 0) certainly does not enter the ball before t_max.
// Culling only: whatever lies in the ball is met no earlier than the ray enters it.
bool may_hit(const Ball& b, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_max) {
  const Eigen::Vector3d m = b.c - o;
  const double along = m.dot(d);  // closest approach along the ray [m]
  const double m2 = m.squaredNorm();
  const double half2 = b.r2 - (m2 - along * along);  // (half chord)² [m²]
  if (half2 < 0.0) return false;                     // the line passes outside
  if (m2 > b.r2 && along < 0.0) return false;        // outside and moving away
  const double ahead = along - t_max;                // entry = along − half chord > t_max?
  return !(ahead > 0.0 && ahead * ahead > half2);
}

// Entry of the ray o + t·d (unit d) into an upright object standing at base height z_base [m]:
// the box's slabs, or the cylinder's side and top cap.
std::optional<RayHit> intersect_object(const SceneObject& obj, double z_base, const Eigen::Vector3d& o,
                                       const Eigen::Vector3d& d) {
  const Eigen::Vector3d c(obj.centre_I.x(), obj.centre_I.y(), z_base + 0.5 * obj.height);
  if (obj.shape == SceneObject::Shape::kBox) {
    Eigen::Isometry3d X_IB = Eigen::Isometry3d::Identity();
    X_IB.translation() = c;
    const Eigen::Vector3d half(0.5 * obj.size_x, 0.5 * obj.size_y, 0.5 * obj.height);
    const std::optional<Interval> iv = intersect_box(X_IB, half, o, d);
    if (!iv || iv->t0 <= 0.0) return std::nullopt;  // none, or the ray starts inside
    // The face entered: the axis whose slab is met last.
    const Eigen::Vector3d q = (o + iv->t0 * d - c).cwiseQuotient(half).cwiseAbs();
    Eigen::Index axis = 0;
    q.maxCoeff(&axis);
    return RayHit{iv->t0, Eigen::Vector3d::Unit(axis)};
  }
  // Side: |(o + t d − c)_xy|² = r² with z inside; top: z = z_base + height within the radius.
  const Eigen::Vector2d m = o.head<2>() - c.head<2>();
  const Eigen::Vector2d dx = d.head<2>();
  const double r2 = obj.radius * obj.radius;
  const double z0 = z_base;
  const double z1 = z_base + obj.height;
  std::optional<RayHit> best;
  const double qa = dx.squaredNorm();
  if (qa > 1e-18) {
    const double qb = m.dot(dx);
    const double disc = qb * qb - qa * (m.squaredNorm() - r2);
    if (disc >= 0.0) {
      const double t = (-qb - std::sqrt(disc)) / qa;
      const double z = o.z() + t * d.z();
      if (t > 0.0 && z >= z0 && z <= z1) {
        best = RayHit{t, Eigen::Vector3d(m.x() + t * dx.x(), m.y() + t * dx.y(), 0.0).normalized()};
      }
    }
  }
  if (std::abs(d.z()) > 1e-15) {
    const double t = (z1 - o.z()) / d.z();
    if (t > 0.0 && (m + t * dx).squaredNorm() <= r2 && (!best || t < best->t)) {
      best = RayHit{t, Eigen::Vector3d::UnitZ()};
    }
  }
  return best;
}

// jittered() (lidar.hpp), inlined into the beam loop.
// d = (c·cos a, c·sin a, sin e), c = cos e: ∂d/∂a = (−d_y, d_x, 0), ∂d/∂e = (−s·cos a, −s·sin a, c)
// with s = sin e = d_z and (cos a, sin a) = (d_x, d_y)/c; the two are orthogonal to d and to each
// other, so the stepped vector has squared norm 1 + ε, ε = (c·da)² + de², and 1 − ε/2 normalizes
// it to within 3ε²/8 (10⁻⁹ for steps of 5 mrad, 10⁻¹³ at σ_angle) without a square root. At the
// poles (c = 0) the azimuth does not move the beam and the elevation step is taken along +x.
inline Eigen::Vector3d jitter(const Eigen::Vector3d& d_s, double da, double de) {
  const double c2 = d_s.x() * d_s.x() + d_s.y() * d_s.y();
  const double c = std::sqrt(c2);
  Eigen::Vector3d e_el(-d_s.z(), 0.0, 0.0);
  if (c > 1e-12) {
    const double k = -d_s.z() / c;
    e_el = Eigen::Vector3d(k * d_s.x(), k * d_s.y(), c);
  }
  const double eps = c2 * da * da + de * de;
  return (1.0 - 0.5 * eps) * (d_s + da * Eigen::Vector3d(-d_s.y(), d_s.x(), 0.0) + de * e_el);
}

}  // namespace

Eigen::Vector3d jittered(const Eigen::Vector3d& d_s, double d_azimuth, double d_elevation) {
  return jitter(d_s, d_azimuth, d_elevation);
}

Lidar::Lidar(const LidarParams& params, const MachineParams& machine, Rng rng)
    : params_(params),
      machine_(machine),
      rng_(std::move(rng)),
      noise_key_(rng_()),
      X_VS_(machine.mounts.lidar.X_VS()),
      clock_(1.0 / params.pattern.frame_period) {
  if (!(params.range_min >= 0.0) || !(params.range_max > params.range_min)) {
    throw std::invalid_argument("lidar: need 0 <= range_min < range_max, got " + std::to_string(params.range_min) +
                                ", " + std::to_string(params.range_max));
  }
  if (!(params.dust.x_max > params.dust.x_min) || !(params.dust.z_max > params.dust.z_min) ||
      !(params.dust.rate_hz >= 0.0)) {
    throw std::invalid_argument("lidar: dust box needs x_max > x_min, z_max > z_min and rate_hz >= 0");
  }
  for (int k = 0; k < params.pattern.interlace; ++k) {
    patterns_.push_back(make_scan_pattern(params.pattern, k));
  }
  beams_ = &patterns_.front();
  dust_.assign(beams_->size(), 0);
  candidates_.reserve(beams_->size());
  frame_.points.resize(beams_->size());
}

Eigen::Isometry3d Lidar::dust_box(const PlantState& state, Eigen::Vector3d* half_extent) const {
  const DustParams& d = params_.dust;
  *half_extent = Eigen::Vector3d(0.5 * (d.x_max - d.x_min), 0.5 * machine_.blade.width + d.margin_y,
                                 0.5 * (d.z_max - d.z_min));
  Eigen::Isometry3d X_EB = Eigen::Isometry3d::Identity();
  X_EB.translation() = Eigen::Vector3d(0.5 * (d.x_min + d.x_max), 0.0, 0.5 * (d.z_min + d.z_max));
  return pose_of(state.p_IE_I, state.q_IE) * X_EB;
}

void Lidar::begin_frame(double t0, const PlantState* state) {
  frame_.t0 = t0;
  frame_.index = frame_count_;
  frame_.returns = 0;
  beams_ = &patterns_[static_cast<std::size_t>(frame_count_ % params_.pattern.interlace)];
  ++frame_count_;
  next_beam_ = 0;
  deliver_ = !in_outage(params_.outages, t0);
  if (state == nullptr) return;  // schedule only
  frame_.points.resize(beams_->size());
  std::fill(dust_.begin(), dust_.end(), std::uint8_t{0});
  if (!deliver_ || params_.dust.rate_hz <= 0.0) {
    return;
  }
  // Beams that cross the dust box (free of the terrain or not: decided when cast). The box's
  // bounding ball culls the beams that cannot (most of the field); the rest take the slab test.
  const Eigen::Isometry3d X_IS = pose_of(state->p_IV_I, state->q_IV) * X_VS_;
  const Eigen::Isometry3d X_IB = dust_box(*state, &dust_half_);
  const Ball ball{X_IB.translation(), dust_half_.squaredNorm() * (1.0 + 1e-9) + 1e-12};
  const double t_far = params_.range_max + std::sqrt(ball.r2);
  candidates_.clear();
  for (std::size_t i = 0; i < beams_->size(); ++i) {
    const Eigen::Vector3d d_I = X_IS.linear() * (*beams_)[i].d_s;
    if (!may_hit(ball, X_IS.translation(), d_I, t_far)) continue;
    if (auto iv = intersect_box(X_IB, dust_half_, X_IS.translation(), d_I);
        iv && iv->t1 > params_.range_min && iv->t0 < params_.range_max) {
      candidates_.push_back(i);
    }
  }
  std::poisson_distribution<int> poisson(params_.dust.rate_hz * params_.pattern.frame_period);
  const std::size_t k = std::min(candidates_.size(), static_cast<std::size_t>(poisson(rng_)));
  // Partial Fisher–Yates: the first k candidates become dust beams.
  for (std::size_t j = 0; j < k; ++j) {
    std::uniform_int_distribution<std::size_t> pick(j, candidates_.size() - 1);
    std::swap(candidates_[j], candidates_[pick(rng_)]);
    dust_[candidates_[j]] = 1;
  }
}

LidarPoint Lidar::cast(std::size_t i, bool dust, const StepGeometry& g, const Terrain& terrain,
                       double t) const {
  const Beam& beam = (*beams_)[i];
  const Eigen::Isometry3d& X_IS = g.X_IS;
  const MachineSilhouette& sil = g.sil;
  const Eigen::Isometry3d& X_IB = g.X_IB;
  LidarPoint pt;
  pt.t = static_cast<float>(beam.t);
  // The beam's own draws: counter (frame · beams + beam) · kDraws + draw (lidar.hpp).
  const std::uint64_t c0 =
      (static_cast<std::uint64_t>(frame_.index) * beams_->size() + i) * kDrawsPerBeam;
  const double da = params_.sigma_angle * counter_normal(noise_key_, c0);
  const double de = params_.sigma_angle * counter_normal(noise_key_, c0 + 1);
  const Eigen::Vector3d o = X_IS.translation();
  const Eigen::Vector3d d = X_IS.linear() * jitter(beam.d_s, da, de);

  double best = params_.range_max;
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  double reflectivity = params_.reflectivity_ground;
  LidarLabel label = LidarLabel::kNone;
  if (auto h = terrain.cast_ray(o, d, params_.range_max); h && h->t < best) {
    best = h->t;
    n = Eigen::Vector3d(-h->grad_I.x(), -h->grad_I.y(), 1.0).normalized();
    label = LidarLabel::kGround;
  }
  std::size_t k = 0;  // g.balls in the order below
  auto consider = [&](const auto& shape, LidarLabel l, double rho) {
    if (!may_hit(g.balls[k++], o, d, best)) return;
    if (const std::optional<RayHit> h = intersect(shape, o, d); h && h->t < best) {
      best = h->t;
      n = h->n;
      label = l;
      reflectivity = rho;
    }
  };
  consider(sil.blade, LidarLabel::kBlade, params_.reflectivity_blade);
  consider(sil.pile_face, LidarLabel::kPile, params_.reflectivity_ground);
  consider(sil.pile_top, LidarLabel::kPile, params_.reflectivity_ground);
  for (const Capsule& c : sil.masts) {
    consider(c, LidarLabel::kMast, params_.reflectivity_blade);
  }
  for (const Capsule& c : sil.arms) {
    consider(c, LidarLabel::kPushArm, params_.reflectivity_blade);
  }
  for (const SceneObject& obj : objects_) {
    if (!obj.present(t)) continue;
    const double z_base = terrain.surface_height(obj.centre_I.x(), obj.centre_I.y());
    if (const std::optional<RayHit> h = intersect_object(obj, z_base, o, d); h && h->t < best) {
      best = h->t;
      n = h->n;
      label = LidarLabel::kObject;
      reflectivity = params_.reflectivity_ground;
    }
  }
  if (dust) {
    if (auto iv = intersect_box(X_IB, dust_half_, o, d)) {
      const double t0 = std::max(iv->t0, params_.range_min);
      const double t1 = std::min(iv->t1, best);
      if (t1 > t0) {
        best = t0 + (t1 - t0) * counter_uniform(noise_key_, c0 + 3);
        n = -d;
        label = LidarLabel::kDust;
        reflectivity = params_.reflectivity_dust;
      }
    }
  }
  if (label == LidarLabel::kNone || best < params_.range_min) {
    pt.p_s = Eigen::Vector3f::Constant(kNaN);
    return pt;
  }
  const double range =
      best + params_.range_bias + params_.sigma_range * counter_normal(noise_key_, c0 + 2);
  pt.p_s = (range * beam.d_s).cast<float>();
  const double falloff = std::min(1.0, std::pow(params_.intensity_range_ref / best, 2));
  pt.intensity = static_cast<float>(reflectivity * std::max(std::abs(n.dot(d)), 0.05) * falloff);
  pt.label = label;
  return pt;
}

void Lidar::cast_until(double t, const PlantState* state, const Terrain* terrain) {
  const std::vector<Beam>& beams = *beams_;
  const double rel = t - frame_.t0 + 1e-9;
  if (next_beam_ >= beams.size() || beams[next_beam_].t > rel) {
    return;
  }
  if (!deliver_ || state == nullptr || terrain == nullptr) {
    while (next_beam_ < beams.size() && beams[next_beam_].t <= rel) {
      ++next_beam_;
    }
    return;
  }
  // Everything that is the same for all the beams of this step, once.
  StepGeometry g;
  g.X_IS = pose_of(state->p_IV_I, state->q_IV) * X_VS_;
  g.sil = machine_silhouette(*state, machine_);
  g.X_IB = dust_box(*state, &dust_half_);
  std::size_t k = 0;
  g.balls[k++] = ball_of(g.sil.blade);
  g.balls[k++] = ball_of(g.sil.pile_face);
  g.balls[k++] = ball_of(g.sil.pile_top);
  for (const Capsule& c : g.sil.masts) g.balls[k++] = ball_of(c);
  for (const Capsule& c : g.sil.arms) g.balls[k++] = ball_of(c);
  while (next_beam_ < beams.size() && beams[next_beam_].t <= rel) {
    LidarPoint& p = frame_.points[next_beam_];
    p = this->cast(next_beam_, dust_[next_beam_] != 0, g, *terrain, state->t);
    if (p.label != LidarLabel::kNone) {
      ++frame_.returns;
    }
    ++next_beam_;
  }
}

bool Lidar::advance(double t, const PlantState* state, const Terrain* terrain, LidarFrame* out) {
  for (;;) {
    if (!in_frame_) {
      if (!clock_.due(t)) {
        return false;
      }
      begin_frame(clock_.last_instant(), state);
      in_frame_ = true;
    }
    cast_until(t, state, terrain);
    if (next_beam_ < beams_->size()) {
      return false;
    }
    in_frame_ = false;
    if (deliver_) {
      if (out != nullptr) std::swap(*out, frame_);
      return true;
    }
  }
}

bool Lidar::step(const PlantState& state, const Terrain& terrain, LidarFrame& out) {
  return advance(state.t, &state, &terrain, &out);
}

bool Lidar::step_schedule(double t) { return advance(t, nullptr, nullptr, nullptr); }

void Lidar::generate_frame(const PlantState& state, const Terrain& terrain, double t0, LidarFrame& out) {
  begin_frame(t0, &state);
  cast_until(t0 + params_.pattern.frame_period, &state, &terrain);
  std::swap(out, frame_);
}

}  // namespace dozer::sim::sensors
