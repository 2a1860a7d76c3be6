// service::load_machine: the `machine:` key of a service config, found like a default config
// file, with its override; errors are config errors (exit code 2) naming the files.
#include "dozer/service/machine.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "dozer/service/paths.hpp"

namespace {

namespace fs = std::filesystem;

TEST(ServiceMachine, InstalledMachineFileIsInSysconfdir) {
  // /etc/dozer/machine/<name>.yaml is where dozer-common installs the machine descriptions.
  const fs::path root =
      fs::temp_directory_path() / ("dozer_service_machine_" + std::to_string(getpid()));
  fs::create_directories(root / "etc/dozer/machine");
  std::ofstream(root / "etc/dozer/machine/dh13k.yaml") << "name: installed\n";
  const dozer::service::SearchDirs dirs{root / "usr/bin", root / "etc/dozer"};
  const fs::path old = fs::current_path();
  fs::current_path(root);
  EXPECT_EQ(dozer::service::find_data_file("config/machine/dh13k.yaml", dirs),
            root / "etc/dozer/machine/dh13k.yaml");
  fs::current_path(old);
  fs::remove_all(root);
}

TEST(ServiceMachine, ShippedMachineLoadsFromTheSourceTreeWithItsOverride) {
  // The test binary sits in <build>/test-bin: the key as shipped resolves to the source tree.
  dozer::machine::Override o;
  o.node = YAML::Load("valve: {deadband: 0.15}");
  o.source = "test";
  const auto m = dozer::service::load_machine("config/machine/dh13k.yaml", o, "control.yaml");
  EXPECT_EQ(m.name, "dh13k");
  EXPECT_EQ(m.valve.deadband, 0.15);
}

TEST(ServiceMachine, ErrorsAreConfigErrorsNamingTheFiles) {
  EXPECT_THROW(dozer::service::load_machine("config/machine/none.yaml", {}, "control.yaml"),
               dozer::config::Error);
  dozer::machine::Override o;
  o.node = YAML::Load("linkage: {beta_min: 0.5}");
  o.source = "control.yaml (machine_override)";
  try {
    dozer::service::load_machine("config/machine/dh13k.yaml", o, "control.yaml");
    FAIL() << "no throw";
  } catch (const dozer::config::Error& e) {
    EXPECT_EQ(e.file(), "control.yaml");
    EXPECT_NE(std::string(e.what()).find(
                  "machine = config/machine/dh13k.yaml: control.yaml (machine_override): "
                  "linkage.beta_min = 0.5: must be < linkage.beta_max"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
