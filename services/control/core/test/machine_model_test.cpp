#include "dozer/control/machine_model.hpp"

#include <gtest/gtest.h>

#include "dozer/machine/machine_config.hpp"

namespace dozer::control {
namespace {

TEST(MachineModel, ApplyCopiesEveryMachineValue) {
  machine::MachineDescription m;
  m.hst = {38.0, 0.9, 100e-6, 0.9, 0.03, 45e6};
  m.track.wheel_radius = 0.35;
  m.track.gauge = 2.0;
  m.track.contact_centre_x_V = -0.4;
  m.track.ground_z_V = -1.7;
  m.body.mass = 14000.0;
  m.mounts.gnss.p_VA_V = {-0.9, 0.4, 2.1};
  m.mounts.gnss.baseline_V = {0.0, 1.0, 0.0};
  m.linkage.r_PE = {2.9, -0.45};
  m.linkage.beta_min = -0.2;
  m.linkage.beta_max = 0.4;
  m.valve.deadband = 0.12;
  m.valve.lag = 0.1;
  const ControlParams p = params_for(m);
  EXPECT_EQ(p.drive.gear_ratio, 38.0);
  EXPECT_EQ(p.drive.relative_displacement, 0.9);
  EXPECT_EQ(p.drive.max_displacement, 100e-6);
  EXPECT_EQ(p.drive.hydromech_efficiency, 0.9);
  EXPECT_EQ(p.drive.wheel_radius, 0.35);
  EXPECT_EQ(p.drive.gauge, 2.0);
  EXPECT_EQ(p.drive.r_VT_V, Eigen::Vector3d(-0.4, 0.0, -1.7));
  EXPECT_EQ(p.drive.mass, 14000.0);
  EXPECT_EQ(p.localization.r_VA_V, Eigen::Vector3d(-0.9, 0.4, 2.1));
  EXPECT_EQ(p.localization.baseline_V, Eigen::Vector3d(0.0, 1.0, 0.0));
  EXPECT_EQ(p.localization.r_VN_V, Eigen::Vector3d(-0.4, 0.0, -1.7));
  EXPECT_EQ(p.linkage.r_PE, Eigen::Vector2d(2.9, -0.45));
  EXPECT_EQ(p.valve.deadband, 0.12);
  EXPECT_EQ(p.valve.lag, 0.1);
  // The mode logic checks β against the machine's joint limits.
  EXPECT_EQ(p.modes.beta_min, -0.2);
  EXPECT_EQ(p.modes.beta_max, 0.4);
  // Tuning is left alone.
  EXPECT_EQ(p.blade.k_f, ControlParams{}.blade.k_f);
}

TEST(MachineModel, DefaultsAreTheShippedMachine) {
  // ControlParams{} (unit tests) is the controller of config/machine/dh13k.yaml.
  const auto m =
      machine::load_machine(std::string(DOZER_SOURCE_DIR) + "/config/machine/dh13k.yaml");
  const ControlParams shipped = params_for(m);
  const ControlParams defaults;
  EXPECT_EQ(config::to_yaml(static_cast<const machine::Linkage&>(shipped.linkage)),
            config::to_yaml(static_cast<const machine::Linkage&>(defaults.linkage)));
  EXPECT_EQ(config::to_yaml(shipped.valve), config::to_yaml(defaults.valve));
  EXPECT_EQ(shipped.drive.gear_ratio, defaults.drive.gear_ratio);
  EXPECT_EQ(shipped.drive.max_displacement, defaults.drive.max_displacement);
  EXPECT_EQ(shipped.drive.wheel_radius, defaults.drive.wheel_radius);
  EXPECT_EQ(shipped.drive.mass, defaults.drive.mass);
  EXPECT_EQ(shipped.drive.r_VT_V, defaults.drive.r_VT_V);
  EXPECT_EQ(shipped.localization.r_VA_V, defaults.localization.r_VA_V);
}

TEST(MachineModel, OverrideChangesTheControllersModelOnly) {
  machine::Override o;
  o.node = YAML::Load("linkage: {r_PE: [2.9, -0.4]}");
  o.source = "study";
  const machine::MachineDescription plant;
  const ControlParams p = params_for(machine::with_override(plant, o));
  EXPECT_EQ(p.linkage.r_PE, Eigen::Vector2d(2.9, -0.4));
  EXPECT_EQ(plant.linkage.r_PE, Eigen::Vector2d(2.95, -0.4));
  EXPECT_EQ(p.linkage.p_VP, plant.linkage.p_VP);
}

}  // namespace
}  // namespace dozer::control
