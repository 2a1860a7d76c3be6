#include "dozer/geometry/worksite_frame.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

namespace dozer::geometry {
namespace {

TEST(WorksiteFrame, OriginIsZeroAndAxesAreEastNorthUp) {
  const GeodeticOrigin o;
  const WorksiteFrame frame(o);
  EXPECT_LT(frame.to_I(o.lat_deg, o.lon_deg, o.h).norm(), 1e-9);
  // WGS84 at 61.4981° N: meridian radius of curvature M = a(1−e²)/(1−e² sin²φ)^1.5 = 6 384 890 m,
  // prime vertical N = a/√(1−e² sin²φ) = 6 394 689 m. 0.001° north ≈ M·π/180·0.001 = 111.437 m,
  // 0.001° east ≈ N cos φ · π/180 · 0.001 = 53.258 m (within a few mm of the tangent plane).
  const Eigen::Vector3d n = frame.to_I(o.lat_deg + 0.001, o.lon_deg, o.h);
  EXPECT_NEAR(n.y(), 111.437, 0.005);
  EXPECT_NEAR(n.x(), 0.0, 1e-6);
  const Eigen::Vector3d e = frame.to_I(o.lat_deg, o.lon_deg + 0.001, o.h);
  EXPECT_NEAR(e.x(), 53.258, 0.005);
  EXPECT_NEAR(e.y(), 0.0, 0.01);
  // Up is the ellipsoid normal: 10 m higher at the origin is z = 10.
  EXPECT_TRUE(
      frame.to_I(o.lat_deg, o.lon_deg, o.h + 10.0).isApprox(Eigen::Vector3d(0, 0, 10), 1e-9));
  // The tangent plane drops below the ellipsoid: 1 km east, a point at h = origin h lies
  // ≈ d²/(2R) = 1000²/(2·6.3947e6) ≈ 0.078 m below the plane.
  const Eigen::Vector3d far = frame.to_I(o.lat_deg, o.lon_deg + 1000.0 / 53.258 * 0.001, o.h);
  EXPECT_NEAR(far.z(), -0.078, 0.002);
}

TEST(WorksiteFrame, RoundTripsOverAWorksite) {
  const WorksiteFrame frame(GeodeticOrigin{-33.9, 151.2, 40.0});
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> horizontal(-2000.0, 2000.0);
  std::uniform_real_distribution<double> vertical(-50.0, 50.0);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d p_I(horizontal(rng), horizontal(rng), vertical(rng));
    const Eigen::Vector3d llh = frame.to_geodetic(p_I);
    EXPECT_LT((frame.to_I(llh.x(), llh.y(), llh.z()) - p_I).norm(), 1e-8) << i;
  }
}

TEST(WorksiteFrame, CopiesConvertAlike) {
  const WorksiteFrame a(GeodeticOrigin{60.0, 25.0, 0.0});
  WorksiteFrame b;
  b = a;
  const WorksiteFrame c(b);
  EXPECT_EQ(c.origin(), a.origin());
  EXPECT_EQ(c.to_I(60.001, 25.001, 3.0), a.to_I(60.001, 25.001, 3.0));
}

TEST(WorksiteFrame, RejectsAnImpossibleOrigin) {
  try {
    WorksiteFrame f(GeodeticOrigin{91.0, 0.0, 0.0});
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "origin.lat_deg = 91: must be in [-90, 90]");
  }
  EXPECT_THROW(WorksiteFrame(GeodeticOrigin{0.0, 181.0, 0.0}), std::invalid_argument);
  EXPECT_THROW(WorksiteFrame(GeodeticOrigin{0.0, 0.0, std::nan("")}), std::invalid_argument);
}

}  // namespace
}  // namespace dozer::geometry
