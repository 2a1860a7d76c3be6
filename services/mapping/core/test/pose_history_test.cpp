// PoseHistory: a non-finite sample never becomes the newest (it would freeze the history: NaN
// compares false, so every later sample would count as "not newer"), and at() does not
// interpolate across a gap longer than max_gap.
#include "dozer/mapping/pose_history.hpp"

#include <gtest/gtest.h>

#include <limits>

namespace dozer::mapping {
namespace {

VehicleSample at_x(double t, double x) {
  VehicleSample s;
  s.t = t;
  s.p_IV_I = {x, 0.0, 0.0};
  s.p_IE_I = {x + 4.0, 0.0, 0.0};
  return s;
}

TEST(PoseHistory, ANonFiniteSampleIsRefusedAndDoesNotFreezeTheHistory) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  for (int field = 0; field < 4; ++field) {
    PoseHistory h;
    ASSERT_TRUE(h.push(at_x(1.0, 1.0)));
    VehicleSample bad = at_x(1.01, 1.01);
    if (field == 0) bad.t = kNaN;
    if (field == 1) bad.p_IV_I.y() = kNaN;
    if (field == 2) bad.q_IV.coeffs()[0] = std::numeric_limits<double>::infinity();
    if (field == 3) bad.pose_covariance(0, 0) = kNaN;
    EXPECT_FALSE(h.push(bad)) << "field " << field;
    // Genuine samples keep coming in and are used.
    for (int i = 1; i <= 10; ++i) EXPECT_TRUE(h.push(at_x(1.0 + 0.01 * i, 1.0 + 0.01 * i))) << field << " " << i;
    ASSERT_TRUE(h.newest_t());
    EXPECT_DOUBLE_EQ(*h.newest_t(), 1.1) << field;
    const auto s = h.at(1.055);
    ASSERT_TRUE(s) << field;
    EXPECT_NEAR(s->p_IV_I.x(), 1.055, 1e-12) << field;
  }
  // A NaN first sample (empty history) is refused too.
  PoseHistory h;
  VehicleSample first = at_x(kNaN, 0.0);
  EXPECT_FALSE(h.push(first));
  EXPECT_TRUE(h.push(at_x(2.0, 0.0)));
  EXPECT_TRUE(h.push(at_x(2.01, 0.0)));
  EXPECT_EQ(h.size(), 2U);
}

TEST(PoseHistory, NoInterpolationAcrossAGapLongerThanMaxGap) {
  PoseHistory h;
  h.set_max_gap(0.25);
  for (int i = 0; i <= 10; ++i) h.push(at_x(0.01 * i, 0.01 * i));
  h.push(at_x(1.10, 1.10));  // 1 s without an accepted state
  h.push(at_x(1.11, 1.11));
  EXPECT_TRUE(h.at(0.055));
  EXPECT_FALSE(h.at(0.6)) << "interpolated across a 1 s gap";
  EXPECT_TRUE(h.at(1.105));
  PoseHistory unbounded;  // default: no bound (what the in-process tests assume)
  unbounded.push(at_x(0.0, 0.0));
  unbounded.push(at_x(1.0, 1.0));
  EXPECT_TRUE(unbounded.at(0.5));
}

}  // namespace
}  // namespace dozer::mapping
