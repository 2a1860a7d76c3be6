#include "dozer/machine/machine_config.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "dozer/config/eigen.hpp"

namespace dozer::machine {
namespace {

const std::filesystem::path kRoot = DOZER_SOURCE_DIR;

std::string message_of(const std::string& yaml) {
  try {
    validate(config::load_string<MachineDescription>(yaml, "m.yaml"));
  } catch (const std::exception& e) {
    return e.what();
  }
  return "no error";
}

std::filesystem::path write_temp(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() / name;
  std::ofstream(p) << text;
  return p;
}

TEST(MachineConfig, ShippedFileIsTheDefaults) {
  // The struct defaults and config/machine/dh13k.yaml are one description: every key of the
  // file equals its default, so a unit test's MachineDescription{} is the shipped machine.
  const MachineDescription m = load_machine(kRoot / "config/machine/dh13k.yaml");
  EXPECT_EQ(config::to_yaml(m), config::to_yaml(MachineDescription{}));
  EXPECT_EQ(m.name, "dh13k");
  EXPECT_EQ(m.linkage.r_PE, Eigen::Vector2d(2.95, -0.4));
  EXPECT_EQ(m.mounts.gnss.p_VA_V, Eigen::Vector3d(-1.0, 0.5, 2.2));
  EXPECT_EQ(m.origin.lat_deg, 61.4981);
  ASSERT_EQ(m.self_filter.boxes_E.size(), 1U);
  EXPECT_EQ(m.self_filter.boxes_E[0].max.z(), 2.8);
}

TEST(MachineConfig, LidarMountPoseIsPositionThenZyx) {
  // Pitched 25° down: the beam along x_s goes forward and down in V.
  const Eigen::Isometry3d X_VS = LidarMount{}.X_VS();
  EXPECT_TRUE(X_VS.translation().isApprox(Eigen::Vector3d(0.8, 0.0, 1.3)));
  const Eigen::Vector3d d = X_VS.linear() * Eigen::Vector3d::UnitX();
  EXPECT_NEAR(d.x(), 0.906307787, 1e-9);
  EXPECT_NEAR(d.z(), -0.422618262, 1e-9);
  // p_VT_V: middle of the track contact on the centre line.
  EXPECT_EQ(Track{}.p_VT_V(), Eigen::Vector3d(-0.3, 0.0, -1.8));
}

TEST(MachineConfig, ErrorsNameFileKeyAndValue) {
  EXPECT_EQ(message_of("valve:\n  deadband: 1.5\n"),
            "m.yaml:2:13: valve.deadband = 1.5: out of range [0, 0.9]");
  EXPECT_EQ(message_of("mounts:\n  lidar:\n    p_VS_v: [0, 0, 1]\n"),
            "m.yaml:3:5: mounts.lidar.p_VS_v: unknown key (did you mean 'p_VS_V'?); known keys: "
            "p_VS_V, rpy_VS");
  EXPECT_EQ(message_of("origin: {lat_deg: 95}\n"),
            "m.yaml:1:19: origin.lat_deg = 95: out of range [-90, 90]");
  EXPECT_EQ(message_of("linkage: {beta_min: 0.5}\n"),
            "linkage.beta_min = 0.5: must be < linkage.beta_max");
}

TEST(MachineConfig, CrossFieldErrorsNameTheSource) {
  try {
    (void)load_machine(write_temp("dozer_machine_bad.yaml", "linkage: {beta_min: 0.5}\n"));
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "dozer_machine_bad.yaml: linkage.beta_min = 0.5: must be < linkage.beta_max"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW((void)load_machine("/nonexistent/machine.yaml"), config::Error);
}

TEST(MachineConfig, OverrideChangesOnlyItsKeys) {
  const auto cfg = write_temp("dozer_control_override.yaml",
                              "dds: {domain: 3}\n"
                              "machine_override:\n"
                              "  linkage: {r_PE: [2.9, -0.45]}\n"
                              "  valve: {deadband: 0.12}\n");
  const Override o = load_override(cfg);
  ASSERT_FALSE(o.empty());
  EXPECT_NE(o.source.find("(machine_override)"), std::string::npos);
  MachineDescription plant;
  plant.linkage.p_VP = Eigen::Vector2d(0.5, -1.3);  // a machine file other than the defaults
  const MachineDescription model = with_override(plant, o);
  EXPECT_EQ(model.linkage.r_PE, Eigen::Vector2d(2.9, -0.45));
  EXPECT_EQ(model.valve.deadband, 0.12);
  EXPECT_EQ(model.linkage.p_VP, Eigen::Vector2d(0.5, -1.3));  // kept from the plant's file
  EXPECT_EQ(model.valve.lag, plant.valve.lag);
  EXPECT_EQ(config::to_yaml(with_override(plant, {})), config::to_yaml(plant));
  // No section: no override.
  EXPECT_TRUE(load_override(write_temp("dozer_control_none.yaml", "dds: {domain: 3}\n")).empty());
}

TEST(MachineConfig, OverrideKeysAreCheckedWhenTheConfigIsRead) {
  const auto bad_key =
      write_temp("dozer_override_key.yaml", "machine_override:\n  linkage: {r_PF: [1, 2]}\n");
  try {
    (void)load_override(bad_key);
    FAIL() << "no throw";
  } catch (const config::Error& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "(machine_override):1:11: linkage.r_PF: unknown key (did you mean 'r_PE'?)"),
              std::string::npos)
        << e.what();
  }
  const auto bad_value =
      write_temp("dozer_override_value.yaml", "machine_override:\n  valve: {deadband: -1}\n");
  EXPECT_THROW((void)load_override(bad_value), config::Error);
  // Cross-field checks against the machine it is applied to.
  const auto crossing =
      write_temp("dozer_override_cross.yaml", "machine_override:\n  linkage: {beta_min: 0.4}\n");
  const Override o = load_override(crossing);
  EXPECT_THROW((void)with_override(MachineDescription{}, o), std::invalid_argument);
  MachineDescription wide;
  wide.linkage.beta_max = 0.6;
  EXPECT_EQ(with_override(wide, o).linkage.beta_min, 0.4);
}

TEST(MachineConfig, OverrideRoundTripsThroughToYaml) {
  const Override o = load_override(
      write_temp("dozer_override_rt.yaml", "machine_override:\n  hst: {gear_ratio: 38}\n"));
  const std::string text = YAML::Dump(config::detail::Codec<Override>::encode(o));
  EXPECT_NE(text.find("gear_ratio: 38"), std::string::npos) << text;
  // No override prints as an empty map, which reads back as no override.
  EXPECT_EQ(YAML::Dump(config::detail::Codec<Override>::encode(Override{})), "{}");
}

}  // namespace
}  // namespace dozer::machine
