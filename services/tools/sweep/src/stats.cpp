#include "dozer/sweep/stats.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <tuple>

namespace dozer::sweep {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct DirectionEntry {
  std::string_view figure;
  Direction direction;
};

// The bad direction of every figure summary.json has (docs/results.md "Summary keys"). A figure
// not listed here is kUnknown: the tables give its max and min instead of a worst.
constexpr DirectionEntry kDirections[] = {
    {"distance_m", Direction::kLowerIsWorse},
    {"load_rms_error", Direction::kHigherIsWorse},
    {"load_max_overshoot", Direction::kHigherIsWorse},
    {"slip_max", Direction::kHigherIsWorse},
    {"full_slip_s", Direction::kHigherIsWorse},
    {"edge_rmse_m", Direction::kHigherIsWorse},
    {"edge_true_rmse_m", Direction::kHigherIsWorse},
    {"zd_roughness", Direction::kHigherIsWorse},
    {"valve_reversals_per_10m", Direction::kHigherIsWorse},
    {"spool_reversals_per_10m", Direction::kHigherIsWorse},
    {"soil_moved_m3", Direction::kLowerIsWorse},
    {"map_rmse_m", Direction::kHigherIsWorse},
    {"path_age_max_s", Direction::kHigherIsWorse},
    {"lidar_to_path_latency_ms.p50", Direction::kHigherIsWorse},
    {"lidar_to_path_latency_ms.p99", Direction::kHigherIsWorse},
    {"frame_to_path_latency_ms.p50", Direction::kHigherIsWorse},
    {"frame_to_path_latency_ms.p99", Direction::kHigherIsWorse},
    {"loop_overruns", Direction::kHigherIsWorse},
    {"loop_compute_us_p99", Direction::kHigherIsWorse},
    {"faults", Direction::kHigherIsWorse},
    {"fault_flags", Direction::kBits},
    {"fault_records", Direction::kHigherIsWorse},
    {"feedforward_off_s", Direction::kHigherIsWorse},
    {"reached", Direction::kLowerIsWorse},
    {"t_reached_s", Direction::kHigherIsWorse},        // later is worse
    {"distance_reached_m", Direction::kHigherIsWorse},  // farther is worse
    {"carrying", Direction::kLowerIsWorse},
    {"obstacle.stopped", Direction::kLowerIsWorse},
    {"obstacle.distance_at_stop_m", Direction::kLowerIsWorse},
    {"obstacle.min_distance_in_auto_m", Direction::kLowerIsWorse},
    {"obstacle.reengaged", Direction::kHigherIsWorse},
};

void flatten(const nlohmann::ordered_json& j, const std::string& prefix, std::vector<Figure>& out) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string name = prefix + it.key();
    if (it->is_object()) {
      flatten(*it, name + ".", out);
    } else if (it->is_boolean()) {
      out.push_back({name, it->get<bool>() ? 1.0 : 0.0, true});
    } else if (it->is_number()) {
      out.push_back({name, it->get<double>(), false});
    }
  }
}

double ratio_of(double on, double off) {
  if (off == 0.0) return on == 0.0 ? 1.0 : std::numeric_limits<double>::infinity();
  return on / off;
}

const Figure* find_figure(const RunRecord& r, const std::string& name) {
  for (const auto& f : r.figures)
    if (f.name == name) return &f;
  return nullptr;
}

template <class T>
bool selects(const std::vector<T>& list, const T& x) {
  return list.empty() || std::find(list.begin(), list.end(), x) != list.end();
}

// The bounds of `figure` for a group: per bound, the last rule that sets it.
struct Chosen {
  std::optional<double> median_max, median_min, p90_max, p90_min, worst_max, worst_min;
};
void take(Chosen& c, const Bounds& b) {
  if (b.median_max) c.median_max = b.median_max;
  if (b.median_min) c.median_min = b.median_min;
  if (b.p90_max) c.p90_max = b.p90_max;
  if (b.p90_min) c.p90_min = b.p90_min;
  if (b.worst_max) c.worst_max = b.worst_max;
  if (b.worst_min) c.worst_min = b.worst_min;
}

// Adds one result per bound in `c`; `stat(name)` gives the statistic a bound reads.
template <class Stat>
void judge(const Chosen& c, GoalResult base, Stat stat, std::vector<GoalResult>& out) {
  auto one = [&](const char* bound, const std::optional<double>& limit, const char* which, bool is_max) {
    if (!limit) return;
    GoalResult g = base;
    g.bound = bound;
    g.limit = *limit;
    if (!g.note.empty()) {
      g.value = kNaN;
      g.ok = false;
    } else {
      g.value = stat(which, is_max);
      g.ok = is_max ? g.value <= *limit : g.value >= *limit;  // NaN fails either way
    }
    out.push_back(std::move(g));
  };
  one("median_max", c.median_max, "median", true);
  one("median_min", c.median_min, "median", false);
  one("p90_max", c.p90_max, "p90", true);
  one("p90_min", c.p90_min, "p90", false);
  one("worst_max", c.worst_max, "worst", true);
  one("worst_min", c.worst_min, "worst", false);
}

}  // namespace

Direction direction_of(std::string_view figure) {
  for (const auto& e : kDirections)
    if (e.figure == figure) return e.direction;
  return Direction::kUnknown;
}

std::vector<Figure> parse_summary(std::string_view json) {
  nlohmann::ordered_json j;
  try {
    j = nlohmann::ordered_json::parse(json.begin(), json.end());
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(std::string("summary.json: ") + e.what());
  }
  if (!j.is_object()) throw std::invalid_argument("summary.json: not a JSON object");
  std::vector<Figure> out;
  flatten(j, "", out);
  return out;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const double h = static_cast<double>(v.size() - 1) * std::clamp(p, 0.0, 100.0) / 100.0;
  const auto lo = static_cast<std::size_t>(std::floor(h));
  if (lo + 1 >= v.size()) return v.back();
  return v[lo] + (h - static_cast<double>(lo)) * (v[lo + 1] - v[lo]);
}

const char* to_string(RunStatus s) {
  switch (s) {
    case RunStatus::kOk:
      return "ok";
    case RunStatus::kFailed:
      return "failed";
    case RunStatus::kCrashed:
      return "crashed";
    case RunStatus::kTimedOut:
      return "timeout";
    case RunStatus::kNoSummary:
      return "no-summary";
    case RunStatus::kNotRun:
      return "not-run";
  }
  return "?";
}

std::vector<Group> aggregate(const std::vector<RunRecord>& records) {
  std::vector<Group> groups;
  // Per group, per figure name (in first-seen order), the values of the successful runs.
  std::vector<std::vector<std::pair<Figure, std::vector<double>>>> values;
  for (const auto& r : records) {
    auto it = std::find_if(groups.begin(), groups.end(), [&](const Group& g) {
      return g.scenario == r.run.scenario && g.set == r.run.set && g.feedforward == r.run.feedforward;
    });
    if (it == groups.end()) {
      groups.push_back({r.run.scenario, r.run.set, r.run.feedforward, 0, 0, {}});
      values.emplace_back();
      it = groups.end() - 1;
    }
    auto& vals = values[static_cast<std::size_t>(it - groups.begin())];
    ++it->runs;
    if (r.status != RunStatus::kOk) {
      ++it->failed;
      continue;
    }
    for (const auto& f : r.figures) {
      auto v = std::find_if(vals.begin(), vals.end(), [&](const auto& e) { return e.first.name == f.name; });
      if (v == vals.end()) {
        vals.push_back({f, {}});
        v = vals.end() - 1;
      }
      v->second.push_back(f.value);
    }
  }
  for (std::size_t g = 0; g < groups.size(); ++g) {
    for (const auto& [fig, v] : values[g]) {
      FigureStats s;
      s.name = fig.name;
      s.is_bool = fig.is_bool;
      s.direction = direction_of(fig.name);
      s.n = v.size();
      s.median = percentile(v, 50.0);
      s.min = *std::min_element(v.begin(), v.end());
      s.max = *std::max_element(v.begin(), v.end());
      double sum = 0.0;
      for (double x : v) sum += x;
      s.mean = sum / static_cast<double>(v.size());
      switch (s.direction) {
        case Direction::kHigherIsWorse:
          s.p90 = percentile(v, 90.0);
          s.worst = s.max;
          break;
        case Direction::kLowerIsWorse:
          s.p90 = percentile(v, 10.0);
          s.worst = s.min;
          break;
        case Direction::kBits: {
          s.p90 = percentile(v, 90.0);
          std::uint64_t bits = 0;
          for (double x : v) bits |= static_cast<std::uint64_t>(std::llround(std::max(x, 0.0)));
          s.worst = static_cast<double>(bits);
          break;
        }
        case Direction::kUnknown:
          s.p90 = percentile(v, 90.0);
          s.worst = kNaN;
          break;
      }
      groups[g].figures.push_back(std::move(s));
    }
  }
  return groups;
}

std::vector<Ratio> ratios(const std::vector<RunRecord>& records, const std::vector<std::string>& figures) {
  // (scenario, set) in first-seen order, then per mode seed → value.
  std::vector<std::pair<std::string, std::string>> keys;
  std::map<std::tuple<std::string, std::string, std::string, std::string>, std::map<std::uint64_t, double>> by;
  std::set<std::tuple<std::string, std::string, std::string>> modes;  // (scenario, set, ff) run
  for (const auto& r : records) {
    const auto key = std::make_pair(r.run.scenario, r.run.set);
    if (std::find(keys.begin(), keys.end(), key) == keys.end()) keys.push_back(key);
    modes.insert({r.run.scenario, r.run.set, r.run.feedforward});
    if (r.status != RunStatus::kOk) continue;
    for (const auto& name : figures) {
      if (const Figure* f = find_figure(r, name))
        by[{r.run.scenario, r.run.set, name, r.run.feedforward}][r.run.seed] = f->value;
    }
  }
  std::vector<Ratio> out;
  for (const auto& [scenario, set] : keys) {
    for (const auto& name : figures) {
      if (!modes.count({scenario, set, "on"}) || !modes.count({scenario, set, "off"})) continue;
      static const std::map<std::uint64_t, double> kNone;
      const auto on_it = by.find({scenario, set, name, "on"});
      const auto off_it = by.find({scenario, set, name, "off"});
      const auto& on = on_it == by.end() ? kNone : on_it->second;
      const auto& off = off_it == by.end() ? kNone : off_it->second;
      Ratio q;
      q.scenario = scenario;
      q.set = set;
      q.figure = name;
      std::vector<double> von, voff, paired;
      for (const auto& [seed, v] : on) von.push_back(v);
      for (const auto& [seed, v] : off) voff.push_back(v);
      q.median_on = percentile(von, 50.0);
      q.median_off = percentile(voff, 50.0);
      q.ratio_of_medians = ratio_of(q.median_on, q.median_off);
      q.paired_worst = kNaN;
      for (const auto& [seed, v] : on) {
        const auto o = off.find(seed);
        if (o == off.end()) continue;
        const double r = ratio_of(v, o->second);
        paired.push_back(r);
        if (!(r <= q.paired_worst)) {  // first pair, or a larger ratio
          q.paired_worst = r;
          q.worst_seed = seed;
        }
      }
      q.pairs = paired.size();
      q.paired_median = percentile(paired, 50.0);
      q.paired_p90 = percentile(paired, 90.0);
      out.push_back(std::move(q));
    }
  }
  return out;
}

std::vector<GoalResult> check_goals(const SweepSpec& spec, const std::vector<Group>& groups,
                                    const std::vector<Ratio>& ratios) {
  std::vector<GoalResult> out;
  for (const auto& g : groups) {
    std::map<std::string, Chosen> chosen;
    std::vector<std::string> order;  // figures in the order rules first name them
    for (const auto& rule : spec.goals) {
      if (!selects(rule.scenarios, g.scenario) || !selects(rule.sets, g.set) ||
          !selects(rule.feedforward, g.feedforward))
        continue;
      for (const auto& [fig, b] : rule.figures) {
        if (chosen.find(fig) == chosen.end()) order.push_back(fig);
        take(chosen[fig], b);
      }
    }
    if (order.empty()) continue;
    if (g.failed > 0) {
      GoalResult f{g.scenario, g.set, g.feedforward, "runs", "failed_max", 0.0,
                   static_cast<double>(g.failed), false, std::to_string(g.failed) + " of " +
                                                            std::to_string(g.runs) + " runs failed"};
      out.push_back(std::move(f));
    }
    for (const auto& fig : order) {
      const auto s = std::find_if(g.figures.begin(), g.figures.end(), [&](const FigureStats& x) { return x.name == fig; });
      GoalResult base{g.scenario, g.set, g.feedforward, fig, "", 0.0, kNaN, false, ""};
      if (s == g.figures.end()) base.note = g.runs == g.failed ? "no run succeeded" : "no run has this figure";
      judge(chosen[fig], base,
            [&](const std::string& which, bool is_max) {
              if (which == "median") return s->median;
              if (which == "p90") return s->p90;
              // worst of a figure without a direction: max for a _max bound, min for a _min one
              if (s->direction == Direction::kUnknown) return is_max ? s->max : s->min;
              return s->worst;
            },
            out);
    }
  }
  // Ratio goals, per (scenario, set) that has ratios.
  std::vector<std::pair<std::string, std::string>> keys;
  for (const auto& q : ratios) {
    const auto k = std::make_pair(q.scenario, q.set);
    if (std::find(keys.begin(), keys.end(), k) == keys.end()) keys.push_back(k);
  }
  for (const auto& [scenario, set] : keys) {
    std::map<std::string, Chosen> chosen;
    std::vector<std::string> order;
    for (const auto& rule : spec.ratio_goals) {
      if (!selects(rule.scenarios, scenario) || !selects(rule.sets, set)) continue;
      for (const auto& [fig, b] : rule.figures) {
        if (chosen.find(fig) == chosen.end()) order.push_back(fig);
        take(chosen[fig], b);
      }
    }
    for (const auto& fig : order) {
      const auto q = std::find_if(ratios.begin(), ratios.end(), [&](const Ratio& x) {
        return x.scenario == scenario && x.set == set && x.figure == fig;
      });
      GoalResult base{scenario, set, "on/off", "ratio " + fig, "", 0.0, kNaN, false, ""};
      if (q == ratios.end() || q->pairs == 0) base.note = "no successful on/off pair";
      judge(chosen[fig], base,
            [&](const std::string& which, bool) {
              if (which == "median") return q->ratio_of_medians;
              if (which == "p90") return q->paired_p90;
              return q->paired_worst;
            },
            out);
    }
  }
  return out;
}

}  // namespace dozer::sweep
