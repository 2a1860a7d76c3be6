// dozer-sweep's sweep spec (docs/results.md "Sweeps"): which in-process closed-loop runs make a
// sweep — scenarios × named override sets × feedforward modes × seeds — and the goals their
// statistics are judged by. Read with dozer::config, so unknown keys, wrong types and bad values
// are one-line errors naming file, line, key and value. No process is started here.
//
//   scenarios: [config/scenarios/gentle.yaml, config/scenarios/flat.yaml]   # paths; name = stem
//   seeds: {from: 1, to: 20}          # or a list: [1, 2, 3]
//   feedforward: [on, off]            # default both
//   sets:                             # the set "baseline" (no override) always runs first
//     slow: {scenario: [driver.speed=0.25], control: [control.blade.k_f=0.4], mapping: []}
//   goals:                            # rules; a later rule wins for the same figure and bound
//     - {feedforward: [on], figures: {load_rms_error: {median_max: 0.05, worst_max: 0.08}}}
//     - {scenarios: [gentle], figures: {load_rms_error: {median_max: 0.03}}}
//   ratio_goals:                      # on the feedforward on/off ratios
//     - {figures: {load_rms_error: {median_max: 1.0}}}
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace dozer::config {
class Node;
}

namespace dozer::sweep {

// The seeds of a sweep: a YAML list `[1, 2, 3]` or a range `{from: 1, to: 20}` (inclusive;
// its config codec is in spec.cpp).
struct Seeds {
  std::vector<std::uint64_t> values;
};

// Assignments handed to dozer-sim as --control-set / --mapping-set / --scenario-set KEY=VALUE.
struct OverrideSet {
  std::vector<std::string> control;
  std::vector<std::string> mapping;
  std::vector<std::string> scenario;
  bool empty() const { return control.empty() && mapping.empty() && scenario.empty(); }
};

// Bounds on a figure's statistics over the seeds of a group (stats.hpp: median, p90, worst).
// `X_max: b` holds when X <= b, `X_min: b` when X >= b. Bools are 0/1 (`reached: {worst_min: 1}`:
// every run reached the target).
struct Bounds {
  std::optional<double> median_max, median_min;
  std::optional<double> p90_max, p90_min;
  std::optional<double> worst_max, worst_min;
  bool any() const {
    return median_max || median_min || p90_max || p90_min || worst_max || worst_min;
  }
};

// One goal rule: bounds per figure, for the groups it selects (an empty list selects all).
struct GoalRule {
  std::vector<std::string> scenarios;    // scenario names (file stems)
  std::vector<std::string> sets;         // set names ("baseline" included)
  std::vector<std::string> feedforward;  // "on" / "off"
  std::map<std::string, Bounds> figures;  // flattened summary names ("lidar_to_path_latency_ms.p99")
};

// A goal rule on the feedforward on/off ratios (stats.hpp Ratio): median_* bounds the ratio of
// the medians, p90_* and worst_* the paired per-seed ratios.
struct RatioGoalRule {
  std::vector<std::string> scenarios;
  std::vector<std::string> sets;
  std::map<std::string, Bounds> figures;
};

struct SweepSpec {
  std::vector<std::string> scenarios;  // scenario files, as dozer-sim --scenario takes them
  Seeds seeds;
  std::vector<std::string> feedforward = {"on", "off"};
  std::map<std::string, OverrideSet> sets;  // besides "baseline"; run in name order after it
  std::optional<double> pass_length;        // [m] dozer-sim --pass-length for every run
  std::string control_config = "config/control.yaml";
  std::string mapping_config = "config/mapping.yaml";
  std::vector<std::string> ratio_figures = {"load_rms_error", "zd_roughness"};
  std::vector<GoalRule> goals;
  std::vector<RatioGoalRule> ratio_goals;
};

void read(const config::Node& n, OverrideSet& s);
void read(const config::Node& n, Bounds& b);
void read(const config::Node& n, GoalRule& g);
void read(const config::Node& n, RatioGoalRule& g);
void read(const config::Node& n, SweepSpec& s);

// Reads and checks a spec (dozer::config::Error naming file, line, key and value). Beyond the
// per-key checks: at least one scenario and one seed, scenario names (stems) unique, goal rules
// name only scenarios, sets and modes of the spec, and every figure in a rule has a bound.
SweepSpec load_spec(const std::filesystem::path& file);
SweepSpec load_spec_string(std::string_view yaml, std::string_view name = "<string>");

// The name a scenario path goes by in the tables and folders: its file stem.
std::string scenario_name(const std::string& path);

// The set names of a spec in run order: "baseline", then the spec's sets in name order.
std::vector<std::string> set_names(const SweepSpec& spec);

// Seeds as the command line gives them: "1-20" (inclusive range), "1,2,7" or a mix "1-3,9".
// Throws std::invalid_argument naming the bad part.
std::vector<std::uint64_t> parse_seeds(std::string_view text);

// One run of the sweep.
struct Run {
  std::string scenario;       // name (stem)
  std::string scenario_path;  // as in the spec
  std::string set;
  std::string feedforward;    // "on" / "off"
  std::uint64_t seed = 0;
  std::filesystem::path dir;  // relative to the sweep's out folder: runs/<scenario>/<set>/ff-<ff>/seed-<n>
};

// Every combination, in the order the tables list them: scenario, set, feedforward, seed.
std::vector<Run> expand(const SweepSpec& spec);

// dozer-sim's arguments for a run (without argv[0]); `run_dir` is where its folder goes.
std::vector<std::string> sim_arguments(const SweepSpec& spec, const Run& run,
                                       const std::filesystem::path& run_dir);

}  // namespace dozer::sweep
