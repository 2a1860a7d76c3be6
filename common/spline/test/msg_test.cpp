#include "dozer/spline/msg.hpp"

#include <gtest/gtest.h>

#include <vector>

#include "dozer/spline/fit.hpp"

namespace dozer::spline {
namespace {

TEST(SplineMsg, RoundTripKeepsEveryCoefficient) {
  const std::vector<double> s{0.0, 0.5, 1.2, 2.0};
  const std::vector<double> z{1.0, 1.1, 0.9, 1.3};
  PiecewiseCubic a;
  ASSERT_EQ(fit(s, z, FitOptions{}, a), FitError::kNone);
  dozer_msgs::msg::NominalPath msg;
  to_msg(a, msg);
  ASSERT_EQ(msg.segments().size(), 3U);
  EXPECT_DOUBLE_EQ(msg.s_end(), 2.0);
  PiecewiseCubic b;
  ASSERT_TRUE(from_msg(msg, b));
  ASSERT_EQ(b.size(), a.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(b.segment(k).s0, a.segment(k).s0);
    EXPECT_EQ(b.segment(k).g0, a.segment(k).g0);
    EXPECT_EQ(b.segment(k).g1, a.segment(k).g1);
    EXPECT_EQ(b.segment(k).g2, a.segment(k).g2);
    EXPECT_EQ(b.segment(k).g3, a.segment(k).g3);
  }
}

TEST(SplineMsg, RejectsEmptyAndUnorderedSegments) {
  dozer_msgs::msg::NominalPath msg;
  PiecewiseCubic c;
  EXPECT_FALSE(from_msg(msg, c));
  msg.segments().resize(2);
  msg.segments()[0].s0(1.0);
  msg.segments()[1].s0(0.5);  // knots must increase
  msg.s_end(2.0);
  EXPECT_FALSE(from_msg(msg, c));
  EXPECT_TRUE(c.empty());
}

}  // namespace
}  // namespace dozer::spline
