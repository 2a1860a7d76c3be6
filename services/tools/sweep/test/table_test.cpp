// dozer-sweep's output text: runs.csv keeps failed runs, table.csv and table.md carry the
// statistics the docs paste.
#include "dozer/sweep/table.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace sweep = dozer::sweep;
using ::testing::HasSubstr;

namespace {

std::vector<sweep::RunRecord> two_runs() {
  sweep::RunRecord a;
  a.run = {"gentle", "config/scenarios/gentle.yaml", "baseline", "on", 1, "runs/gentle/baseline/ff-on/seed-1"};
  a.status = sweep::RunStatus::kOk;
  a.figures = {{"load_rms_error", 0.0398, false}, {"reached", 1, true}, {"latency.p99", 105, false}};
  a.log = "runs/gentle/baseline/ff-on/seed-1/sim.log";
  sweep::RunRecord b = a;
  b.run.seed = 2;
  b.status = sweep::RunStatus::kFailed;
  b.code = 2;
  b.detail = "exit 2: dozer-sim: error: bad, really";
  b.figures.clear();
  return {a, b};
}

}  // namespace

TEST(Tables, RunsCsvHasEveryRunAndFigure) {
  const std::string csv = sweep::runs_csv(two_runs());
  EXPECT_THAT(csv, HasSubstr("scenario,set,ff,seed,status,exit,wall_s,log,detail,load_rms_error,reached,latency.p99\n"));
  EXPECT_THAT(csv, HasSubstr("gentle,baseline,on,1,ok,0,0,runs/gentle/baseline/ff-on/seed-1/sim.log,,0.0398,1,105\n"));
  // The failed run is a row, its detail quoted (it has a comma), its figures empty.
  EXPECT_THAT(csv, HasSubstr("gentle,baseline,on,2,failed,2,0,runs/gentle/baseline/ff-on/seed-1/sim.log,"
                             "\"exit 2: dozer-sim: error: bad, really\",,,\n"));
}

TEST(Tables, MarkdownCellsAndCsvRows) {
  const auto runs = two_runs();
  const auto groups = sweep::aggregate(runs);
  const std::string md = sweep::table_md(groups, {}, {}, {"Sweep ci", "dozer-sweep x.yaml", 2});
  EXPECT_THAT(md, HasSubstr("## Sweep ci\n"));
  EXPECT_THAT(md, HasSubstr("| figure | baseline ff on |\n|---|---|\n| runs (failed) | 2 (1) |\n"));
  EXPECT_THAT(md, HasSubstr("| load_rms_error | 0.0398 / 0.0398 / 0.0398 |\n"));
  EXPECT_THAT(md, HasSubstr("| reached | 1/1 |\n"));
  EXPECT_THAT(md, HasSubstr("| latency.p99 | 105 / 105 / [105, 105] |\n"));  // no direction: range
  const std::string csv = sweep::table_csv(groups);
  EXPECT_THAT(csv, HasSubstr("gentle,baseline,on,load_rms_error,2,1,1,0.0398,0.0398,0.0398,0.0398,0.0398,0.0398,"
                             "higher-is-worse\n"));
}

TEST(Tables, GoalLines) {
  sweep::GoalResult g{"gentle", "baseline", "on", "load_rms_error", "median_max", 0.05, 0.061, false, ""};
  EXPECT_EQ(sweep::goal_line(g), "FAIL gentle baseline ff on: load_rms_error median 0.061 > 0.05");
  g.ok = true;
  g.value = 0.04;
  EXPECT_EQ(sweep::goal_line(g), "ok   gentle baseline ff on: load_rms_error median 0.04 <= 0.05");
  sweep::GoalResult n{"flat", "baseline", "off", "distance_m", "worst_min", 30, std::nan(""), false, "no run succeeded"};
  EXPECT_EQ(sweep::goal_line(n), "FAIL flat baseline ff off: distance_m worst (no run succeeded), wanted >= 30");
}
