#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "dozer/spline/fit.hpp"
#include "dozer/spline/piecewise_cubic.hpp"

namespace dozer::spline {
namespace {

// z(s) = 0.5 + 0.1 s - 0.03 s^2 + 0.004 s^3
double cubic(double s) { return 0.5 + 0.1 * s - 0.03 * s * s + 0.004 * s * s * s; }
double cubic_d(double s) { return 0.1 - 0.06 * s + 0.012 * s * s; }
double cubic_dd(double s) { return -0.06 + 0.024 * s; }

TEST(PiecewiseCubic, EvaluatesOneSegmentByHand) {
  // g = (1, 2, 3, 4) from s0 = 1: at s = 1.5, d = 0.5: z = 1 + 1 + 0.75 + 0.5 = 3.25,
  // dz/ds = 2 + 3 + 3 = 8, d2z/ds2 = 6 + 12 = 18.
  const Segment g{1.0, 1.0, 2.0, 3.0, 4.0};
  PiecewiseCubic c;
  ASSERT_TRUE(c.assign(&g, 1, 2.0));
  const Sample x = c.evaluate(1.5);
  EXPECT_DOUBLE_EQ(x.z, 3.25);
  EXPECT_DOUBLE_EQ(x.dzds, 8.0);
  EXPECT_DOUBLE_EQ(x.d2zds2, 18.0);
  EXPECT_FALSE(x.extrapolated);
}

TEST(PiecewiseCubic, ExtendsLinearlyOutsideItsRange) {
  const Segment g{1.0, 1.0, 2.0, 3.0, 4.0};
  PiecewiseCubic c;
  ASSERT_TRUE(c.assign(&g, 1, 2.0));
  // before: z = 1 + 2 (s - 1)
  const Sample before = c.evaluate(0.0);
  EXPECT_DOUBLE_EQ(before.z, -1.0);
  EXPECT_DOUBLE_EQ(before.dzds, 2.0);
  EXPECT_DOUBLE_EQ(before.d2zds2, 0.0);
  EXPECT_TRUE(before.extrapolated);
  // at s_end = 2 (d = 1): z = 10, dz/ds = 2 + 6 + 12 = 20; at s = 3: z = 30
  const Sample after = c.evaluate(3.0);
  EXPECT_DOUBLE_EQ(after.z, 30.0);
  EXPECT_DOUBLE_EQ(after.dzds, 20.0);
  EXPECT_TRUE(after.extrapolated);
}

TEST(PiecewiseCubic, RejectsBadSegments) {
  PiecewiseCubic c;
  const Segment two[2] = {{0.0, 0, 0, 0, 0}, {0.0, 0, 0, 0, 0}};
  EXPECT_FALSE(c.assign(two, 2, 1.0));  // knots equal
  const Segment one{0.0, std::nan(""), 0, 0, 0};
  EXPECT_FALSE(c.assign(&one, 1, 1.0));
  const Segment ok{0.0, 0, 0, 0, 0};
  EXPECT_FALSE(c.assign(&ok, 1, 0.0));  // s_end must lie past the last knot
  EXPECT_TRUE(c.empty());
  EXPECT_TRUE(c.evaluate(0.5).extrapolated);
}

TEST(Fit, ClampedNotAKnotReproducesACubicExactly) {
  std::vector<double> s;
  std::vector<double> z;
  for (double x = 0.0; x <= 8.0 + 1e-9; x += 0.4) {
    s.push_back(x);
    z.push_back(cubic(x));
  }
  FitOptions o;
  o.start = StartCondition::kClamped;
  o.start_z = cubic(0.0);
  o.start_dzds = cubic_d(0.0);
  o.end = EndCondition::kNotAKnot;
  PiecewiseCubic c;
  ASSERT_EQ(fit(s, z, o, c), FitError::kNone);
  EXPECT_EQ(c.size(), s.size() - 1);
  for (double x = 0.0; x <= 8.0; x += 0.037) {
    const Sample v = c.evaluate(x);
    EXPECT_NEAR(v.z, cubic(x), 1e-12) << x;
    EXPECT_NEAR(v.dzds, cubic_d(x), 1e-11) << x;
    EXPECT_NEAR(v.d2zds2, cubic_dd(x), 1e-10) << x;
  }
}

TEST(Fit, NaturalSplineReproducesAStraightLine) {
  const std::vector<double> s{0.0, 0.3, 1.0, 1.1, 2.5};
  std::vector<double> z;
  for (double x : s) z.push_back(2.0 - 0.25 * x);
  PiecewiseCubic c;
  ASSERT_EQ(fit(s, z, FitOptions{}, c), FitError::kNone);
  for (double x = 0.0; x <= 2.5; x += 0.05) {
    EXPECT_NEAR(c.evaluate(x).z, 2.0 - 0.25 * x, 1e-14);
    EXPECT_NEAR(c.evaluate(x).dzds, -0.25, 1e-13);
  }
}

TEST(Fit, InterpolatesItsPointsAndIsC2AtKnots) {
  const std::vector<double> s{0.0, 0.2, 0.4, 0.6, 0.8, 1.0, 1.4};
  const std::vector<double> z{0.00, 0.03, -0.02, 0.05, 0.04, 0.01, 0.06};
  PiecewiseCubic c;
  ASSERT_EQ(fit(s, z, FitOptions{}, c), FitError::kNone);
  for (std::size_t i = 0; i < s.size(); ++i) EXPECT_NEAR(c.evaluate(s[i]).z, z[i], 1e-14);
  for (std::size_t i = 1; i + 1 < s.size(); ++i) {
    const Sample l = c.evaluate(s[i] - 1e-9);
    const Sample r = c.evaluate(s[i] + 1e-9);
    EXPECT_NEAR(l.z, r.z, 1e-9);
    EXPECT_NEAR(l.dzds, r.dzds, 1e-7);
    EXPECT_NEAR(l.d2zds2, r.d2zds2, 1e-6);
  }
  EXPECT_NEAR(c.evaluate(0.0).d2zds2, 0.0, 1e-12);   // natural start
  EXPECT_NEAR(c.evaluate(1.4).d2zds2, 0.0, 1e-12);   // natural end
}

TEST(Fit, DerivativesMatchFiniteDifferences) {
  const std::vector<double> s{0.0, 0.5, 1.0, 1.5, 2.0, 3.0};
  const std::vector<double> z{0.1, 0.3, 0.2, 0.25, 0.0, 0.4};
  FitOptions o;
  o.start = StartCondition::kClamped;
  o.start_z = 0.1;
  o.start_dzds = -0.2;
  PiecewiseCubic c;
  ASSERT_EQ(fit(s, z, o, c), FitError::kNone);
  const double h = 1e-6;
  for (double x = 0.013; x < 3.0; x += 0.071) {
    const double fd1 = (c.evaluate(x + h).z - c.evaluate(x - h).z) / (2 * h);
    const double fd2 = (c.evaluate(x + h).dzds - c.evaluate(x - h).dzds) / (2 * h);
    EXPECT_NEAR(c.evaluate(x).dzds, fd1, 1e-7) << x;
    EXPECT_NEAR(c.evaluate(x).d2zds2, fd2, 1e-6) << x;
  }
}

TEST(Fit, SuccessivePathsAreC1AtTheJunction) {
  // Path 1 over 0..4 m; the machine advances 1.3 m and path 2 starts there, clamped to path
  // 1's elevation and gradient, fitted to different (newer) map samples.
  std::vector<double> s1;
  std::vector<double> z1;
  for (int i = 0; i <= 20; ++i) {
    s1.push_back(0.2 * i);
    z1.push_back(0.05 * std::sin(1.3 * s1.back()));
  }
  PiecewiseCubic p1;
  ASSERT_EQ(fit(s1, z1, FitOptions{}, p1), FitError::kNone);
  const double advance = 1.3;
  const Sample join = p1.evaluate(advance);
  std::vector<double> s2;
  std::vector<double> z2;
  for (int i = 0; i <= 20; ++i) {
    s2.push_back(0.2 * i);
    z2.push_back(0.05 * std::sin(1.3 * (s2.back() + advance)) + 0.01);  // map moved by 1 cm
  }
  FitOptions o;
  o.start = StartCondition::kClamped;
  o.start_z = join.z;
  o.start_dzds = join.dzds;
  PiecewiseCubic p2;
  ASSERT_EQ(fit(s2, z2, o, p2), FitError::kNone);
  const Sample start = p2.evaluate(0.0);
  EXPECT_NEAR(start.z, join.z, 1e-14);
  EXPECT_NEAR(start.dzds, join.dzds, 1e-12);
  EXPECT_FALSE(start.extrapolated);
}

TEST(Fit, ReportsBadInput) {
  PiecewiseCubic c;
  const std::vector<double> one{0.0};
  EXPECT_EQ(fit(one, one, FitOptions{}, c), FitError::kTooFewPoints);
  const std::vector<double> s{0.0, 1.0, 1.0};
  const std::vector<double> z{0.0, 1.0, 2.0};
  EXPECT_EQ(fit(s, z, FitOptions{}, c), FitError::kNotIncreasing);
  const std::vector<double> z2{0.0, 1.0};
  EXPECT_EQ(fit(s, z2, FitOptions{}, c), FitError::kSizeMismatch);
  const std::vector<double> sn{0.0, 1.0, 2.0};
  const std::vector<double> zn{0.0, std::nan(""), 2.0};
  EXPECT_EQ(fit(sn, zn, FitOptions{}, c), FitError::kNotFinite);
  std::vector<double> many(PiecewiseCubic::kMaxSegments + 2);
  for (std::size_t i = 0; i < many.size(); ++i) many[i] = static_cast<double>(i);
  EXPECT_EQ(fit(many, many, FitOptions{}, c), FitError::kTooManyPoints);
  EXPECT_TRUE(c.empty());
  EXPECT_EQ(to_string(FitError::kNotIncreasing), "s not strictly increasing");
}

}  // namespace
}  // namespace dozer::spline
