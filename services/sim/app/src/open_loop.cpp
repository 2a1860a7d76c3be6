#include "dozer/sim/open_loop.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace dozer::sim {

namespace fs = std::filesystem;

std::optional<double> OpenLoopScript::command(double t, double distance) const {
  const double k = key == Key::kTime ? t : distance;
  if (rows.empty() || k < rows.front()[0]) return std::nullopt;
  auto it = std::upper_bound(rows.begin(), rows.end(), k,
                             [](double v, const std::array<double, 2>& r) { return v < r[0]; });
  return (*(it - 1))[1];
}

namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r'))
    s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

double parse_number(std::string_view s, const std::string& where) {
  s = trim(s);
  double v = 0.0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc{} || end != s.data() + s.size() || !std::isfinite(v)) {
    throw std::invalid_argument(where + ": '" + std::string(s) + "' is not a number");
  }
  return v;
}

}  // namespace

OpenLoopScript parse_open_loop(std::string_view csv, const std::string& name) {
  OpenLoopScript script;
  bool have_header = false;
  int line_no = 0;
  while (!csv.empty()) {
    const auto nl = csv.find('\n');
    std::string_view line = trim(csv.substr(0, nl));
    csv = nl == std::string_view::npos ? std::string_view{} : csv.substr(nl + 1);
    ++line_no;
    if (line.empty() || line.front() == '#') continue;
    const std::string where = name + ":" + std::to_string(line_no);
    const auto comma = line.find(',');
    if (comma == std::string_view::npos || line.find(',', comma + 1) != std::string_view::npos) {
      throw std::invalid_argument(where + ": expected two comma-separated columns");
    }
    const std::string_view a = trim(line.substr(0, comma));
    const std::string_view b = trim(line.substr(comma + 1));
    if (!have_header) {
      if (a == "t" && b == "u") {
        script.key = OpenLoopScript::Key::kTime;
      } else if (a == "distance" && b == "u") {
        script.key = OpenLoopScript::Key::kDistance;
      } else {
        throw std::invalid_argument(where + ": header must be 't,u' or 'distance,u', got '" +
                                    std::string(line) + "'");
      }
      have_header = true;
      continue;
    }
    const double k = parse_number(a, where);
    const double u = parse_number(b, where);
    if (u < -1.0 || u > 1.0) {
      throw std::invalid_argument(where + ": u = " + std::string(b) + " out of range [-1, 1]");
    }
    if (k < 0.0) throw std::invalid_argument(where + ": key " + std::string(a) + " must be >= 0");
    if (!script.rows.empty() && k <= script.rows.back()[0]) {
      throw std::invalid_argument(where + ": key " + std::string(a) + " must increase");
    }
    script.rows.push_back({k, u});
  }
  if (!have_header) throw std::invalid_argument(name + ": empty open-loop script (no header)");
  if (script.rows.empty()) throw std::invalid_argument(name + ": open-loop script has no rows");
  return script;
}

OpenLoopScript load_open_loop(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw std::invalid_argument(file.string() + ": cannot open the open-loop script");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_open_loop(ss.str(), file.string());
}

}  // namespace dozer::sim
