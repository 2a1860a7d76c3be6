#include "dozer/sim/sensors/raycast.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace dozer::sim::sensors {
namespace {

const Eigen::Vector3d kO = Eigen::Vector3d::Zero();
const Eigen::Vector3d kX = Eigen::Vector3d::UnitX();

TEST(RayQuad, HitsInsideMissesOutside) {
  // A 2 m × 2 m plate in the plane x = 5, centred on the x axis.
  const Quad q{{5.0, -1.0, -1.0}, {0.0, 2.0, 0.0}, {0.0, 0.0, 2.0}};
  const auto h = intersect(q, kO, kX);
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->t, 5.0, 1e-12);
  EXPECT_NEAR(std::abs(h->n.x()), 1.0, 1e-12);
  EXPECT_FALSE(intersect(q, Eigen::Vector3d(0, 1.01, 0), kX));
  EXPECT_FALSE(intersect(q, kO, -kX));            // behind the origin
  EXPECT_FALSE(intersect(q, kO, kX, 5.5));        // nearer than t_min
  // Oblique: towards (5, 0.5, 0.5) the distance is √(25 + 0.5) = 5.0498.
  const Eigen::Vector3d d = Eigen::Vector3d(5, 0.5, 0.5).normalized();
  EXPECT_NEAR(intersect(q, kO, d)->t, std::sqrt(25.5), 1e-12);
  const Quad empty{{5.0, 0.0, 0.0}, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  EXPECT_FALSE(intersect(empty, kO, kX));
}

TEST(RayCapsule, SideAndCapHits) {
  // Vertical capsule at x = 5 from z = -1 to 1, radius 0.5.
  const Capsule c{{5.0, 0.0, -1.0}, {5.0, 0.0, 1.0}, 0.5};
  const auto side = intersect(c, kO, kX);
  ASSERT_TRUE(side);
  EXPECT_NEAR(side->t, 4.5, 1e-12);
  EXPECT_NEAR(side->n.x(), -1.0, 1e-12);
  // At z = 1.3 only the top hemisphere: t = 5 − √(0.5² − 0.3²) = 4.6.
  const auto cap = intersect(c, Eigen::Vector3d(0, 0, 1.3), kX);
  ASSERT_TRUE(cap);
  EXPECT_NEAR(cap->t, 4.6, 1e-12);
  EXPECT_FALSE(intersect(c, Eigen::Vector3d(0, 0, 1.6), kX));
  EXPECT_FALSE(intersect(c, Eigen::Vector3d(0, 0.6, 0), kX));
  // Along the axis from below: enters the bottom cap at z = -1.5.
  EXPECT_NEAR(intersect(c, Eigen::Vector3d(5, 0, -4), Eigen::Vector3d::UnitZ())->t, 2.5, 1e-12);
}

TEST(RayBox, EntryAndExit) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(10, 0, 0);
  X.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()).toRotationMatrix();  // roll only
  const auto iv = intersect_box(X, Eigen::Vector3d(1, 2, 3), kO, kX);
  ASSERT_TRUE(iv);
  EXPECT_NEAR(iv->t0, 9.0, 1e-12);
  EXPECT_NEAR(iv->t1, 11.0, 1e-12);
  EXPECT_FALSE(intersect_box(X, Eigen::Vector3d(1, 2, 3), kO, -kX));
  // From inside: entry clamps to 0.
  EXPECT_NEAR(intersect_box(X, Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(10, 0, 0), kX)->t0, 0.0, 1e-12);
}

}  // namespace
}  // namespace dozer::sim::sensors
