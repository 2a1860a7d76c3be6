// The rasterised design and its lookup: exact on planes, the stated bound at a crease, NaN
// outside, the highest face where faces overlap, the size limit, and no allocation in at().
#include "dozer/design/grid.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "dozer/rt/alloc_hook.hpp"

namespace dozer::design {
namespace {

// z = 100 + 0.1 x − 0.05 y over [0, 20] × [0, 10] as two faces.
Tin sloped_square() {
  Tin t;
  t.name = "square";
  auto z = [](double x, double y) { return 100.0 + 0.1 * x - 0.05 * y; };
  t.p_I = {{0, 0, z(0, 0)}, {20, 0, z(20, 0)}, {20, 10, z(20, 10)}, {0, 10, z(0, 10)}};
  t.faces = {{0, 1, 2}, {0, 2, 3}};
  return t;
}

TEST(DesignGrid, PlaneIsExactWithItsGradient) {
  DesignGrid g;
  g.build(sloped_square(), {0.25, 1u << 20}, 7);
  EXPECT_EQ(g.id(), 7u);
  EXPECT_EQ(g.faces_skipped(), 0u);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> ux(0.0, 20.0), uy(0.0, 10.0);
  for (int k = 0; k < 1000; ++k) {
    const double x = ux(rng), y = uy(rng);
    const DesignSample s = g.at(x, y);
    ASSERT_TRUE(s.valid) << x << " " << y;
    EXPECT_NEAR(s.z, 100.0 + 0.1 * x - 0.05 * y, 1e-4);  // float nodes: ~10 µm at 100 m
    EXPECT_NEAR(s.dz_dx, 0.1, 1e-6);
    EXPECT_NEAR(s.dz_dy, -0.05, 1e-6);
  }
}

TEST(DesignGrid, OutsideTheTinIsNotValid) {
  Tin t = sloped_square();
  t.faces.pop_back();  // only the triangle below the diagonal y = x / 2
  DesignGrid g;
  g.build(t, {0.25, 1u << 20}, 1);
  EXPECT_TRUE(g.at(15.0, 2.0).valid);
  EXPECT_FALSE(g.at(2.0, 8.0).valid);    // above the diagonal: no face
  EXPECT_FALSE(g.at(-1.0, 0.5).valid);   // off the grid
  EXPECT_FALSE(g.at(25.0, 0.5).valid);
  EXPECT_FALSE(g.at(std::nan(""), 1.0).valid);
  EXPECT_FALSE(DesignGrid().at(1.0, 1.0).valid);  // no design
}

TEST(DesignGrid, CreaseErrorWithinAQuarterOfTheGradientStepTimesTheResolution) {
  // A ridge along x = 5.1 (off the nodes): z = 10 + 0.2 (x − 5.1) for x < 5.1, 10 − 0.3 (x − 5.1)
  // beyond; Δg = 0.5, so the bilinear value may be up to 0.5 · 0.25 / 4 = 0.031 m below the ridge.
  Tin t;
  t.name = "ridge";
  t.p_I = {{0, 0, 10 - 0.2 * 5.1}, {5.1, 0, 10}, {10, 0, 10 - 0.3 * 4.9},
           {0, 5, 10 - 0.2 * 5.1}, {5.1, 5, 10}, {10, 5, 10 - 0.3 * 4.9}};
  t.faces = {{0, 1, 4}, {0, 4, 3}, {1, 2, 5}, {1, 5, 4}};
  DesignGrid g;
  g.build(t, {0.25, 1u << 20}, 1);
  double worst = 0.0;
  for (double x = 0.3; x < 9.7; x += 0.01) {
    const DesignSample s = g.at(x, 2.5);
    ASSERT_TRUE(s.valid);
    const double exact = x < 5.1 ? 10 + 0.2 * (x - 5.1) : 10 - 0.3 * (x - 5.1);
    worst = std::max(worst, exact - s.z);
    EXPECT_GE(s.z, exact - 0.5 * 0.25 / 4 - 1e-4);
  }
  EXPECT_GT(worst, 0.01);  // the crease is felt (the test could fail)
}

TEST(DesignGrid, OverlappingFacesTakeTheHighest) {
  Tin t;
  t.name = "fold";
  t.p_I = {{0, 0, 1}, {10, 0, 1}, {0, 10, 1}, {0, 0, 2}, {10, 0, 2}, {0, 10, 2}};
  t.faces = {{3, 4, 5}, {0, 1, 2}};  // the high one first: the low one must not overwrite it
  DesignGrid g;
  g.build(t, {0.5, 1u << 20}, 1);
  EXPECT_NEAR(g.at(2.0, 2.0).z, 2.0, 1e-6);
}

TEST(DesignGrid, TooManyNodesIsRefusedNamingTheSize) {
  DesignGrid g;
  try {
    g.build(sloped_square(), {0.01, 10000}, 1);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_nodes 10000"), std::string::npos) << e.what();
  }
  EXPECT_THROW(g.build(sloped_square(), {0.0, 10000}, 1), std::invalid_argument);
}

TEST(DesignGrid, LookupAllocatesNothing) {
  DesignGrid g;
  g.build(sloped_square(), {0.25, 1u << 20}, 1);
  const auto before = rt::allocation_count();
  double sum = 0.0;
  for (int k = 0; k < 10000; ++k) sum += g.at(0.001 * k, 0.0005 * k).z;
  EXPECT_EQ(rt::allocation_count() - before, 0u);
  EXPECT_GT(sum, 0.0);
}

TEST(Tin, ValidateNamesTheBadElement) {
  Tin t = sloped_square();
  t.faces[1] = {0, 2, 9};
  try {
    validate(t);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("face 1 = (0 2 9): index 9 >= 4 vertices"), std::string::npos)
        << e.what();
  }
  t = sloped_square();
  t.p_I[2].y() = std::nan("");
  EXPECT_THROW(validate(t), std::invalid_argument);
  EXPECT_EQ(content_id(sloped_square()), content_id(sloped_square()));
  t = sloped_square();
  t.p_I[0].z() += 0.001;
  EXPECT_NE(content_id(t), content_id(sloped_square()));
}

}  // namespace
}  // namespace dozer::design
