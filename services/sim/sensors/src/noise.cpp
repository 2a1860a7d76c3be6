#include "dozer/sim/sensors/noise.hpp"

#include <cmath>

namespace dozer::sim::sensors {

Rng make_rng(std::uint64_t scenario_seed, std::uint64_t stream_id) {
  // seed_seq mixes both words, so nearby seeds and ids give unrelated streams.
  std::seed_seq seq{
      static_cast<std::uint32_t>(scenario_seed), static_cast<std::uint32_t>(scenario_seed >> 32),
      static_cast<std::uint32_t>(stream_id), static_cast<std::uint32_t>(stream_id >> 32)};
  return Rng(seq);
}

namespace {

// std::generate_canonical<double, 53>(rng) as libstdc++ computes it for a 64-bit engine: one
// draw scaled by 2^-64 (exact), kept below 1 — without its long-double arithmetic.
double canonical(Rng& rng) {
  const double u = static_cast<double>(rng() - Rng::min()) * 0x1p-64;
  return u >= 1.0 ? std::nextafter(1.0, 0.0) : u;
}

}  // namespace

// What a fresh std::normal_distribution<double>(0, 1) returns (libstdc++: Marsaglia's polar
// method, the pair's second value discarded with the object), bit for bit and with the same
// draws from rng (noise_test proves both), at a fraction of the cost: the lidar draws three per
// beam.
double std_normal(Rng& rng) {
  double x = 0.0, y = 0.0, r2 = 0.0;
  do {
    x = 2.0 * canonical(rng) - 1.0;
    y = 2.0 * canonical(rng) - 1.0;
    r2 = x * x + y * y;
  } while (r2 > 1.0 || r2 == 0.0);
  return y * std::sqrt(-2 * std::log(r2) / r2);
}

double ScalarNoise::sample(Rng& rng, double dt) {
  if (params_.bias_walk > 0.0 && dt > 0.0) {
    bias_ += params_.bias_walk * std::sqrt(dt) * std_normal(rng);
  }
  const double white = params_.sigma > 0.0 ? params_.sigma * std_normal(rng) : 0.0;
  return bias_ + white;
}

Eigen::Vector3d VectorNoise::sample(Rng& rng, double dt) {
  if (params_.bias_walk > 0.0 && dt > 0.0) {
    const double s = params_.bias_walk * std::sqrt(dt);
    for (int i = 0; i < 3; ++i) {
      bias_[i] += s * std_normal(rng);
    }
  }
  Eigen::Vector3d e = bias_;
  if (params_.sigma > 0.0) {
    for (int i = 0; i < 3; ++i) {
      e[i] += params_.sigma * std_normal(rng);
    }
  }
  return e;
}

double GaussMarkov::step(Rng& rng, double dt) {
  if (sigma_ <= 0.0) {
    x_ = 0.0;
    return x_;
  }
  const double phi = tau_ > 0.0 ? std::exp(-dt / tau_) : 0.0;
  x_ = phi * x_ + std::sqrt(1.0 - phi * phi) * sigma_ * std_normal(rng);
  return x_;
}

double quantize(double x, double step) {
  if (step <= 0.0) {
    return x;
  }
  return std::round(x / step) * step;
}

double FirstOrderLag::update(double u, double dt) {
  if (!started_ || tau_ <= 0.0) {
    started_ = true;
    y_ = u;
    return y_;
  }
  y_ += (1.0 - std::exp(-dt / tau_)) * (u - y_);
  return y_;
}

bool in_outage(const std::vector<Outage>& outages, double t) {
  for (const Outage& o : outages) {
    if (t >= o.t_begin && t < o.t_end) {
      return true;
    }
  }
  return false;
}

bool RateClock::due(double t) {
  // A nanosecond of slack so that t = k/rate computed by the caller still counts as reached.
  const double instant = phase_ + static_cast<double>(k_) * period_;
  if (t + 1e-9 < instant) {
    return false;
  }
  last_ = instant;
  ++k_;
  return true;
}

}  // namespace dozer::sim::sensors
