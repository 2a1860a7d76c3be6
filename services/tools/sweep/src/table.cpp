#include "dozer/sweep/table.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace dozer::sweep {
namespace {

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

// Full precision for the CSV files (they are for further processing).
std::string csv_number(double v) {
  if (std::isnan(v)) return "";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char b[32];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

const char* direction_name(Direction d) {
  switch (d) {
    case Direction::kHigherIsWorse:
      return "higher-is-worse";
    case Direction::kLowerIsWorse:
      return "lower-is-worse";
    case Direction::kBits:
      return "bits";
    case Direction::kUnknown:
      return "unknown";
  }
  return "?";
}

std::string md_cell(const FigureStats& s) {
  if (s.is_bool) {
    const auto yes = static_cast<long>(std::llround(s.mean * static_cast<double>(s.n)));
    return std::to_string(yes) + "/" + std::to_string(s.n);
  }
  const std::string head = format_value(s.median) + " / " + format_value(s.p90) + " / ";
  if (s.direction == Direction::kUnknown) return head + "[" + format_value(s.min) + ", " + format_value(s.max) + "]";
  return head + format_value(s.worst);
}

}  // namespace

std::string format_value(double v) {
  if (std::isnan(v)) return "";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

std::string runs_csv(const std::vector<RunRecord>& records) {
  std::vector<std::string> names;  // every figure, in first-seen order
  for (const auto& r : records)
    for (const auto& f : r.figures)
      if (std::find(names.begin(), names.end(), f.name) == names.end()) names.push_back(f.name);
  std::ostringstream o;
  o << "scenario,set,ff,seed,status,exit,wall_s,log,detail";
  for (const auto& n : names) o << ',' << csv_field(n);
  o << '\n';
  for (const auto& r : records) {
    o << csv_field(r.run.scenario) << ',' << csv_field(r.run.set) << ',' << r.run.feedforward << ','
      << r.run.seed << ',' << to_string(r.status) << ',' << r.code << ',' << csv_number(r.wall_s) << ','
      << csv_field(r.log) << ',' << csv_field(r.detail);
    for (const auto& n : names) {
      o << ',';
      const auto f = std::find_if(r.figures.begin(), r.figures.end(), [&](const Figure& x) { return x.name == n; });
      if (f != r.figures.end()) o << csv_number(f->value);
    }
    o << '\n';
  }
  return o.str();
}

std::string table_csv(const std::vector<Group>& groups) {
  std::ostringstream o;
  o << "scenario,set,ff,figure,runs,failed,n,median,p90,worst,min,max,mean,direction\n";
  for (const auto& g : groups) {
    for (const auto& s : g.figures) {
      o << csv_field(g.scenario) << ',' << csv_field(g.set) << ',' << g.feedforward << ',' << csv_field(s.name)
        << ',' << g.runs << ',' << g.failed << ',' << s.n << ',' << csv_number(s.median) << ','
        << csv_number(s.p90) << ',' << csv_number(s.worst) << ',' << csv_number(s.min) << ','
        << csv_number(s.max) << ',' << csv_number(s.mean) << ',' << direction_name(s.direction) << '\n';
    }
  }
  return o.str();
}

std::string ratios_csv(const std::vector<Ratio>& ratios) {
  std::ostringstream o;
  o << "scenario,set,figure,median_on,median_off,ratio_of_medians,pairs,paired_median,paired_p90,paired_worst,"
       "worst_seed\n";
  for (const auto& q : ratios) {
    o << csv_field(q.scenario) << ',' << csv_field(q.set) << ',' << csv_field(q.figure) << ','
      << csv_number(q.median_on) << ',' << csv_number(q.median_off) << ',' << csv_number(q.ratio_of_medians)
      << ',' << q.pairs << ',' << csv_number(q.paired_median) << ',' << csv_number(q.paired_p90) << ','
      << csv_number(q.paired_worst) << ',' << (q.pairs ? std::to_string(q.worst_seed) : "") << '\n';
  }
  return o.str();
}

std::string goal_line(const GoalResult& g) {
  std::string where = g.scenario + " " + g.set + " ff " + g.feedforward;
  const bool is_max = g.bound.size() > 4 && g.bound.compare(g.bound.size() - 4, 4, "_max") == 0;
  const std::string stat = g.bound.substr(0, g.bound.find('_'));
  std::string line = std::string(g.ok ? "ok   " : "FAIL ") + where + ": " + g.figure + " " + stat + " ";
  if (!g.note.empty() && std::isnan(g.value)) return line + "(" + g.note + "), wanted " + (is_max ? "<= " : ">= ") + format_value(g.limit);
  line += format_value(g.value) + (g.ok ? (is_max ? " <= " : " >= ") : (is_max ? " > " : " < ")) + format_value(g.limit);
  if (!g.note.empty()) line += " (" + g.note + ")";
  return line;
}

std::string table_md(const std::vector<Group>& groups, const std::vector<Ratio>& ratios,
                     const std::vector<GoalResult>& goals, const MarkdownInfo& info) {
  std::ostringstream o;
  o << "## " << info.title << "\n\n";
  if (!info.command.empty()) o << "Made by `" << info.command << "`.";
  if (info.seeds) o << (info.command.empty() ? "" : " ") << info.seeds << " seeds per group.";
  if (!info.command.empty() || info.seeds) o << "\n\n";
  o << "Cells: median / p90 / worst over the seeds of a group (p90 and worst on the figure's bad side: "
       "the 90th percentile and the max where higher is worse, the 10th percentile and the min where "
       "lower is worse; fault_flags' worst is the OR of the runs; `[min, max]` for a figure without a "
       "direction). Bools: runs true / runs. Failed runs are left out of the statistics and counted in "
       "the `runs` row.\n\n";
  std::vector<std::string> scenarios;
  for (const auto& g : groups)
    if (std::find(scenarios.begin(), scenarios.end(), g.scenario) == scenarios.end()) scenarios.push_back(g.scenario);
  for (const auto& sc : scenarios) {
    std::vector<const Group*> gs;
    std::vector<std::string> names;
    for (const auto& g : groups) {
      if (g.scenario != sc) continue;
      gs.push_back(&g);
      for (const auto& f : g.figures)
        if (std::find(names.begin(), names.end(), f.name) == names.end()) names.push_back(f.name);
    }
    o << "### " << sc << "\n\n| figure |";
    for (const Group* g : gs) o << ' ' << g->set << " ff " << g->feedforward << " |";
    o << "\n|---|";
    for (std::size_t i = 0; i < gs.size(); ++i) o << "---|";
    o << "\n| runs (failed) |";
    for (const Group* g : gs) o << ' ' << g->runs << " (" << g->failed << ") |";
    o << '\n';
    for (const auto& n : names) {
      o << "| " << n << " |";
      for (const Group* g : gs) {
        const auto s = std::find_if(g->figures.begin(), g->figures.end(), [&](const FigureStats& x) { return x.name == n; });
        o << ' ' << (s == g->figures.end() ? std::string() : md_cell(*s)) << " |";
      }
      o << '\n';
    }
    o << '\n';
  }
  if (!ratios.empty()) {
    o << "### Feedforward on / off\n\n"
         "Ratio of the medians, and over the seeds both modes ran: the median, p90 and worst (max) of the "
         "per-seed ratio on/off, with the worst seed. Below 1: feedforward better than reactive-only.\n\n"
         "| scenario | set | figure | median on | median off | ratio of medians | paired median | paired p90 | "
         "paired worst (seed) | pairs |\n|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& q : ratios) {
      o << "| " << q.scenario << " | " << q.set << " | " << q.figure << " | " << format_value(q.median_on) << " | "
        << format_value(q.median_off) << " | " << format_value(q.ratio_of_medians) << " | "
        << format_value(q.paired_median) << " | " << format_value(q.paired_p90) << " | "
        << format_value(q.paired_worst);
      if (q.pairs) o << " (" << q.worst_seed << ")";
      o << " | " << q.pairs << " |\n";
    }
    o << '\n';
  }
  if (!goals.empty()) {
    const auto failed = std::count_if(goals.begin(), goals.end(), [](const GoalResult& g) { return !g.ok; });
    o << "### Goals\n\n" << goals.size() << " checked, " << failed << " failed.\n\n";
    for (const auto& g : goals)
      if (!g.ok) o << "- " << goal_line(g) << '\n';
    if (failed) o << '\n';
  }
  return o.str();
}

}  // namespace dozer::sweep
