// dozer-sweep's output files as text (docs/results.md "Sweeps" explains every column):
//   runs.csv   one row per run: scenario, set, ff, seed, status, exit code, wall time, log, then
//              every summary figure (bools 1/0; empty for a failed run);
//   table.csv  one row per scenario × set × ff × figure: n, failed, median, p90, worst, min, max,
//              mean, direction;
//   table.md   per scenario a table of median / p90 / worst per figure and group, the feedforward
//              on/off ratios and the goal results (the Markdown docs/results.md takes).
#pragma once

#include <string>
#include <vector>

#include "dozer/sweep/stats.hpp"

namespace dozer::sweep {

std::string runs_csv(const std::vector<RunRecord>& records);
std::string table_csv(const std::vector<Group>& groups);
std::string ratios_csv(const std::vector<Ratio>& ratios);

struct MarkdownInfo {
  std::string title = "Sweep";
  std::string command;  // how it was made (shown under the title); empty: none
  std::size_t seeds = 0;
};
std::string table_md(const std::vector<Group>& groups, const std::vector<Ratio>& ratios,
                     const std::vector<GoalResult>& goals, const MarkdownInfo& info);

// One line per goal result: "FAIL gentle baseline ff on: load_rms_error median 0.061 > 0.05".
std::string goal_line(const GoalResult& g);

// A figure value as the tables print it: 3 significant digits ("0.0398", "255", "1.2e+03"), "inf",
// "" for NaN.
std::string format_value(double v);

}  // namespace dozer::sweep
