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

namespace {

constexpr std::uint64_t kGamma = 0x9E3779B97F4A7C15ULL;  // 2^64 / golden ratio, odd

// SplitMix64's output function (a bijection of the 64-bit words; every input bit reaches every
// output bit).
std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

double unit_of(std::uint64_t bits) { return static_cast<double>(bits >> 11) * 0x1p-53; }

// A short SplitMix64 stream for the ziggurat's rare extra draws.
struct SplitMix {
  std::uint64_t state;
  std::uint64_t next() { return mix64(state += kGamma); }
  double unit() { return unit_of(next()); }
  double open_unit() { return (static_cast<double>(next() >> 11) + 0.5) * 0x1p-53; }  // (0, 1)
};

// Ziggurat of the unnormalized density f(x) = exp(-x²/2), x >= 0: kLayers strips of equal area
// v, the base one holding the tail beyond r. x[0] = v/f(r) (the base strip's virtual width),
// x[1] = r, x[i+1] = f⁻¹(v/x[i] + f(x[i])), x[kLayers] = 0. A sample picks a strip i and a
// signed u in (-1, 1); u·x[i] is accepted at once when |u| < x[i+1]/x[i] (inside the rectangle
// under the strip above).
constexpr int kLayers = 256;
constexpr double kR = 3.6541528853610088;  // r for 256 strips (Marsaglia & Tsang 2000)

struct Ziggurat {
  double x[kLayers + 1];
  double ratio[kLayers];  // x[i+1] / x[i]
  double f[kLayers + 1];  // f(x[i])
  Ziggurat() {
    auto fx = [](double v) { return std::exp(-0.5 * v * v); };
    // Area of each strip: the rectangle r·f(r) plus the tail ∫_r^∞ f = √(π/2)·erfc(r/√2).
    const double v =
        kR * fx(kR) + std::sqrt(0.5 * 3.14159265358979323846) * std::erfc(kR / std::sqrt(2.0));
    x[0] = v / fx(kR);
    x[1] = kR;
    for (int i = 1; i < kLayers - 1; ++i) {
      x[i + 1] = std::sqrt(-2.0 * std::log(v / x[i] + fx(x[i])));
    }
    x[kLayers] = 0.0;
    for (int i = 0; i < kLayers; ++i) ratio[i] = x[i + 1] / x[i];
    for (int i = 0; i <= kLayers; ++i) f[i] = fx(x[i]);
  }
};

const Ziggurat& ziggurat() {
  static const Ziggurat z;  // thread-safe initialization, then read-only
  return z;
}

}  // namespace

std::uint64_t counter_bits(std::uint64_t key, std::uint64_t counter) {
  return mix64(key + (counter + 1) * kGamma);
}

double counter_uniform(std::uint64_t key, std::uint64_t counter) {
  return unit_of(counter_bits(key, counter));
}

double counter_normal(std::uint64_t key, std::uint64_t counter) {
  const Ziggurat& z = ziggurat();
  std::uint64_t bits = counter_bits(key, counter);
  SplitMix more{bits};
  for (;;) {
    // Disjoint bits: the strip from the low 8, u from the high 53 (signed: 2·unit − 1).
    const auto i = static_cast<int>(bits & (kLayers - 1));
    const double u = 2.0 * unit_of(bits) - 1.0;
    if (std::abs(u) < z.ratio[i]) return u * z.x[i];
    if (i == 0) {
      // The tail beyond r (Marsaglia 1964): x = −ln(u₁)/r, y = −ln(u₂), accepted when 2y > x².
      double t = 0.0, y = 0.0;
      do {
        t = -std::log(more.open_unit()) / kR;
        y = -std::log(more.open_unit());
      } while (2.0 * y < t * t);
      return u < 0.0 ? -(kR + t) : kR + t;
    }
    // The wedge between the rectangle and the curve: accept under f.
    const double xs = u * z.x[i];
    if (z.f[i] + more.unit() * (z.f[i + 1] - z.f[i]) < std::exp(-0.5 * xs * xs)) return xs;
    bits = more.next();
  }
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
