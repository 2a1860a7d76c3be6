// dozer::sweep statistics on hand-made runs: percentile definition, median / p90 / worst per
// figure direction, bools, failed runs, the feedforward ratios and the goals.
#include "dozer/sweep/stats.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace sweep = dozer::sweep;

namespace {

sweep::RunRecord record(const std::string& scenario, const std::string& set, const std::string& ff,
                        std::uint64_t seed, std::vector<sweep::Figure> figures,
                        sweep::RunStatus status = sweep::RunStatus::kOk) {
  sweep::RunRecord r;
  r.run.scenario = scenario;
  r.run.set = set;
  r.run.feedforward = ff;
  r.run.seed = seed;
  r.status = status;
  if (status == sweep::RunStatus::kOk) r.figures = std::move(figures);
  return r;
}

const sweep::FigureStats& stats_of(const sweep::Group& g, const std::string& name) {
  for (const auto& f : g.figures)
    if (f.name == name) return f;
  throw std::runtime_error("no figure " + name);
}

}  // namespace

TEST(Percentile, LinearInterpolationBetweenOrderStatistics) {
  // Odd count: the median is the middle value.
  EXPECT_DOUBLE_EQ(sweep::percentile({5, 1, 3}, 50), 3.0);
  // Even count: the mean of the middle two.
  EXPECT_DOUBLE_EQ(sweep::percentile({4, 1, 3, 2}, 50), 2.5);
  // 1..10: h = 9 · 0.9 = 8.1 → x[8] + 0.1 (x[9] − x[8]) = 9 + 0.1 = 9.1.
  EXPECT_DOUBLE_EQ(sweep::percentile({10, 9, 8, 7, 6, 5, 4, 3, 2, 1}, 90), 9.1);
  // h = 9 · 0.1 = 0.9 → 1 + 0.9 = 1.9.
  EXPECT_DOUBLE_EQ(sweep::percentile({1, 2, 3, 4, 5, 6, 7, 8, 9, 10}, 10), 1.9);
  EXPECT_DOUBLE_EQ(sweep::percentile({7}, 90), 7.0);
  EXPECT_DOUBLE_EQ(sweep::percentile({1, 2}, 0), 1.0);
  EXPECT_DOUBLE_EQ(sweep::percentile({1, 2}, 100), 2.0);
  EXPECT_TRUE(std::isnan(sweep::percentile({}, 50)));
}

TEST(Summary, NestedObjectsFlattenAndBoolsAreZeroOrOne) {
  const auto f = sweep::parse_summary(
      R"({"distance_m": 35, "lidar_to_path_latency_ms": {"p50": 105, "p99": 110}, "reached": true,
          "obstacle": {"stopped": false, "t_stop_s": 3.5}, "name": "x", "carrying": false})");
  ASSERT_EQ(f.size(), 7u);  // the string is left out
  EXPECT_EQ(f[0].name, "distance_m");
  EXPECT_EQ(f[1].name, "lidar_to_path_latency_ms.p50");
  EXPECT_DOUBLE_EQ(f[1].value, 105.0);
  EXPECT_EQ(f[2].name, "lidar_to_path_latency_ms.p99");
  EXPECT_EQ(f[3].name, "reached");
  EXPECT_TRUE(f[3].is_bool);
  EXPECT_DOUBLE_EQ(f[3].value, 1.0);
  EXPECT_EQ(f[4].name, "obstacle.stopped");
  EXPECT_DOUBLE_EQ(f[4].value, 0.0);
  EXPECT_EQ(f[5].name, "obstacle.t_stop_s");
  EXPECT_FALSE(f[5].is_bool);
  EXPECT_THROW(sweep::parse_summary("[1, 2]"), std::invalid_argument);
  EXPECT_THROW(sweep::parse_summary("{\"a\": "), std::invalid_argument);
}

TEST(Direction, EachSummaryFigureHasItsBadSide) {
  EXPECT_EQ(sweep::direction_of("load_rms_error"), sweep::Direction::kHigherIsWorse);
  EXPECT_EQ(sweep::direction_of("lidar_to_path_latency_ms.p99"), sweep::Direction::kHigherIsWorse);
  EXPECT_EQ(sweep::direction_of("faults"), sweep::Direction::kHigherIsWorse);
  EXPECT_EQ(sweep::direction_of("distance_m"), sweep::Direction::kLowerIsWorse);
  EXPECT_EQ(sweep::direction_of("soil_moved_m3"), sweep::Direction::kLowerIsWorse);
  EXPECT_EQ(sweep::direction_of("reached"), sweep::Direction::kLowerIsWorse);
  EXPECT_EQ(sweep::direction_of("fault_flags"), sweep::Direction::kBits);
  EXPECT_EQ(sweep::direction_of("something_new"), sweep::Direction::kUnknown);
}

TEST(Aggregate, MedianP90AndWorstOnTheBadSideFailedRunsCountedNotUsed) {
  std::vector<sweep::RunRecord> rs;
  // load_rms_error 0.01..0.05 (higher is worse), distance 30..34 (lower is worse), reached on 4 of 5,
  // fault_flags 8 | 16, a figure of unknown direction; and one failed run.
  for (int i = 0; i < 5; ++i) {
    rs.push_back(record("gentle", "baseline", "on", static_cast<std::uint64_t>(i + 1),
                        {{"load_rms_error", 0.01 * (i + 1), false},
                         {"distance_m", 30.0 + i, false},
                         {"reached", i == 2 ? 0.0 : 1.0, true},
                         {"fault_flags", i == 4 ? 16.0 : 8.0, false},
                         {"t_stop_s", 10.0 - i, false}}));
  }
  rs.push_back(record("gentle", "baseline", "on", 6, {}, sweep::RunStatus::kCrashed));
  rs.push_back(record("gentle", "baseline", "off", 1, {{"load_rms_error", 0.1, false}}));

  const auto groups = sweep::aggregate(rs);
  ASSERT_EQ(groups.size(), 2u);
  const sweep::Group& g = groups[0];
  EXPECT_EQ(g.feedforward, "on");
  EXPECT_EQ(g.runs, 6u);
  EXPECT_EQ(g.failed, 1u);

  const auto& e = stats_of(g, "load_rms_error");
  EXPECT_EQ(e.n, 5u);  // the crashed run gives nothing
  EXPECT_DOUBLE_EQ(e.median, 0.03);
  EXPECT_NEAR(e.p90, 0.046, 1e-12);  // h = 4 · 0.9 = 3.6 → 0.04 + 0.6 · 0.01
  EXPECT_DOUBLE_EQ(e.worst, 0.05);   // max

  const auto& d = stats_of(g, "distance_m");
  EXPECT_DOUBLE_EQ(d.median, 32.0);
  EXPECT_NEAR(d.p90, 30.4, 1e-12);  // 10th percentile: h = 0.4 → 30 + 0.4
  EXPECT_DOUBLE_EQ(d.worst, 30.0);  // min

  const auto& r = stats_of(g, "reached");
  EXPECT_TRUE(r.is_bool);
  EXPECT_DOUBLE_EQ(r.median, 1.0);
  EXPECT_DOUBLE_EQ(r.worst, 0.0);  // one run did not reach
  EXPECT_DOUBLE_EQ(r.mean, 0.8);

  EXPECT_DOUBLE_EQ(stats_of(g, "fault_flags").worst, 24.0);  // 8 | 16

  const auto& u = stats_of(g, "t_stop_s");
  EXPECT_TRUE(std::isnan(u.worst));
  EXPECT_DOUBLE_EQ(u.min, 6.0);
  EXPECT_DOUBLE_EQ(u.max, 10.0);

  EXPECT_EQ(groups[1].runs, 1u);
  EXPECT_EQ(groups[1].failed, 0u);
}

TEST(Ratios, RatioOfMediansAndWorstPairedSeed) {
  std::vector<sweep::RunRecord> rs;
  // on: 0.02, 0.04, 0.06; off: 0.04, 0.05, 0.04 → per seed 0.5, 0.8, 1.5 (seed 3 worst).
  const double on[] = {0.02, 0.04, 0.06}, off[] = {0.04, 0.05, 0.04};
  for (int i = 0; i < 3; ++i) {
    const auto seed = static_cast<std::uint64_t>(i + 1);
    rs.push_back(record("u", "baseline", "on", seed, {{"load_rms_error", on[i], false}, {"zd_roughness", 0.0, false}}));
    rs.push_back(record("u", "baseline", "off", seed, {{"load_rms_error", off[i], false}, {"zd_roughness", 0.0, false}}));
  }
  // Seed 4: off failed, so it pairs with nothing (its on value still counts in the on median).
  rs.push_back(record("u", "baseline", "on", 4, {{"load_rms_error", 0.01, false}, {"zd_roughness", 0.0, false}}));
  rs.push_back(record("u", "baseline", "off", 4, {}, sweep::RunStatus::kFailed));

  const auto q = sweep::ratios(rs, {"load_rms_error", "zd_roughness"});
  ASSERT_EQ(q.size(), 2u);
  EXPECT_EQ(q[0].figure, "load_rms_error");
  EXPECT_DOUBLE_EQ(q[0].median_on, 0.03);   // 0.01 0.02 0.04 0.06
  EXPECT_DOUBLE_EQ(q[0].median_off, 0.04);  // 0.04 0.04 0.05
  EXPECT_DOUBLE_EQ(q[0].ratio_of_medians, 0.75);
  EXPECT_EQ(q[0].pairs, 3u);
  EXPECT_DOUBLE_EQ(q[0].paired_median, 0.8);
  EXPECT_DOUBLE_EQ(q[0].paired_worst, 1.5);
  EXPECT_EQ(q[0].worst_seed, 3u);
  // 0 / 0 is a ratio of 1 (no change), not NaN.
  EXPECT_DOUBLE_EQ(q[1].ratio_of_medians, 1.0);
  EXPECT_DOUBLE_EQ(q[1].paired_worst, 1.0);
}

TEST(Goals, LaterRulesWinPerBoundAndFailuresAreReported) {
  const auto spec = sweep::load_spec_string(R"(
scenarios: [config/scenarios/gentle.yaml, config/scenarios/uphill.yaml]
seeds: [1, 2]
goals:
  - figures:
      load_rms_error: {median_max: 0.05, worst_max: 0.08}
      faults: {worst_max: 0}
      no_such_figure: {median_max: 1}
  - scenarios: [gentle]
    feedforward: [on]
    figures: {load_rms_error: {median_max: 0.02}}
ratio_goals:
  - figures: {load_rms_error: {median_max: 1.0}}
)");
  std::vector<sweep::RunRecord> rs;
  for (std::uint64_t s = 1; s <= 2; ++s) {
    rs.push_back(record("gentle", "baseline", "on", s, {{"load_rms_error", 0.03, false}, {"faults", 0, false}}));
    rs.push_back(record("gentle", "baseline", "off", s, {{"load_rms_error", 0.06, false}, {"faults", 0, false}}));
    rs.push_back(record("uphill", "baseline", "on", s, {{"load_rms_error", 0.04, false}, {"faults", 0, false}}));
  }
  rs.push_back(record("uphill", "baseline", "off", 1, {{"load_rms_error", 0.03, false}, {"faults", 1, false}}));
  rs.push_back(record("uphill", "baseline", "off", 2, {}, sweep::RunStatus::kFailed));

  const auto goals = sweep::check_goals(spec, sweep::aggregate(rs), sweep::ratios(rs, spec.ratio_figures));
  auto find = [&](const std::string& scen, const std::string& ff, const std::string& fig, const std::string& bound) {
    for (const auto& g : goals)
      if (g.scenario == scen && g.feedforward == ff && g.figure == fig && g.bound == bound) return g;
    ADD_FAILURE() << "no goal " << scen << " " << ff << " " << fig << " " << bound;
    return sweep::GoalResult{};
  };
  // gentle on: the narrower rule's 0.02 replaced 0.05 for median_max; worst_max 0.08 stays.
  auto g = find("gentle", "on", "load_rms_error", "median_max");
  EXPECT_DOUBLE_EQ(g.limit, 0.02);
  EXPECT_FALSE(g.ok);
  EXPECT_DOUBLE_EQ(g.value, 0.03);
  EXPECT_TRUE(find("gentle", "on", "load_rms_error", "worst_max").ok);
  // gentle off: 0.06 > 0.05.
  EXPECT_FALSE(find("gentle", "off", "load_rms_error", "median_max").ok);
  EXPECT_TRUE(find("gentle", "off", "faults", "worst_max").ok);
  // A misspelt figure fails with a note.
  g = find("gentle", "on", "no_such_figure", "median_max");
  EXPECT_FALSE(g.ok);
  EXPECT_EQ(g.note, "no run has this figure");
  // uphill off: a fault on seed 1; seed 2 failed (one extra failing result).
  EXPECT_FALSE(find("uphill", "off", "faults", "worst_max").ok);
  g = find("uphill", "off", "runs", "failed_max");
  EXPECT_FALSE(g.ok);
  EXPECT_DOUBLE_EQ(g.value, 1.0);
  // Ratios: gentle 0.03 / 0.06 = 0.5 passes; uphill 0.04 / 0.03 fails.
  EXPECT_TRUE(find("gentle", "on/off", "ratio load_rms_error", "median_max").ok);
  g = find("uphill", "on/off", "ratio load_rms_error", "median_max");
  EXPECT_FALSE(g.ok);
  EXPECT_NEAR(g.value, 4.0 / 3.0, 1e-12);
  // 4 groups × 4 bounds (load_rms_error 2, faults 1, no_such_figure 1), uphill off's failed run,
  // 2 ratio goals.
  EXPECT_EQ(goals.size(), 4u * 4u + 1u + 2u);
}
