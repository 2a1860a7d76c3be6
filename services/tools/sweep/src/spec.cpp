#include "dozer/sweep/spec.hpp"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <set>
#include <stdexcept>

#include "dozer/config/config.hpp"

namespace dozer::sweep {
namespace {

struct SeedRange {
  std::uint64_t from = 0;
  std::uint64_t to = 0;
};
void read(const config::Node& n, SeedRange& r) {
  n.require("from", r.from);
  n.require("to", r.to);
  n.expect(r.to >= r.from, "to", "must be >= from");
  n.expect(r.to - r.from < 100000, "to", "more than 100000 seeds");
}

// A name that becomes a folder name (runs/<scenario>/<set>/...).
bool folder_name(const std::string& s) {
  return !s.empty() && s != "." && s != ".." &&
         std::all_of(s.begin(), s.end(), [](char c) {
           return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                  c == '_' || c == '-' || c == '.';
         });
}

auto assignment_check() {
  return config::Each{config::Check{[](const std::string& a) {
                                      const auto eq = a.find('=');
                                      return eq != std::string::npos && eq > 0;
                                    },
                                    "expected key.path=value"}};
}

}  // namespace
}  // namespace dozer::sweep

// Seeds: a sequence of seeds or a {from, to} map.
namespace dozer::config::detail {
template <>
struct Codec<sweep::Seeds> {
  static void decode(const Value& v, sweep::Seeds& out) {
    if (v.node().IsSequence()) {
      Codec<std::vector<std::uint64_t>>::decode(v, out.values);
      return;
    }
    if (v.node().IsMap()) {
      sweep::SeedRange r;
      Codec<sweep::SeedRange>::decode(v, r);
      out.values.clear();
      for (std::uint64_t s = r.from; s <= r.to; ++s) out.values.push_back(s);
      return;
    }
    v.fail("expected a list of seeds [1, 2, 3] or a range {from: 1, to: 20}");
  }
  static YAML::Node encode(const sweep::Seeds& s) {
    return Codec<std::vector<std::uint64_t>>::encode(s.values);
  }
};
}  // namespace dozer::config::detail

namespace dozer::sweep {

void read(const config::Node& n, OverrideSet& s) {
  n.get("control", s.control, assignment_check());
  n.get("mapping", s.mapping, assignment_check());
  n.get("scenario", s.scenario, assignment_check());
}

void read(const config::Node& n, Bounds& b) {
  n.get("median_max", b.median_max);
  n.get("median_min", b.median_min);
  n.get("p90_max", b.p90_max);
  n.get("p90_min", b.p90_min);
  n.get("worst_max", b.worst_max);
  n.get("worst_min", b.worst_min);
}

// After the bounds were read (their unknown keys reported first): each figure has one.
static void expect_bounds(const config::Node& n, const std::map<std::string, Bounds>& figures) {
  for (const auto& [fig, b] : figures)
    n.expect(b.any(), "figures", "'" + fig + "': a goal needs a bound: median_max/min, p90_max/min or worst_max/min");
}

void read(const config::Node& n, GoalRule& g) {
  n.get("scenarios", g.scenarios);
  n.get("sets", g.sets);
  n.get("feedforward", g.feedforward, config::Each{config::OneOf{"on", "off"}});
  n.require("figures", g.figures, config::non_empty());
  expect_bounds(n, g.figures);
}

void read(const config::Node& n, RatioGoalRule& g) {
  n.get("scenarios", g.scenarios);
  n.get("sets", g.sets);
  n.require("figures", g.figures, config::non_empty());
  expect_bounds(n, g.figures);
}

void read(const config::Node& n, SweepSpec& s) {
  n.require("scenarios", s.scenarios, config::non_empty(), config::Each{config::non_empty()});
  n.require("seeds", s.seeds);
  n.expect(n.writing() || !s.seeds.values.empty(), "seeds", "must not be empty");
  n.get("feedforward", s.feedforward, config::non_empty(),
        config::Each{config::OneOf{"on", "off"}});
  n.get("sets", s.sets);
  n.get("pass_length", s.pass_length, config::positive());
  n.get("control_config", s.control_config, config::non_empty());
  n.get("mapping_config", s.mapping_config, config::non_empty());
  n.get("ratio_figures", s.ratio_figures, config::Each{config::non_empty()});
  n.get("goals", s.goals);
  n.get("ratio_goals", s.ratio_goals);
  if (n.writing()) return;

  std::set<std::string> names;
  for (const auto& p : s.scenarios) {
    const std::string name = scenario_name(p);
    n.expect(folder_name(name), "scenarios",
             "'" + p + "': the file name must be letters, digits, '_', '-', '.'");
    n.expect(names.insert(name).second, "scenarios", "two scenarios named '" + name + "'");
  }
  for (const auto& [name, set] : s.sets) {
    n.expect(folder_name(name), "sets", "'" + name + "': expected a name of letters, digits, '_', '-', '.'");
    n.expect(name != "baseline", "sets", "'baseline' is the set without overrides, always run; name yours otherwise");
  }
  std::set<std::uint64_t> seeds;
  for (auto v : s.seeds.values) n.expect(seeds.insert(v).second, "seeds", "seed " + std::to_string(v) + " twice");
  const std::vector<std::string> sets = set_names(s);
  auto check_scope = [&](const char* key, std::size_t i, const std::vector<std::string>& scen,
                         const std::vector<std::string>& st) {
    const std::string where = std::string(key) + "[" + std::to_string(i) + "]";
    for (const auto& x : scen)
      n.expect(names.count(x) > 0, key, where + ".scenarios: '" + x + "' is not a scenario of this spec");
    for (const auto& x : st)
      n.expect(std::find(sets.begin(), sets.end(), x) != sets.end(), key,
               where + ".sets: '" + x + "' is not a set of this spec");
  };
  for (std::size_t i = 0; i < s.goals.size(); ++i) {
    check_scope("goals", i, s.goals[i].scenarios, s.goals[i].sets);
    for (const auto& f : s.goals[i].feedforward)
      n.expect(std::find(s.feedforward.begin(), s.feedforward.end(), f) != s.feedforward.end(), "goals",
               "goals[" + std::to_string(i) + "].feedforward: '" + f + "' is not run by this spec");
  }
  for (std::size_t i = 0; i < s.ratio_goals.size(); ++i) {
    check_scope("ratio_goals", i, s.ratio_goals[i].scenarios, s.ratio_goals[i].sets);
    for (const auto& [fig, b] : s.ratio_goals[i].figures)
      n.expect(std::find(s.ratio_figures.begin(), s.ratio_figures.end(), fig) != s.ratio_figures.end(),
               "ratio_goals", "ratio_goals[" + std::to_string(i) + "]: '" + fig + "' is not in ratio_figures");
  }
}

SweepSpec load_spec(const std::filesystem::path& file) { return config::load_file<SweepSpec>(file); }

SweepSpec load_spec_string(std::string_view yaml, std::string_view name) {
  return config::load_string<SweepSpec>(yaml, name);
}

std::string scenario_name(const std::string& path) { return std::filesystem::path(path).stem().string(); }

std::vector<std::string> set_names(const SweepSpec& spec) {
  std::vector<std::string> out{"baseline"};
  for (const auto& [name, set] : spec.sets) out.push_back(name);
  return out;
}

std::vector<std::uint64_t> parse_seeds(std::string_view text) {
  auto number = [&](std::string_view part) {
    std::uint64_t v = 0;
    const auto [p, ec] = std::from_chars(part.data(), part.data() + part.size(), v);
    if (ec != std::errc{} || p != part.data() + part.size() || part.empty())
      throw std::invalid_argument("seeds '" + std::string(text) + "': '" + std::string(part) +
                                  "' is not a seed (expected e.g. 1-20 or 1,2,7)");
    return v;
  };
  std::vector<std::uint64_t> out;
  std::set<std::uint64_t> seen;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = text.find(',', start);
    const std::string_view part = text.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    const std::size_t dash = part.find('-');
    std::uint64_t a = 0, b = 0;
    if (dash == std::string_view::npos) {
      a = b = number(part);
    } else {
      a = number(part.substr(0, dash));
      b = number(part.substr(dash + 1));
      if (b < a || b - a >= 100000)
        throw std::invalid_argument("seeds '" + std::string(text) + "': range '" + std::string(part) +
                                    "' must go up, by fewer than 100000");
    }
    for (std::uint64_t s = a; s <= b; ++s) {
      if (!seen.insert(s).second)
        throw std::invalid_argument("seeds '" + std::string(text) + "': seed " + std::to_string(s) + " twice");
      out.push_back(s);
    }
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

std::vector<Run> expand(const SweepSpec& spec) {
  std::vector<Run> runs;
  for (const auto& path : spec.scenarios) {
    const std::string name = scenario_name(path);
    for (const auto& set : set_names(spec)) {
      for (const auto& ff : spec.feedforward) {
        for (const auto seed : spec.seeds.values) {
          Run r;
          r.scenario = name;
          r.scenario_path = path;
          r.set = set;
          r.feedforward = ff;
          r.seed = seed;
          r.dir = std::filesystem::path("runs") / name / set / ("ff-" + ff) / ("seed-" + std::to_string(seed));
          runs.push_back(std::move(r));
        }
      }
    }
  }
  return runs;
}

std::vector<std::string> sim_arguments(const SweepSpec& spec, const Run& run,
                                       const std::filesystem::path& run_dir) {
  std::vector<std::string> a{"--in-process",     "--scenario",       run.scenario_path,
                             "--seed",           std::to_string(run.seed),
                             "--feedforward",    run.feedforward,
                             "--control-config", spec.control_config,
                             "--mapping-config", spec.mapping_config,
                             "--out",            run_dir.string()};
  if (spec.pass_length) {
    char b[32];
    std::snprintf(b, sizeof b, "%.17g", *spec.pass_length);
    a.insert(a.end(), {"--pass-length", b});
  }
  const auto it = spec.sets.find(run.set);
  if (it != spec.sets.end()) {
    for (const auto& s : it->second.control) a.insert(a.end(), {"--control-set", s});
    for (const auto& s : it->second.mapping) a.insert(a.end(), {"--mapping-set", s});
    for (const auto& s : it->second.scenario) a.insert(a.end(), {"--scenario-set", s});
  }
  return a;
}

}  // namespace dozer::sweep
