#include "dozer/mapping/machine_model.hpp"

#include <gtest/gtest.h>

#include <numbers>

namespace dozer::mapping {
namespace {

TEST(MachineModel, MapperTakesTheLidarMountAndSelfFilterOfTheMachine) {
  machine::MachineDescription m;
  m.mounts.lidar.p_VS_V = {1.0, 0.1, 1.5};
  m.mounts.lidar.rpy_VS = {0.0, 0.5 * std::numbers::pi, 0.0};  // looking straight down
  m.self_filter.boxes_V = {{{-1, -1, -1}, {1, 1, 1}}, {{2, -1, 0}, {3, 1, 1}}};
  m.self_filter.boxes_E.clear();
  MappingParams p;
  p.filter.range_max = 20.0;  // tuning is left alone
  apply(m, p);
  EXPECT_EQ(p.mount.p_VS_V, Eigen::Vector3d(1.0, 0.1, 1.5));
  // A return 2 m along x_s is 2 m below the sensor in V.
  EXPECT_TRUE((p.mount.X_VS() * Eigen::Vector3d(2.0, 0.0, 0.0))
                  .isApprox(Eigen::Vector3d(1.0, 0.1, -0.5), 1e-12));
  ASSERT_EQ(p.filter.boxes_V.size(), 2U);
  EXPECT_EQ(p.filter.boxes_V[1].min, Eigen::Vector3d(2, -1, 0));
  EXPECT_TRUE(p.filter.boxes_V[0].contains(Eigen::Vector3d::Zero()));
  EXPECT_TRUE(p.filter.boxes_E.empty());
  EXPECT_EQ(p.filter.range_max, 20.0);
  EXPECT_EQ(validate(p), "");
}

TEST(MachineModel, DefaultMountIsTheShippedMachine) {
  // MappingParams{} (unit tests) has the dh13k lidar mount; the boxes only come with apply().
  EXPECT_EQ(MappingParams{}.mount.p_VS_V, machine::LidarMount{}.p_VS_V);
  EXPECT_EQ(MappingParams{}.mount.rpy_VS, machine::LidarMount{}.rpy_VS);
  MappingParams p;
  apply(machine::MachineDescription{}, p);
  ASSERT_EQ(p.filter.boxes_E.size(), 1U);
  EXPECT_EQ(p.filter.boxes_E[0].max, Eigen::Vector3d(2.0, 1.9, 2.8));
}

}  // namespace
}  // namespace dozer::mapping
