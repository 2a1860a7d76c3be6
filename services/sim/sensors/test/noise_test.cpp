#include "dozer/sim/sensors/noise.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace dozer::sim::sensors {
namespace {

struct Stats {
  double mean = 0.0;
  double std = 0.0;
};
Stats stats(const std::vector<double>& xs) {
  double s = 0.0;
  for (double x : xs) s += x;
  const double m = s / static_cast<double>(xs.size());
  double v = 0.0;
  for (double x : xs) v += (x - m) * (x - m);
  return {m, std::sqrt(v / static_cast<double>(xs.size() - 1))};
}

TEST(ScalarNoise, MeanIsBiasAndStdIsSigma) {
  Rng rng = make_rng(7, 1);
  ScalarNoise noise({.bias = 0.25, .bias_walk = 0.0, .sigma = 0.1});
  std::vector<double> xs;
  for (int i = 0; i < 20000; ++i) xs.push_back(noise.sample(rng, 0.01));
  const Stats s = stats(xs);
  // Standard error of the mean: 0.1/√20000 = 0.0007; of the std: 0.1/√40000 = 0.0005.
  EXPECT_NEAR(s.mean, 0.25, 0.003);
  EXPECT_NEAR(s.std, 0.1, 0.002);
}

TEST(ScalarNoise, BiasWalkSpreadGrowsWithSqrtTime) {
  // After T = 100 s a random walk of density 0.01 u/√s has spread 0.01·√100 = 0.1.
  std::vector<double> finals;
  for (int run = 0; run < 2000; ++run) {
    Rng rng = make_rng(11, static_cast<std::uint64_t>(run));
    ScalarNoise noise({.bias = 0.0, .bias_walk = 0.01, .sigma = 0.0});
    for (int k = 0; k < 100; ++k) noise.sample(rng, 1.0);
    finals.push_back(noise.bias());
  }
  const Stats s = stats(finals);
  EXPECT_NEAR(s.mean, 0.0, 0.01);
  EXPECT_NEAR(s.std, 0.1, 0.006);
}

TEST(ScalarNoise, SameSeedSameSequenceOtherStreamDiffers) {
  Rng a = make_rng(42, 3);
  Rng b = make_rng(42, 3);
  Rng c = make_rng(42, 4);
  ScalarNoise na({.sigma = 1.0});
  ScalarNoise nb({.sigma = 1.0});
  ScalarNoise nc({.sigma = 1.0});
  const double xa = na.sample(a, 0.1);
  EXPECT_EQ(xa, nb.sample(b, 0.1));
  EXPECT_NE(xa, nc.sample(c, 0.1));
}

TEST(GaussMarkov, StationaryStdAndCorrelation) {
  // φ = exp(-dt/τ) = exp(-0.1) = 0.905: lag-1 autocorrelation of the stationary process.
  Rng rng = make_rng(5, 0);
  GaussMarkov gm(1.0, 0.3);
  std::vector<double> xs;
  for (int i = 0; i < 200000; ++i) xs.push_back(gm.step(rng, 0.1));
  const Stats s = stats(xs);
  EXPECT_NEAR(s.std, 0.3, 0.01);
  double c = 0.0;
  for (std::size_t i = 1; i < xs.size(); ++i) c += (xs[i] - s.mean) * (xs[i - 1] - s.mean);
  c /= static_cast<double>(xs.size() - 1) * s.std * s.std;
  EXPECT_NEAR(c, std::exp(-0.1), 0.01);
}

TEST(Quantize, RoundsToNearestStep) {
  EXPECT_DOUBLE_EQ(quantize(0.26, 0.1), 0.30000000000000004);
  EXPECT_DOUBLE_EQ(quantize(-0.24, 0.1), -0.2);
  EXPECT_DOUBLE_EQ(quantize(0.123, 0.0), 0.123);
}

TEST(FirstOrderLag, StepResponseReaches63PercentAfterTau) {
  FirstOrderLag lag(0.2);
  lag.update(0.0, 0.001);  // settles at 0
  double y = 0.0;
  for (int i = 0; i < 200; ++i) y = lag.update(1.0, 0.001);  // 0.2 s
  EXPECT_NEAR(y, 1.0 - std::exp(-1.0), 1e-9);
}

TEST(Outage, HalfOpenWindows) {
  const std::vector<Outage> o{{1.0, 2.0}, {5.0, 5.5}};
  EXPECT_FALSE(in_outage(o, 0.99));
  EXPECT_TRUE(in_outage(o, 1.0));
  EXPECT_TRUE(in_outage(o, 1.99));
  EXPECT_FALSE(in_outage(o, 2.0));
  EXPECT_TRUE(in_outage(o, 5.2));
}

TEST(RateClock, YieldsEveryInstantEvenWithCoarseSteps) {
  RateClock clock(200.0);
  int n = 0;
  // 1 s in steps of 12 ms (longer than the 5 ms period): instants 0, 5, ..., 995 ms → 200.
  for (int k = 0; k * 12 <= 1000; ++k) {
    while (clock.due(k * 0.012)) ++n;
  }
  // The last step is t = 0.996 s, so instants 0 … 0.995 s count: 200 samples.
  EXPECT_EQ(n, 200);
  EXPECT_NEAR(clock.last_instant(), 0.995, 1e-12);
}

}  // namespace
TEST(StdNormal, SameNumbersAndDrawsAsAFreshStdNormalDistribution) {
  Rng a(12345), b(12345);
  for (int k = 0; k < 200000; ++k) {
    std::normal_distribution<double> n(0.0, 1.0);
    const double want = n(a);
    const double got = std_normal(b);
    ASSERT_EQ(std::bit_cast<std::uint64_t>(got), std::bit_cast<std::uint64_t>(want))
        << "draw " << k;
  }
  EXPECT_TRUE(a == b);  // the engines consumed the same draws
}

// The lidar's per-beam generator (counter_normal), 10⁶ draws of one key, counters 0 … 10⁶ − 1.
// Standard errors for N = 10⁶: mean 0.001, variance √2·10⁻³ = 0.0014, P(|x| > 2) = 0.0455 ±
// 0.0002, P(|x| > 3) = 0.0027 ± 0.00005; one-sided P(x > 4) = 3.17·10⁻⁵ (31.7 ± 5.6 draws).
TEST(CounterNormal, MeanVarianceAndTailsOfAStandardNormal) {
  constexpr int kN = 1000000;
  const std::uint64_t key = counter_bits(2026, 17);
  double s1 = 0.0, s2 = 0.0, s3 = 0.0, s4 = 0.0;
  int beyond2 = 0, beyond3 = 0, above4 = 0, below4 = 0;
  for (int k = 0; k < kN; ++k) {
    const double x = counter_normal(key, static_cast<std::uint64_t>(k));
    ASSERT_TRUE(std::isfinite(x)) << "counter " << k;
    s1 += x;
    s2 += x * x;
    s3 += x * x * x;
    s4 += x * x * x * x;
    beyond2 += std::abs(x) > 2.0;
    beyond3 += std::abs(x) > 3.0;
    above4 += x > 4.0;
    below4 += x < -4.0;
  }
  const double n = kN;
  EXPECT_NEAR(s1 / n, 0.0, 0.004);
  EXPECT_NEAR(s2 / n, 1.0, 0.006);
  EXPECT_NEAR(s3 / n, 0.0, 0.015);  // skewness, standard error √15/√N = 0.004
  EXPECT_NEAR(s4 / n, 3.0, 0.04);   // kurtosis, standard error √96/√N = 0.01
  EXPECT_NEAR(beyond2 / n, 0.0455003, 0.0008);
  EXPECT_NEAR(beyond3 / n, 0.0026998, 0.0002);
  // The ziggurat's tail beyond r = 3.654 on both sides.
  EXPECT_GE(above4, 10);
  EXPECT_LE(above4, 60);
  EXPECT_GE(below4, 10);
  EXPECT_LE(below4, 60);
}

// Kolmogorov–Smirnov against Φ on 2·10⁵ draws: the 1 % critical value is 1.63/√N = 0.0036.
TEST(CounterNormal, DistributionFunctionIsPhi) {
  constexpr int kN = 200000;
  std::vector<double> xs(kN);
  for (int k = 0; k < kN; ++k) xs[k] = counter_normal(99, static_cast<std::uint64_t>(k));
  std::sort(xs.begin(), xs.end());
  double d = 0.0;
  for (int k = 0; k < kN; ++k) {
    const double phi = 0.5 * std::erfc(-xs[k] / std::sqrt(2.0));
    const double below = k / static_cast<double>(kN), above = (k + 1) / static_cast<double>(kN);
    d = std::max({d, std::abs(phi - below), std::abs(phi - above)});
  }
  EXPECT_LT(d, 0.0036);
}

// A value depends on (key, counter) alone; neighbouring counters and keys are uncorrelated
// (standard error of a correlation over 10⁵ pairs: 0.003).
TEST(CounterNormal, PureFunctionOfKeyAndCounterWithUncorrelatedNeighbours) {
  EXPECT_EQ(std::bit_cast<std::uint64_t>(counter_normal(5, 1234)),
            std::bit_cast<std::uint64_t>(counter_normal(5, 1234)));
  EXPECT_NE(counter_normal(5, 1234), counter_normal(5, 1235));
  EXPECT_NE(counter_normal(5, 1234), counter_normal(6, 1234));
  constexpr int kN = 100000;
  double lag = 0.0, keys = 0.0;
  for (int k = 0; k < kN; ++k) {
    const auto c = static_cast<std::uint64_t>(k);
    lag += counter_normal(5, c) * counter_normal(5, c + 1);
    keys += counter_normal(5, c) * counter_normal(6, c);
  }
  EXPECT_NEAR(lag / kN, 0.0, 0.015);
  EXPECT_NEAR(keys / kN, 0.0, 0.015);
}

// Uniform on [0, 1): mean 1/2, variance 1/12 (standard errors 0.0003, 0.0002 for N = 10⁶).
TEST(CounterUniform, MeanAndVarianceOfTheUnitInterval) {
  constexpr int kN = 1000000;
  double s1 = 0.0, s2 = 0.0, lo = 1.0, hi = 0.0;
  for (int k = 0; k < kN; ++k) {
    const double u = counter_uniform(3, static_cast<std::uint64_t>(k));
    s1 += u;
    s2 += u * u;
    lo = std::min(lo, u);
    hi = std::max(hi, u);
  }
  EXPECT_NEAR(s1 / kN, 0.5, 0.0015);
  EXPECT_NEAR(s2 / kN - 0.25, 1.0 / 12.0, 0.001);
  EXPECT_GE(lo, 0.0);
  EXPECT_LT(hi, 1.0);
  EXPECT_LT(lo, 1e-4);
  EXPECT_GT(hi, 1.0 - 1e-4);
}

}  // namespace dozer::sim::sensors
