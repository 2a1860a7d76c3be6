// The shipped machine and scenario files load, validate, and run.
#include "dozer/sim/dig_driver.hpp"
#include "dozer/sim/plant.hpp"
#include "dozer/sim/sim_config.hpp"

#include "dozer/config/config.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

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

TEST(SimConfig, TheOriginalScenariosLoad) {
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

// Every scenario file shipped under config/scenarios (classes/ included).
std::vector<std::filesystem::path> shipped_scenarios() {
  std::vector<std::filesystem::path> out;
  for (const auto& e :
       std::filesystem::recursive_directory_iterator(kRoot + "/config/scenarios")) {
    if (e.is_regular_file() && e.path().extension() == ".yaml") out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST(SimConfig, EveryShippedScenarioFileLoadsAndValidates) {
  const auto files = shipped_scenarios();
  ASSERT_GE(files.size(), 6u + 12u) << "the six originals and the twelve class scenarios";
  const MachineParams m = load_machine(kRoot + "/config/machine/dh13k.yaml");
  for (const auto& file : files) {
    SCOPED_TRACE(file.string());
    ScenarioFile f;
    ASSERT_NO_THROW(f = load_scenario(file));
    EXPECT_EQ(f.scenario.name, file.stem().string()) << "file name = scenario name";
    EXPECT_EQ(f.machine, "config/machine/dh13k.yaml");
    EXPECT_TRUE(f.sensors.node.IsDefined());
    EXPECT_NO_THROW(Plant(m, f.scenario, f.scenario.seed)) << "builds";
  }
}

TEST(SimConfig, ClassScenariosExpressTheirClass) {
  const std::string dir = kRoot + "/config/scenarios/classes/";
  auto load = [&](const char* name) { return load_scenario(dir + name + ".yaml").scenario; };
  const Scenario p3 = load("periodic_3m");
  ASSERT_EQ(p3.terrain.waves.size(), 1u);
  EXPECT_DOUBLE_EQ(p3.terrain.waves[0].wavelength, 3.0);
  EXPECT_DOUBLE_EQ(p3.terrain.waves[0].amplitude, 0.12);
  const Scenario p8 = load("periodic_8m");
  EXPECT_DOUBLE_EQ(p8.terrain.waves.at(0).wavelength, 8.0);
  EXPECT_DOUBLE_EQ(p8.terrain.waves.at(0).amplitude, 0.10);
  EXPECT_DOUBLE_EQ(load("ledge_down").terrain.ledges.at(0).height, -0.25);
  EXPECT_DOUBLE_EQ(load("ledge_up").terrain.ledges.at(0).height, 0.25);
  const Scenario up = load("grade_up_8pct");
  const Scenario down = load("grade_down_8pct");
  EXPECT_NEAR(profile_height(up.terrain, 30.0) - profile_height(up.terrain, 20.0), 0.8, 1e-9);
  EXPECT_NEAR(profile_height(down.terrain, 30.0) - profile_height(down.terrain, 20.0), -0.8, 1e-9);
  const Scenario hard = load("soil_hardening");
  EXPECT_DOUBLE_EQ(soil_hardness_at(hard.soil_zones, 10.0), 1.0);
  EXPECT_DOUBLE_EQ(soil_hardness_at(hard.soil_zones, 25.0), 2.0);
  const Scenario frozen = load("frozen_rising");
  EXPECT_DOUBLE_EQ(frozen_depth_at(frozen.terrain, 10.0), 0.40);
  EXPECT_DOUBLE_EQ(frozen_depth_at(frozen.terrain, 25.0), 0.05);
  EXPECT_DOUBLE_EQ(load("speed_slow").driver.speed, 0.25);
  EXPECT_DOUBLE_EQ(load("speed_fast").driver.speed, 0.70);
  EXPECT_EQ(load("steering_heavy").driver.steering.size(), 4u);
  EXPECT_EQ(p3.terrain.track_samples, 26) << "class ground is resolved under the tracks";
  const ScenarioFile g = load_scenario(dir + "gnss_float.yaml");
  const YAML::Node episodes = g.sensors.node["gnss"]["episodes"];
  ASSERT_EQ(episodes.size(), 3u);
  EXPECT_EQ(episodes[1]["quality"].as<std::string>(), "float");
  EXPECT_DOUBLE_EQ(episodes[2]["t_begin"].as<double>() - episodes[1]["t_begin"].as<double>(), 10.0);
  // RTK float on the −8 % grade: grade_down_8pct's ground, 10 s of float mid-pass.
  const ScenarioFile gg = load_scenario(dir + "gnss_float_grade.yaml");
  EXPECT_NEAR(profile_height(gg.scenario.terrain, 30.0) - profile_height(gg.scenario.terrain, 20.0), -0.8, 1e-9);
  const YAML::Node gg_episodes = gg.sensors.node["gnss"]["episodes"];
  ASSERT_EQ(gg_episodes.size(), 3u);
  EXPECT_EQ(gg_episodes[1]["quality"].as<std::string>(), "float");
  EXPECT_DOUBLE_EQ(gg_episodes[2]["t_begin"].as<double>() - gg_episodes[1]["t_begin"].as<double>(), 10.0);
}

TEST(Scenarios, EveryClassPassStaysOnTheTerrain) {
  // The operator's script with the blade raised clear (no soil work): the pass ends by its
  // distance within the duration, and the machine and both blade ends stay inside the grid with
  // a margin (steering included), so the lidar and the path always have ground ahead.
  const MachineParams m = load_machine(kRoot + "/config/machine/dh13k.yaml");
  for (const auto& file : shipped_scenarios()) {
    if (file.parent_path().filename() != "classes") continue;
    SCOPED_TRACE(file.string());
    ScenarioFile f = load_scenario(file);
    f.scenario.driver.initial_beta = 0.3;
    Plant p(m, f.scenario, f.scenario.seed);
    const Eigen::AlignedBox2d box = p.terrain().bounds();
    double worst_margin = 1e9;
    while (!p.finished()) {
      p.step(0.05);
      const PlantState& s = p.state();
      const Eigen::Vector3d left = s.q_IE.toRotationMatrix().col(1);
      for (double u : {-0.5 * m.blade.width, 0.5 * m.blade.width}) {
        const Eigen::Vector2d e = (s.p_IE_I + u * left).head<2>();
        worst_margin = std::min({worst_margin, e.x() - box.min().x(), box.max().x() - e.x(),
                                 e.y() - box.min().y(), box.max().y() - e.y()});
      }
    }
    EXPECT_GE(p.state().distance, f.scenario.pass_length) << "ends by distance, not by duration";
    EXPECT_GT(worst_margin, 2.0) << "blade ends at least 2 m inside the terrain";
    EXPECT_GE(box.max().x() - p.state().p_IE_I.x(), 8.0) << "d_L of ground beyond the last edge";
  }
}

TEST(SimConfig, UnknownKeysAndBadValuesAreErrors) {
  EXPECT_THROW(load_scenario_string("name: x\nsoil: {swel: 1.2}\n"), dozer::config::Error);
  EXPECT_THROW(load_scenario_string("name: x\nsoil: {swell: 3.0}\n"), dozer::config::Error);
  EXPECT_THROW(load_scenario_string("seed: 1\n"), dozer::config::Error);  // name is required
  // The sensors section is passed through untouched, whatever it holds.
  const ScenarioFile f = load_scenario_string("name: x\nsensors: {imu: {rate: 200}}\n");
  EXPECT_EQ(f.sensors.node["imu"]["rate"].as<int>(), 200);
  // The feature keys: unknown keys inside them and out-of-range values name the key.
  EXPECT_THROW(load_scenario_string("name: x\nterrain: {waves: [{x_start: 0, x_end: 9, wavelength: 3, amp: 0.1}]}\n"),
               dozer::config::Error);
  EXPECT_THROW(load_scenario_string("name: x\nterrain: {ledges: [{x: 5, height: 0.25, width: 20}]}\n"),
               dozer::config::Error);
  EXPECT_THROW(load_scenario_string("name: x\nsoil_zones: [{x: 5}]\n"), dozer::config::Error);
  try {
    load_scenario_string("name: x\nterrain: {waves: [{x_start: 0, x_end: 1, wavelength: 4, amplitude: 0.1}]}\n");
    ADD_FAILURE() << "a wave shorter than half its wavelength loaded";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("terrain.waves[0].x_end"), std::string::npos) << e.what();
  }
  const ScenarioFile ok = load_scenario_string(
      "name: x\nterrain: {waves: [{x_start: 2, x_end: 20, wavelength: 3, amplitude: 0.12}],\n"
      "  ledges: [{x: 10, height: -0.25}]}\nsoil_zones: [{x: 10, hardness: 1}, {x: 12, hardness: 2}]\n");
  EXPECT_DOUBLE_EQ(ok.scenario.terrain.ledges.at(0).width, 0.15) << "default width";
  EXPECT_EQ(ok.scenario.soil_zones.size(), 2u);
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
