#include "dozer/control/params.hpp"

#include <gtest/gtest.h>

namespace dozer::control {
namespace {

TEST(ControlParams, DefaultsRoundTripThroughYaml) {
  const ControlParams p;
  const auto back = config::load_string<ControlParams>(config::to_yaml(p));
  EXPECT_DOUBLE_EQ(back.blade.eps_plus, p.blade.eps_plus);
  EXPECT_TRUE(back.localization.r_VA_V.isApprox(p.localization.r_VA_V));
  EXPECT_TRUE(back.linkage.r_PE.isApprox(p.linkage.r_PE));
}

TEST(ControlParams, RejectsBadValuesWithTheKey) {
  try {
    config::load_string<ControlParams>("blade:\n  eps_plus: 0.3\n  eps_minus: 0.1\n", "control");
    FAIL() << "eps_plus >= eps_minus must be rejected";
  } catch (const config::Error& e) {
    EXPECT_NE(std::string(e.what()).find("eps_plus"), std::string::npos) << e.what();
  }
  EXPECT_THROW(config::load_string<ControlParams>("blade:\n  k_f: -1\n"), config::Error);
  EXPECT_THROW(config::load_string<ControlParams>("blade:\n  kf: 1\n"), config::Error);  // unknown key
  EXPECT_THROW(config::load_string<ControlParams>("localization:\n  r_VA_V: [1, 2]\n"), config::Error);
}

// slope_lag_down (docs/control.md): 0 (off) up to the window it shifts; a lag beyond the window
// would compare windows that no longer overlap.
TEST(ControlParams, SlopeLagDownWithinTheWindow) {
  EXPECT_DOUBLE_EQ(
      config::load_string<ControlParams>("blade:\n  slope_lag_down: 0.7\n").blade.slope_lag_down,
      0.7);
  EXPECT_DOUBLE_EQ(
      config::load_string<ControlParams>("blade:\n  slope_window: 1.0\n  slope_lag_down: 1.0\n")
          .blade.slope_lag_down,
      1.0);
  EXPECT_THROW(config::load_string<ControlParams>("blade:\n  slope_lag_down: -0.1\n"),
               config::Error);
  try {
    config::load_string<ControlParams>("blade:\n  slope_window: 1.0\n  slope_lag_down: 1.5\n",
                                       "control");
    FAIL() << "slope_lag_down > slope_window must be rejected";
  } catch (const config::Error& e) {
    EXPECT_NE(std::string(e.what()).find("slope_lag_down"), std::string::npos) << e.what();
  }
}

// slope_step_grade / slope_step_lag (docs/control.md "Step lag"): the lag within the window
// while the step lag is on (off, the lag is not read against it), and not together with
// slope_lag_down (two answers to one question).
TEST(ControlParams, SlopeStepLagKeys) {
  const ControlParams on = config::load_string<ControlParams>(
      "blade:\n  slope_step_grade: 0.4\n  slope_step_lag: 0.8\n");
  EXPECT_DOUBLE_EQ(on.blade.slope_step_grade, 0.4);
  EXPECT_DOUBLE_EQ(on.blade.slope_step_lag, 0.8);
  EXPECT_NO_THROW(config::load_string<ControlParams>("blade:\n  slope_window: 0.5\n"))
      << "the default lag 1.0 exceeds a 0.5 m window, but the step lag is off";
  auto rejected = [](const char* yaml, const char* key) {
    try {
      config::load_string<ControlParams>(yaml, "control");
      ADD_FAILURE() << yaml << " must be rejected";
    } catch (const config::Error& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  rejected("blade:\n  slope_step_grade: -0.1\n", "slope_step_grade");
  rejected("blade:\n  slope_step_grade: 0.4\n  slope_window: 1.0\n  slope_step_lag: 1.5\n",
           "slope_step_lag");
  rejected("blade:\n  slope_step_grade: 0.4\n  slope_lag_down: 0.7\n", "slope_step_grade");
  rejected("blade:\n  slope_step_grade: 0.4\n  slope_window: 0\n  slope_step_lag: 0\n",
           "slope_step_grade");
}

// The operator's liveness limits must be finite and > 0: ".inf" would switch the check off.
TEST(ControlParams, OperatorTimeoutsFiniteAndPositive) {
  for (const char* bad : {"modes:\n  operator_timeout: .inf\n", "modes:\n  operator_timeout: 0\n",
                          "modes:\n  operator_timeout: .nan\n", "modes:\n  operator_future_tolerance: -0.1\n",
                          "modes:\n  operator_takeover: .inf\n",
                          "modes:\n  operator_timeout: 2.0\n  operator_takeover: 1.0\n"}) {
    try {
      config::load_string<ControlParams>(bad, "control");
      ADD_FAILURE() << "accepted: " << bad;
    } catch (const config::Error& e) {
      EXPECT_NE(std::string(e.what()).find("operator_"), std::string::npos) << e.what();
    }
  }
  const ControlParams p = config::load_string<ControlParams>("modes:\n  operator_timeout: 0.3\n");
  EXPECT_DOUBLE_EQ(p.modes.operator_timeout, 0.3);
  EXPECT_DOUBLE_EQ(ControlParams{}.modes.operator_timeout, 0.5);
}

// The edge height bound (docs/control.md "RTK float"): read, and out-of-range values name the key.
TEST(ControlParams, EdgeBoundKeys) {
  const ControlParams p =
      config::load_string<ControlParams>("modes:\n  max_edge_error: 0.08\n  edge_sigmas: 3\n");
  EXPECT_DOUBLE_EQ(p.modes.max_edge_error, 0.08);
  EXPECT_DOUBLE_EQ(p.modes.edge_sigmas, 3.0);
  EXPECT_DOUBLE_EQ(ControlParams{}.modes.max_edge_error, 0.05);
  EXPECT_DOUBLE_EQ(ControlParams{}.modes.edge_sigmas, 0.0) << "off by default";
  EXPECT_DOUBLE_EQ(config::load_string<ControlParams>("modes:\n  edge_sigmas: 0\n").modes.edge_sigmas, 0.0);
  for (const char* bad : {"modes:\n  max_edge_error: 0\n", "modes:\n  max_edge_error: .nan\n",
                          "modes:\n  max_edge_error: .inf\n", "modes:\n  edge_sigmas: -1\n",
                          "modes:\n  edge_sigmas: 11\n"}) {
    try {
      config::load_string<ControlParams>(bad, "control");
      ADD_FAILURE() << "accepted: " << bad;
    } catch (const config::Error& e) {
      EXPECT_NE(std::string(e.what()).find("edge_"), std::string::npos) << e.what();
    }
  }
}

TEST(ControlParams, MachineValuesAreNotControlKeys) {
  // The linkage, valve, drive geometry and antenna are the machine description's
  // (machine_model_test.cpp): here they are unknown keys, so no second copy can drift.
  EXPECT_THROW(config::load_string<ControlParams>("linkage:\n  beta_min: -0.2\n"), config::Error);
  EXPECT_THROW(config::load_string<ControlParams>("valve:\n  deadband: 0.1\n"), config::Error);
  EXPECT_THROW(config::load_string<ControlParams>("drive:\n  wheel_radius: 0.33\n"), config::Error);
  EXPECT_THROW(config::load_string<ControlParams>("localization:\n  baseline_V: [1, 0, 0]\n"), config::Error);
  EXPECT_DOUBLE_EQ(config::load_string<ControlParams>("drive:\n  gravity: 9.8\n").drive.gravity, 9.8);
}

TEST(ControlParams, RepositoryConfigLoads) {
  // config/control.yaml's `control:` section must be valid (the service reads it at start).
  const auto doc = YAML::LoadFile(std::string(DOZER_SOURCE_DIR) + "/config/control.yaml");
  ASSERT_TRUE(doc["control"]) << "config/control.yaml has a control: section";
  const auto p = config::load_string<ControlParams>(YAML::Dump(doc["control"]), "config/control.yaml:control");
  EXPECT_DOUBLE_EQ(p.period, 0.005);
}

}  // namespace
}  // namespace dozer::control
