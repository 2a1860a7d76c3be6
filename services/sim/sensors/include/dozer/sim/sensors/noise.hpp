// Building blocks of every simulated sensor: seeded random numbers, white noise, bias with a
// random walk, Gauss-Markov processes, quantization, first-order lag, outage windows and a rate
// clock. Pure and deterministic: explicit time [s], caller-owned std::mt19937_64.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Core>

namespace dozer::sim::sensors {

// One generator per sensor, seeded from the scenario seed and a per-sensor stream id, so adding
// a sensor does not shift the noise of the others.
using Rng = std::mt19937_64;
Rng make_rng(std::uint64_t scenario_seed, std::uint64_t stream_id);

// Standard normal sample N(0, 1).
double std_normal(Rng& rng);

// Counter-based random numbers: each value is a pure function of (key, counter), with no state
// carried from one draw to the next, so a sensor can give every sample its own counter (the
// lidar: frame, beam and draw) and cast its samples in any order or on any thread with the same
// result. counter_bits is SplitMix64's output function applied to key + (counter + 1)·γ
// (γ = 2^64/φ, the golden-ratio increment), i.e. the counter-th output of the SplitMix64 stream
// started at key: 64 uniform bits, distinct counters giving independent-looking values.
std::uint64_t counter_bits(std::uint64_t key, std::uint64_t counter);
// Uniform on [0, 1) with 53 random bits, from counter_bits.
double counter_uniform(std::uint64_t key, std::uint64_t counter);
// Standard normal N(0, 1) from (key, counter): Marsaglia & Tsang's ziggurat (256 layers), fed by
// the SplitMix64 stream started at counter_bits(key, counter) (one 64-bit value in ≈ 99 % of the
// calls; the rejections and the tail beyond r = 3.654 draw more from the same stream).
double counter_normal(std::uint64_t key, std::uint64_t counter);

// Scalar measurement error e = b + n: constant bias b plus a random walk on it, plus white noise
// n ~ N(0, sigma²) per sample. Units are those of the measured quantity [u].
struct ScalarNoiseParams {
  double bias = 0.0;       // [u] initial bias
  double bias_walk = 0.0;  // [u/√s] random-walk density: after dt, Δb ~ N(0, bias_walk²·dt)
  double sigma = 0.0;      // [u] white-noise standard deviation per sample
};

class ScalarNoise {
 public:
  ScalarNoise() = default;
  explicit ScalarNoise(const ScalarNoiseParams& params) : params_(params), bias_(params.bias) {}
  // Advances the bias by dt [s] and returns the error of one sample [u].
  double sample(Rng& rng, double dt);
  double bias() const { return bias_; }

 private:
  ScalarNoiseParams params_;
  double bias_ = 0.0;
};

// Three independent axes with the same white-noise and random-walk figures, per-axis bias.
struct VectorNoiseParams {
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();  // [u] initial bias per axis
  double bias_walk = 0.0;                          // [u/√s]
  double sigma = 0.0;                              // [u] white noise per sample and axis
};

class VectorNoise {
 public:
  VectorNoise() = default;
  explicit VectorNoise(const VectorNoiseParams& params) : params_(params), bias_(params.bias) {}
  Eigen::Vector3d sample(Rng& rng, double dt);
  const Eigen::Vector3d& bias() const { return bias_; }

 private:
  VectorNoiseParams params_;
  Eigen::Vector3d bias_ = Eigen::Vector3d::Zero();
};

// First-order Gauss-Markov process x' = -x/tau + w, with stationary standard deviation sigma,
// discretized exactly: x_k+1 = φ x_k + sqrt(1-φ²) sigma N(0,1), φ = exp(-dt/tau).
// With tau → ∞ it is a bounded stand-in for a random walk over the time scales of interest.
class GaussMarkov {
 public:
  GaussMarkov() = default;
  GaussMarkov(double tau, double sigma) : tau_(tau), sigma_(sigma) {}
  double step(Rng& rng, double dt);
  double value() const { return x_; }
  void set(double x) { x_ = x; }

 private:
  double tau_ = 1.0;    // [s] correlation time
  double sigma_ = 0.0;  // [u] stationary standard deviation
  double x_ = 0.0;      // [u]
};

// Rounds x to the nearest multiple of step (step <= 0: no quantization).
double quantize(double x, double step);

// First-order lag y' = (u - y)/tau, discretized exactly for a piecewise-constant input; the
// first update returns its input (the sensor starts settled). tau <= 0: no lag.
class FirstOrderLag {
 public:
  FirstOrderLag() = default;
  explicit FirstOrderLag(double tau) : tau_(tau) {}
  double update(double u, double dt);
  double value() const { return y_; }

 private:
  double tau_ = 0.0;  // [s]
  double y_ = 0.0;
  bool started_ = false;
};

// A time window [t_begin, t_end) [s] in which a sensor delivers nothing (cable, power, CAN
// node lost).
struct Outage {
  double t_begin = 0.0;  // [s]
  double t_end = 0.0;    // [s]
};
bool in_outage(const std::vector<Outage>& outages, double t);

// Sample instants t_k = phase + k/rate_hz [s] of a sensor. due(t) returns true once for each
// instant <= t not yet consumed, oldest first, so `while (clock.due(t)) {...}` yields every
// sample even when the simulation step is longer than the sensor period.
class RateClock {
 public:
  RateClock() = default;
  explicit RateClock(double rate_hz, double phase = 0.0) : period_(1.0 / rate_hz), phase_(phase) {}
  bool due(double t);
  double period() const { return period_; }
  // The instant the last successful due() consumed [s] (the sample's nominal time).
  double last_instant() const { return last_; }

 private:
  double period_ = 1.0;  // [s]
  double phase_ = 0.0;   // [s]
  double last_ = 0.0;    // [s]
  std::int64_t k_ = 0;   // index of the next instant (no accumulated rounding)
};

}  // namespace dozer::sim::sensors
