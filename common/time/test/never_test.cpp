#include "dozer/time/never.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace dozer {
namespace {

TEST(Never, IsBeforeEveryStampAndNeverWinsTheNewest) {
  for (double t : {-1e300, -1e9, 0.0, 1.7e9, 1e300}) {
    EXPECT_LT(kNever, t);
    EXPECT_EQ(std::max(kNever, t), t);
    EXPECT_NE(kNever, t);  // a first real stamp is always "changed since"
  }
  EXPECT_EQ(kNever, kNever);  // ... and no stamp yet is not a change
}

TEST(Never, ItsAgeIsOlderThanAnyLimitOnAnyClock) {
  const double timeout = 0.05;  // [s]
  for (double t : {0.0, 5.0, 1.7e9, -1e9}) {
    EXPECT_TRUE(age(t, kNever) > timeout) << "t = " << t;
    EXPECT_FALSE(age(t, kNever) <= timeout) << "t = " << t;
  }
  // The trap age() avoids: kNever − kNever is NaN, and NaN > timeout is false ("fresh").
  EXPECT_TRUE(std::isnan(kNever - kNever));
  EXPECT_FALSE((kNever - kNever) > timeout);
  EXPECT_TRUE(age(kNever, kNever) > timeout);
}

TEST(Never, AgeOfARealStampIsTheDifference) {
  EXPECT_DOUBLE_EQ(age(10.25, 10.0), 0.25);
  EXPECT_DOUBLE_EQ(age(10.0, 10.25), -0.25);  // a stamp from the future is not hidden
}

}  // namespace
}  // namespace dozer
