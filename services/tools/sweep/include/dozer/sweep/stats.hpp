// dozer-sweep's statistics (docs/results.md "Sweeps"): a run's summary.json flattened into named
// figures, and per scenario × set × feedforward group each figure's median, 90th percentile and
// worst over the seeds, the feedforward on/off ratios, and the spec's goals checked against them.
// Pure computation on values; units are the summary's own (docs/results.md "Summary keys").
//
// Percentiles interpolate linearly between order statistics (Hyndman & Fan type 7, numpy's
// default): for sorted x[0..n-1] and p in [0, 100], h = (n − 1)·p/100, value x[⌊h⌋] +
// (h − ⌊h⌋)(x[⌊h⌋+1] − x[⌊h⌋]). So the median of an even count is the mean of the middle two.
// "p90" is on the bad side of a figure: the 90th percentile where higher is worse, the 10th where
// lower is worse (the value 90 % of runs are at least as good as).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dozer/sweep/spec.hpp"

namespace dozer::sweep {

// Which way a figure gets worse; the table is direction_of() in stats.cpp.
enum class Direction {
  kHigherIsWorse,  // errors, slip, roughness, faults, overruns, latency: worst = max
  kLowerIsWorse,   // distance, soil moved, reached, carrying: worst = min
  kBits,           // flag words (fault_flags): worst = bitwise OR over the runs
  kUnknown,        // anything else: worst not defined, the table gives max and min
};
Direction direction_of(std::string_view figure);

struct Figure {
  std::string name;  // flattened: "slip_max", "lidar_to_path_latency_ms.p99", "obstacle.stopped"
  double value = 0.0;
  bool is_bool = false;  // value 1 (true) or 0 (false)
};

// summary.json text → its numeric and bool figures in file order, nested objects flattened with
// '.' ({"a": {"p50": 1}} → a.p50). Strings, arrays and nulls are left out. Throws
// std::invalid_argument on text that is not a JSON object.
std::vector<Figure> parse_summary(std::string_view json);

// Percentile p in [0, 100] of `values` (definition above); NaN for an empty vector.
double percentile(std::vector<double> values, double p);

enum class RunStatus {
  kOk,         // exit 0 and a summary.json
  kFailed,     // a non-zero exit code
  kCrashed,    // ended by a signal
  kTimedOut,   // killed after the run time limit
  kNoSummary,  // exit 0 but no readable summary.json
  kNotRun,     // not started (--fail-fast after a failure, or interrupted)
};
const char* to_string(RunStatus s);

struct RunRecord {
  Run run;
  RunStatus status = RunStatus::kNotRun;
  int code = 0;              // exit code, or the signal number (kCrashed)
  std::string detail;        // why it failed, for the progress lines and runs.csv
  double wall_s = 0.0;       // [s] wall time of the dozer-sim process
  std::string log;           // its stdout + stderr, relative to the out folder
  std::vector<Figure> figures;  // empty unless kOk
};

struct FigureStats {
  std::string name;
  bool is_bool = false;
  Direction direction = Direction::kUnknown;
  std::size_t n = 0;  // runs with this figure
  double median = 0.0, p90 = 0.0, worst = 0.0;  // worst NaN for kUnknown
  double min = 0.0, max = 0.0, mean = 0.0;
};

// One scenario × set × feedforward mode over its seeds. Failed runs count in `failed` and give
// no figures.
struct Group {
  std::string scenario, set, feedforward;
  std::size_t runs = 0, failed = 0;
  std::vector<FigureStats> figures;  // in the order the runs' summaries list them
};

// Groups in the order their first record comes (expand() order: scenario, set, feedforward).
std::vector<Group> aggregate(const std::vector<RunRecord>& records);

// Feedforward on against off for one scenario and set and one figure: the ratio of the medians
// and, over the seeds both modes ran successfully, the per-seed ratio on/off (worst = max: the
// seed where feedforward did worst relative to reactive-only). A ratio with off = 0 is 1 when
// on = 0 too, else +inf.
struct Ratio {
  std::string scenario, set, figure;
  double median_on = 0.0, median_off = 0.0, ratio_of_medians = 0.0;
  std::size_t pairs = 0;
  double paired_median = 0.0, paired_p90 = 0.0, paired_worst = 0.0;
  std::uint64_t worst_seed = 0;
};
std::vector<Ratio> ratios(const std::vector<RunRecord>& records, const std::vector<std::string>& figures);

// One bound of one goal applied to one group (or ratio).
struct GoalResult {
  std::string scenario, set, feedforward;  // feedforward "on/off" for a ratio goal
  std::string figure;                      // "ratio " + figure for a ratio goal
  std::string bound;                       // "median_max", "worst_min", ...
  double limit = 0.0;
  double value = 0.0;  // NaN when there is nothing to judge (see note)
  bool ok = false;
  std::string note;  // why it failed without a value: "no run has this figure", "3 runs failed"
};

// Every goal of the spec against the groups and ratios: for each group and figure, each bound
// from the last rule that selects the group and sets that bound. A group with failed runs that
// any rule selects gets one more, failing result (figure "runs", bound "failed_max", limit 0):
// its statistics leave the failures out. A goal whose figure no run of the group has fails (a
// misspelt name is not a pass).
std::vector<GoalResult> check_goals(const SweepSpec& spec, const std::vector<Group>& groups,
                                    const std::vector<Ratio>& ratios);

}  // namespace dozer::sweep
