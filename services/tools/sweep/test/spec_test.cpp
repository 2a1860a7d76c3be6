// The sweep spec: what a good spec expands to, the dozer-sim arguments of a run, and that a bad
// spec is an error naming the key.
#include "dozer/sweep/spec.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "dozer/config/config.hpp"

namespace sweep = dozer::sweep;
using ::testing::HasSubstr;

namespace {

std::string error_of(const std::string& yaml) {
  try {
    (void)sweep::load_spec_string(yaml, "spec.yaml");
  } catch (const dozer::config::Error& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST(Spec, ExpandsScenariosSetsModesAndSeedsInTableOrder) {
  const auto s = sweep::load_spec_string(R"(
scenarios: [config/scenarios/gentle.yaml, config/scenarios/flat.yaml]
seeds: {from: 3, to: 4}
feedforward: [on]
pass_length: 20
sets:
  slow: {scenario: [driver.speed=0.25], control: ["control.blade.k_f=0.4"], mapping: [mapping.path.d_L=6]}
)");
  EXPECT_EQ(s.seeds.values, (std::vector<std::uint64_t>{3, 4}));
  EXPECT_EQ(sweep::set_names(s), (std::vector<std::string>{"baseline", "slow"}));
  const auto runs = sweep::expand(s);
  ASSERT_EQ(runs.size(), 2u * 2u * 1u * 2u);
  EXPECT_EQ(runs[0].scenario, "gentle");
  EXPECT_EQ(runs[0].set, "baseline");
  EXPECT_EQ(runs[0].seed, 3u);
  EXPECT_EQ(runs[1].seed, 4u);
  EXPECT_EQ(runs[2].set, "slow");
  EXPECT_EQ(runs[4].scenario, "flat");
  EXPECT_EQ(runs[3].dir, std::filesystem::path("runs/gentle/slow/ff-on/seed-4"));

  const auto a = sweep::sim_arguments(s, runs[3], "out/x");
  const std::vector<std::string> want{
      "--in-process",   "--scenario",           "config/scenarios/gentle.yaml",
      "--seed",         "4",                    "--feedforward",
      "on",             "--control-config",     "config/control.yaml",
      "--mapping-config", "config/mapping.yaml", "--out",
      "out/x",          "--pass-length",        "20",
      "--control-set",  "control.blade.k_f=0.4", "--mapping-set",
      "mapping.path.d_L=6", "--scenario-set",   "driver.speed=0.25"};
  EXPECT_EQ(a, want);
  // The baseline passes no override.
  const auto b = sweep::sim_arguments(s, runs[0], "out/y");
  EXPECT_EQ(std::count(b.begin(), b.end(), "--control-set"), 0);
}

TEST(Spec, SeedListsAndDefaults) {
  const auto s = sweep::load_spec_string("scenarios: [a/b/flat.yaml]\nseeds: [5, 1]\n");
  EXPECT_EQ(s.seeds.values, (std::vector<std::uint64_t>{5, 1}));
  EXPECT_EQ(s.feedforward, (std::vector<std::string>{"on", "off"}));
  EXPECT_EQ(s.ratio_figures, (std::vector<std::string>{"load_rms_error", "zd_roughness"}));
  EXPECT_EQ(sweep::expand(s).size(), 4u);
}

TEST(Spec, BadSpecsNameTheKey) {
  const std::string ok_head = "scenarios: [config/scenarios/gentle.yaml]\nseeds: [1]\n";
  EXPECT_THAT(error_of("seeds: [1]\n"), HasSubstr("scenarios: missing required key"));
  EXPECT_THAT(error_of(ok_head + "seed: 3\n"), HasSubstr("seed: unknown key (did you mean 'seeds'?)"));
  EXPECT_THAT(error_of("scenarios: [a.yaml]\nseeds: {from: 5, to: 2}\n"), HasSubstr("seeds.to = 2: must be >= from"));
  EXPECT_THAT(error_of("scenarios: [a.yaml]\nseeds: 7\n"), HasSubstr("seeds = 7: expected a list of seeds"));
  EXPECT_THAT(error_of("scenarios: [a.yaml]\nseeds: [1, 1]\n"), HasSubstr("seed 1 twice"));
  EXPECT_THAT(error_of(ok_head + "feedforward: [on, maybe]\n"),
              HasSubstr("feedforward[1] = maybe: expected one of [on, off]"));
  EXPECT_THAT(error_of(ok_head + "sets: {x: {control: [noequals]}}\n"),
              HasSubstr("sets.x.control[0] = noequals: expected key.path=value"));
  EXPECT_THAT(error_of(ok_head + "sets: {x: {contrl: [a=1]}}\n"), HasSubstr("sets.x.contrl: unknown key"));
  EXPECT_THAT(error_of(ok_head + "sets: {baseline: {control: [a=1]}}\n"), HasSubstr("'baseline' is the set without"));
  EXPECT_THAT(error_of("scenarios: [a/gentle.yaml, b/gentle.yaml]\nseeds: [1]\n"),
              HasSubstr("two scenarios named 'gentle'"));
  EXPECT_THAT(error_of(ok_head + "goals: [{figures: {slip_max: {median_mx: 0.1}}}]\n"),
              HasSubstr("goals[0].figures.slip_max.median_mx: unknown key (did you mean 'median_max'?)"));
  EXPECT_THAT(error_of(ok_head + "goals: [{figures: {slip_max: {}}}]\n"), HasSubstr("a goal needs a bound"));
  EXPECT_THAT(error_of(ok_head + "goals: [{scenarios: [uphill], figures: {slip_max: {median_max: 0.1}}}]\n"),
              HasSubstr("'uphill' is not a scenario of this spec"));
  EXPECT_THAT(error_of(ok_head + "goals: [{sets: [fast], figures: {slip_max: {median_max: 0.1}}}]\n"),
              HasSubstr("'fast' is not a set of this spec"));
  EXPECT_THAT(error_of(ok_head + "ratio_goals: [{figures: {slip_max: {median_max: 1}}}]\n"),
              HasSubstr("'slip_max' is not in ratio_figures"));
  EXPECT_THAT(error_of(ok_head + "pass_length: -3\n"), HasSubstr("pass_length = -3: must be > 0"));
  // The file and line are named.
  EXPECT_THAT(error_of(ok_head + "pass_length: -3\n"), HasSubstr("spec.yaml:3:"));
}

TEST(Spec, CommandLineSeeds) {
  EXPECT_EQ(sweep::parse_seeds("1-3,9"), (std::vector<std::uint64_t>{1, 2, 3, 9}));
  EXPECT_EQ(sweep::parse_seeds("7"), (std::vector<std::uint64_t>{7}));
  EXPECT_THROW(sweep::parse_seeds("3-1"), std::invalid_argument);
  EXPECT_THROW(sweep::parse_seeds("1,,2"), std::invalid_argument);
  EXPECT_THROW(sweep::parse_seeds("1,x"), std::invalid_argument);
  EXPECT_THROW(sweep::parse_seeds("1-3,2"), std::invalid_argument);
}

TEST(Spec, ShippedSpecsLoad) {
  for (const char* f : {"config/sweeps/ci.yaml", "config/sweeps/full.yaml"}) {
    const auto s = sweep::load_spec(std::filesystem::path(DOZER_SOURCE_DIR) / f);
    EXPECT_FALSE(sweep::expand(s).empty()) << f;
  }
  EXPECT_GE(sweep::load_spec(std::filesystem::path(DOZER_SOURCE_DIR) / "config/sweeps/full.yaml").seeds.values.size(),
            20u);
}
