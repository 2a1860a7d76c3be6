// The shipped machine and scenario files load, validate, and run.
#include "dozer/sim/dig_driver.hpp"
#include "dozer/sim/plant.hpp"
#include "dozer/sim/sim_config.hpp"

#include "dozer/config/config.hpp"

#include <gtest/gtest.h>

#include <string>

namespace dozer::sim {
namespace {

const std::string kRoot = DOZER_SOURCE_DIR;

TEST(SimConfig, MachineFileMatchesTheDesignValues) {
  const MachineParams m = load_machine(kRoot + "/config/machine/dh13k.yaml");
  EXPECT_EQ(m.name, "dh13k");
  EXPECT_DOUBLE_EQ(m.body.mass, 13500.0);
  EXPECT_DOUBLE_EQ(m.blade.width, 3.2);
  EXPECT_DOUBLE_EQ(m.track.length_on_ground, 2.5);
  EXPECT_DOUBLE_EQ(m.linkage.r_PE.x(), 2.95);
}

TEST(SimConfig, AllScenariosLoad) {
  for (const char* name : {"flat", "gentle", "undulating", "uphill"}) {
    const ScenarioFile f = load_scenario(kRoot + "/config/scenarios/" + name + ".yaml");
    EXPECT_EQ(f.scenario.name, name);
    EXPECT_EQ(f.machine, "config/machine/dh13k.yaml");
    EXPECT_TRUE(f.sensors.node.IsDefined()) << name;
    EXPECT_GE(f.scenario.pass_length, 30.0);
  }
  const ScenarioFile g = load_scenario(kRoot + "/config/scenarios/gentle.yaml");
  EXPECT_DOUBLE_EQ(g.scenario.driver.speed, 0.45);
  EXPECT_EQ(g.scenario.driver.steering.size(), 2u);
  const ScenarioFile u = load_scenario(kRoot + "/config/scenarios/undulating.yaml");
  EXPECT_DOUBLE_EQ(u.scenario.driver.speed, 0.35);
}

TEST(SimConfig, UnknownKeysAndBadValuesAreErrors) {
  EXPECT_THROW(load_scenario_string("name: x\nsoil: {swel: 1.2}\n"), dozer::config::Error);
  EXPECT_THROW(load_scenario_string("name: x\nsoil: {swell: 3.0}\n"), dozer::config::Error);
  EXPECT_THROW(load_scenario_string("seed: 1\n"), dozer::config::Error);  // name is required
  // The sensors section is passed through untouched, whatever it holds.
  const ScenarioFile f = load_scenario_string("name: x\nsensors: {imu: {rate: 200}}\n");
  EXPECT_EQ(f.sensors.node["imu"]["rate"].as<int>(), 200);
}

TEST(Scenarios, UndulatingFrozenLayerStopsADeepCut) {
  // A fixed dig of 0.10 m meets the frozen layer, which rises from 0.30 m to 0.08 m below the
  // surface by x = 11 m: the edge wedges on it and the tracks slip fully (paper Fig. 6).
  const MachineParams m = load_machine(kRoot + "/config/machine/dh13k.yaml");
  ScenarioFile f = load_scenario(kRoot + "/config/scenarios/undulating.yaml");
  f.scenario.driver.initial_beta = 0.0;
  Plant p(m, f.scenario, f.scenario.seed);
  const DigDriver dig{0.10, 100.0, 0.3, 3.0};
  bool full_slip = false;
  bool contact = false;
  while (p.state().t < 80.0 && !full_slip) {
    dig.apply(p);
    p.step(0.005);
    full_slip = p.state().slip[0] > 0.99 && p.state().frozen_contact;
    contact = contact || p.state().frozen_contact;
  }
  EXPECT_TRUE(contact);
  EXPECT_TRUE(full_slip);
}

TEST(Scenarios, GentleOpenLoopDigConservesSoil) {
  const MachineParams m = load_machine(kRoot + "/config/machine/dh13k.yaml");
  ScenarioFile f = load_scenario(kRoot + "/config/scenarios/gentle.yaml");
  f.scenario.driver.initial_beta = 0.0;
  Plant p(m, f.scenario, f.scenario.seed);
  const DigDriver dig{0.06, 28.0, 0.3, 3.0};
  const double v0 = p.total_bank_volume();
  while (!p.finished()) {
    dig.apply(p);
    p.step(0.005);
  }
  EXPECT_GT(p.state().cut_bank_volume, 1.0);
  EXPECT_NEAR((p.total_bank_volume() - v0) / v0, 0.0, 0.01);
}

TEST(SimConfig, ObstacleScenariosCarryTheirObjects) {
  const ScenarioFile o = load_scenario(kRoot + "/config/scenarios/obstacle.yaml");
  ASSERT_EQ(o.scenario.objects.size(), 1u);
  const SceneObject& person = o.scenario.objects.front();
  EXPECT_EQ(person.shape, SceneObject::Shape::kBox);
  EXPECT_DOUBLE_EQ(person.centre_I.x(), 20.0);
  EXPECT_DOUBLE_EQ(person.height, 1.8);
  EXPECT_TRUE(person.present(1e6)) << "no leave: there for good";
  const ScenarioFile l = load_scenario(kRoot + "/config/scenarios/obstacle_leaves.yaml");
  ASSERT_EQ(l.scenario.objects.size(), 1u);
  EXPECT_TRUE(l.scenario.objects.front().present(36.1));
  EXPECT_FALSE(l.scenario.objects.front().present(27.9)) << "walks in at 28 s";
  EXPECT_FALSE(l.scenario.objects.front().present(36.2));
}

TEST(SimConfig, BadObjectsAreRejectedNamingTheKey) {
  const std::string head = "name: x\nobjects:\n  - ";
  const auto error_of = [&](const std::string& object) -> std::string {
    try {
      load_scenario_string(head + object + "\n", "obj.yaml");
    } catch (const std::exception& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error_of("{shape: cone, centre: [1, 0]}").find("shape"), std::string::npos);
  EXPECT_NE(error_of("{centre: [1, 0], height: -1}").find("height"), std::string::npos);
  EXPECT_NE(error_of("{height: 1}").find("centre"), std::string::npos) << "centre is required";
  EXPECT_NE(error_of("{centre: [1, 0], appear: 5, leave: 4}").find("leave"), std::string::npos);
  EXPECT_NE(error_of("{centre: [1, 0], colour: red}").find("colour"), std::string::npos) << "unknown key";
  EXPECT_EQ(error_of("{shape: cylinder, centre: [1, 0], radius: 0.3, height: 1.8, appear: 2, leave: 9}"), "");
}

}  // namespace
}  // namespace dozer::sim
