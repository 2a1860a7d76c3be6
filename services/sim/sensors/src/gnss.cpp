#include "dozer/sim/sensors/gnss.hpp"

#include <cmath>
#include <random>

#include "dozer/geometry/rotation.hpp"

namespace dozer::sim::sensors {

Gnss::Gnss(const GnssParams& params, const MachineParams& machine, Rng rng)
    : params_(params),
      mount_(machine.mounts.gnss),
      rng_(std::move(rng)),
      clock_(params.rate_hz),
      frame_(machine.origin),
      quality_(params.initial),
      wander_e_(params.tau_float, params.sigma_float_h),
      wander_n_(params.tau_float, params.sigma_float_h),
      wander_u_(params.tau_float, params.sigma_float_v) {}

Gnss::~Gnss() = default;
Gnss::Gnss(Gnss&&) noexcept = default;
Gnss& Gnss::operator=(Gnss&&) noexcept = default;

FixQuality Gnss::scripted_quality(const std::vector<FixEpisode>& episodes, FixQuality initial, double t) {
  FixQuality q = initial;
  for (const FixEpisode& e : episodes) {
    if (t >= e.t_begin) {
      q = e.quality;
    }
  }
  return q;
}

void Gnss::advance_quality(double t) {
  const FixQuality before = quality_;
  if (!params_.episodes.empty()) {
    quality_ = scripted_quality(params_.episodes, params_.initial, t);
  } else if (params_.markov) {
    const FixMarkovParams& m = params_.markov_params;
    auto dwell = [&](FixQuality q) {
      const double mean = q == FixQuality::kFixed ? m.mean_fixed : q == FixQuality::kFloat ? m.mean_float : m.mean_lost;
      std::exponential_distribution<double> ex(1.0 / mean);
      return ex(rng_);
    };
    if (!started_) {
      quality_until_ = t + dwell(quality_);
    }
    std::uniform_real_distribution<double> u(0.0, 1.0);
    while (t >= quality_until_) {
      const double r = u(rng_);
      switch (quality_) {
        case FixQuality::kFixed:
          quality_ = r < m.p_fixed_to_lost ? FixQuality::kLost : FixQuality::kFloat;
          break;
        case FixQuality::kFloat:
          quality_ = r < m.p_float_to_lost ? FixQuality::kLost : FixQuality::kFixed;
          break;
        case FixQuality::kLost:
          quality_ = r < m.p_lost_to_fixed ? FixQuality::kFixed : FixQuality::kFloat;
          break;
      }
      quality_until_ += dwell(quality_);
    }
  }
  if (quality_ == FixQuality::kFloat && (before != FixQuality::kFloat || !started_)) {
    // A float solution starts at the fixed one and wanders off.
    wander_e_.set(0.0);
    wander_n_.set(0.0);
    wander_u_.set(0.0);
  }
}

GnssSample Gnss::measure(double t, const Eigen::Isometry3d& X_IV) {
  const double dt = started_ ? t - last_t_ : 0.0;
  advance_quality(t);
  started_ = true;
  last_t_ = t;

  GnssSample s;
  s.t = t;
  s.t_delivered = t + params_.latency;
  s.quality = quality_;
  if (quality_ == FixQuality::kLost) {
    s.satellites = 4;
    s.hdop = 9.9;
    return s;
  }
  const Eigen::Vector3d p_IA_I = X_IV * mount_.p_VA_V;
  Eigen::Vector3d e(params_.sigma_fixed_h * std_normal(rng_), params_.sigma_fixed_h * std_normal(rng_),
                    params_.sigma_fixed_v * std_normal(rng_));
  s.sigma_east = params_.sigma_fixed_h;
  s.sigma_north = params_.sigma_fixed_h;
  s.sigma_up = params_.sigma_fixed_v;
  s.sigma_heading = params_.sigma_heading_fixed;
  s.satellites = 18;
  s.hdop = 0.7;
  s.age_of_corrections = 1.0;
  if (quality_ == FixQuality::kFloat) {
    e += Eigen::Vector3d(wander_e_.step(rng_, dt), wander_n_.step(rng_, dt), wander_u_.step(rng_, dt));
    // Reported: the stationary spread of wander plus white noise (what a receiver's filter
    // would claim for a float solution).
    s.sigma_east = std::hypot(params_.sigma_fixed_h, params_.sigma_float_h);
    s.sigma_north = s.sigma_east;
    s.sigma_up = std::hypot(params_.sigma_fixed_v, params_.sigma_float_v);
    s.sigma_heading = params_.sigma_heading_float;
    s.satellites = 12;
    s.hdop = 1.2;
    s.age_of_corrections = 3.0;
  }
  s.p_IA_I = p_IA_I + e;
  s.has_position = true;
  const Eigen::Vector3d llh = frame_.to_geodetic(s.p_IA_I);
  s.lat_deg = llh.x();
  s.lon_deg = llh.y();
  s.h = llh.z();

  // The baseline's direction in I; for baseline_V = x_V this is yaw_of(R_IV).
  const Eigen::Vector3d b_I = X_IV.linear() * mount_.baseline_V;
  const double yaw = std::atan2(b_I.y(), b_I.x());
  s.heading = geometry::true_heading_from_yaw(yaw + s.sigma_heading * std_normal(rng_));
  s.has_heading = true;
  return s;
}

void Gnss::step(double t, const Eigen::Isometry3d& X_IV) {
  while (clock_.due(t)) {
    const double tm = clock_.last_instant();
    if (in_outage(params_.outages, tm)) {
      continue;
    }
    // The pose is the one at t; with a simulation step of 1 ms the sample instant differs by
    // less than a step.
    pending_.push_back(measure(tm, X_IV));
  }
}

std::optional<GnssSample> Gnss::pop_delivered(double t) {
  if (pending_.empty() || pending_.front().t_delivered > t + 1e-9) {
    return std::nullopt;
  }
  GnssSample s = pending_.front();
  pending_.pop_front();
  return s;
}

}  // namespace dozer::sim::sensors
