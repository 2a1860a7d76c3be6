#include "dozer/closedloop/recording.hpp"

#include "dozer/closedloop/status_record.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <string_view>
#include <type_traits>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

namespace dozer::closedloop {

namespace fs = std::filesystem;
using nlohmann::json;

const char* to_string(RunKind k) { return k == RunKind::kInProcess ? "in-process" : "live"; }

namespace {

constexpr int kOperatorEngaged = 2;  // sim::OperatorMode::kEngaged (truth.csv `mode`)

[[noreturn]] void fail(const fs::path& file, std::size_t line, const std::string& what) {
  std::string msg = file.string();
  if (line > 0) msg += ":" + std::to_string(line);
  throw RunFolderError(msg + ": " + what);
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream in(s);
  while (std::getline(in, cur, sep)) out.push_back(cur);
  if (!s.empty() && s.back() == sep) out.emplace_back();
  return out;
}

// A CSV file with a header row, read by column name. Every value must be a number
// (strtod: "nan" and "inf" are numbers); `#` lines and blank lines are skipped.
class Csv {
 public:
  explicit Csv(const fs::path& file) : file_(file) {
    std::ifstream in(file);
    if (!in) fail(file, 0, "cannot open");
    std::string line;
    std::size_t n = 0;
    while (std::getline(in, line)) {
      ++n;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (line.empty() || line[0] == '#') continue;
      if (header_.empty()) {
        header_ = split(line, ',');
        continue;
      }
      lines_.push_back(n);
      rows_.push_back(split(line, ','));
    }
    if (header_.empty()) fail(file, 0, "empty (no header row)");
  }

  // Index of column `name`, or nothing when the file has none (an optional column).
  std::optional<std::size_t> find_column(const std::string& name) const {
    const auto it = std::find(header_.begin(), header_.end(), name);
    if (it == header_.end()) return std::nullopt;
    return static_cast<std::size_t>(it - header_.begin());
  }
  // Index of column `name`; throws naming the file and the missing column.
  std::size_t column(const std::string& name) const {
    const std::optional<std::size_t> c = find_column(name);
    if (!c) fail(file_, 1, "no column '" + name + "'");
    return *c;
  }
  std::size_t rows() const { return rows_.size(); }
  double get(std::size_t row, std::size_t col) const {
    const auto& r = rows_[row];
    if (col >= r.size()) {
      fail(file_, lines_[row], std::to_string(r.size()) + " values, column '" + header_[col] + "' missing");
    }
    const std::string& v = r[col];
    char* end = nullptr;
    errno = 0;
    const double x = std::strtod(v.c_str(), &end);
    if (v.empty() || end != v.c_str() + v.size() || errno == ERANGE) {
      fail(file_, lines_[row], "column '" + header_[col] + "': '" + v + "' is not a number");
    }
    return x;
  }
  const std::string& text(std::size_t row, std::size_t col) const {
    static const std::string kEmpty;
    return col < rows_[row].size() ? rows_[row][col] : kEmpty;
  }
  std::size_t line(std::size_t row) const { return lines_[row]; }

 private:
  fs::path file_;
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> rows_;
  std::vector<std::size_t> lines_;
};

void require_increasing_t(const fs::path& file, const Csv& csv, const std::vector<double>& t) {
  for (std::size_t i = 1; i < t.size(); ++i) {
    if (!(t[i] >= t[i - 1])) {
      fail(file, csv.line(i), "t " + std::to_string(t[i]) + " < previous " + std::to_string(t[i - 1]));
    }
  }
}

// JSON helpers for dozer-spy's output (docs/spy.md): NaN/±inf arrive as strings.
double number(const json& j, const char* key, const fs::path& file, std::size_t line) {
  const auto it = j.find(key);
  if (it == j.end()) fail(file, line, std::string("no key '") + key + "'");
  if (it->is_number()) return it->get<double>();
  if (it->is_string()) {
    const std::string s = it->get<std::string>();
    if (s == "nan") return std::numeric_limits<double>::quiet_NaN();
    if (s == "inf") return std::numeric_limits<double>::infinity();
    if (s == "-inf") return -std::numeric_limits<double>::infinity();
  }
  if (it->is_boolean()) return it->get<bool>() ? 1.0 : 0.0;
  fail(file, line, std::string("key '") + key + "': " + it->dump() + " is not a number");
}

const json& member(const json& j, const char* key, const fs::path& file, std::size_t line) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_object()) fail(file, line, std::string("no object '") + key + "'");
  return *it;
}

// Stamp of a builtin_interfaces/Time object [ns since the Unix epoch].
std::int64_t stamp_ns(const json& t, const fs::path& file, std::size_t line) {
  const double sec = number(t, "sec", file, line);
  const double nsec = number(t, "nanosec", file, line);
  return static_cast<std::int64_t>(sec) * 1000000000LL + static_cast<std::int64_t>(nsec);
}

// The `data` objects of a dozer-spy JSON-lines file, with their line numbers. A truncated last
// line (the spy stopped mid-write) is dropped; any other bad line is an error.
std::vector<std::pair<json, std::size_t>> read_jsonl(const fs::path& file) {
  std::ifstream in(file);
  if (!in) fail(file, 0, "cannot open");
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  std::vector<std::pair<json, std::size_t>> out;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].empty()) continue;
    json j = json::parse(lines[i], nullptr, false);
    if (j.is_discarded()) {
      if (i + 1 == lines.size()) break;
      fail(file, i + 1, "not a JSON object");
    }
    if (!j.is_object() || !j.contains("data") || !j["data"].is_object()) {
      fail(file, i + 1, "no 'data' object (not dozer-spy echo output)");
    }
    out.emplace_back(std::move(j["data"]), i + 1);
  }
  return out;
}

json read_json_file(const fs::path& file) {
  std::ifstream in(file);
  if (!in) fail(file, 0, "cannot open");
  json j = json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object()) fail(file, 0, "not a JSON object");
  return j;
}

double lerp(double a, double b, double w) { return a + w * (b - a); }

}  // namespace

RunKind detect_run_kind(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw RunFolderError(dir.string() + ": not a folder");
  if (fs::exists(dir / "control.csv", ec)) return RunKind::kInProcess;
  if (fs::exists(dir / "control-status.jsonl", ec)) return RunKind::kLive;
  throw RunFolderError(dir.string() +
                       ": not a run folder (neither control.csv of an in-process run nor "
                       "control-status.jsonl of a live run)");
}

std::vector<ControlRecord> load_control_csv(const fs::path& file) {
  const Csv csv(file);
  std::vector<std::optional<std::size_t>> cols;
  ControlRecord probe;
  for_each_column(probe, [&](const char* name, const auto&) {
    const bool optional = std::string_view(name) == "spool_true" || std::string_view(name) == "edge_sigma_z";
    cols.push_back(optional ? csv.find_column(name) : std::optional<std::size_t>(csv.column(name)));
  });
  std::vector<ControlRecord> rows(csv.rows());
  std::vector<double> t(csv.rows());
  for (std::size_t i = 0; i < csv.rows(); ++i) {
    ControlRecord& r = rows[i];
    std::size_t k = 0;
    for_each_column(r, [&](const char* name, auto& field) {
      const std::optional<std::size_t> c = cols[k++];
      if (!c) return;  // optional column absent: the field keeps its default
      const double v = csv.get(i, *c);
      using T = std::remove_reference_t<decltype(field)>;
      if constexpr (std::is_same_v<T, bool>) {
        field = v != 0.0;
      } else if constexpr (std::is_same_v<T, std::uint32_t>) {
        if (v < 0.0 || v > 4294967295.0) {
          fail(file, csv.line(i), std::string("column '") + name + "': " + csv.text(i, *c) + " is not a uint32");
        }
        field = static_cast<std::uint32_t>(v);
      } else if constexpr (std::is_integral_v<T>) {
        field = static_cast<T>(v);
      } else {
        field = v;
      }
    });
    t[i] = r.t;
  }
  require_increasing_t(file, csv, t);
  return rows;
}

std::vector<TruthRow> load_truth_csv(const fs::path& file) {
  const Csv csv(file);
  const std::size_t c_t = csv.column("t"), c_d = csv.column("distance"), c_x = csv.column("x"),
                    c_y = csv.column("y"), c_ex = csv.column("edge_x"), c_ey = csv.column("edge_y"),
                    c_ez = csv.column("edge_z"), c_soil = csv.column("soil_moved"), c_mode = csv.column("mode");
  const std::optional<std::size_t> c_spool = csv.find_column("spool");
  std::vector<TruthRow> rows(csv.rows());
  std::vector<double> t(csv.rows());
  for (std::size_t i = 0; i < csv.rows(); ++i) {
    TruthRow& r = rows[i];
    r.t = t[i] = csv.get(i, c_t);
    r.distance = csv.get(i, c_d);
    r.x = csv.get(i, c_x);
    r.y = csv.get(i, c_y);
    r.edge_x = csv.get(i, c_ex);
    r.edge_y = csv.get(i, c_ey);
    r.edge_z = csv.get(i, c_ez);
    r.soil_moved = csv.get(i, c_soil);
    r.spool = c_spool ? csv.get(i, *c_spool) : 0.0;
    r.mode = static_cast<int>(csv.get(i, c_mode));
  }
  require_increasing_t(file, csv, t);
  return rows;
}

std::vector<ProfileRow> load_profile_csv(const fs::path& file) {
  const Csv csv(file);
  const std::size_t c_s = csv.column("s"), c_x = csv.column("x"), c_y = csv.column("y"),
                    c_z = csv.column("z_surface"), c_f = csv.column("z_frozen");
  std::vector<ProfileRow> rows(csv.rows());
  for (std::size_t i = 0; i < csv.rows(); ++i) {
    rows[i] = {csv.get(i, c_s), csv.get(i, c_x), csv.get(i, c_y), csv.get(i, c_z), csv.get(i, c_f)};
  }
  return rows;
}

std::vector<MapCell> load_map_csv(const fs::path& file) {
  const Csv csv(file);
  const std::size_t c_x = csv.column("x"), c_y = csv.column("y"), c_z = csv.column("z"),
                    c_v = csv.column("variance"), c_n = csv.column("count");
  std::vector<MapCell> cells(csv.rows());
  for (std::size_t i = 0; i < csv.rows(); ++i) {
    const double n = csv.get(i, c_n);
    if (n < 0.0) fail(file, csv.line(i), "column 'count': " + csv.text(i, c_n) + " is negative");
    cells[i] = {csv.get(i, c_x), csv.get(i, c_y), csv.get(i, c_z), csv.get(i, c_v), static_cast<std::uint32_t>(n)};
  }
  return cells;
}

TruthRow truth_at(const std::vector<TruthRow>& truth, double t) {
  if (t <= truth.front().t) return truth.front();
  if (t >= truth.back().t) return truth.back();
  const auto it = std::lower_bound(truth.begin(), truth.end(), t,
                                   [](const TruthRow& r, double v) { return r.t < v; });
  const TruthRow& b = *it;
  const TruthRow& a = *(it - 1);
  const double dt = b.t - a.t;
  const double w = dt > 0.0 ? (t - a.t) / dt : 0.0;
  TruthRow r;
  r.t = t;
  r.distance = lerp(a.distance, b.distance, w);
  r.x = lerp(a.x, b.x, w);
  r.y = lerp(a.y, b.y, w);
  r.edge_x = lerp(a.edge_x, b.edge_x, w);
  r.edge_y = lerp(a.edge_y, b.edge_y, w);
  r.edge_z = lerp(a.edge_z, b.edge_z, w);
  r.soil_moved = lerp(a.soil_moved, b.soil_moved, w);
  r.spool = lerp(a.spool, b.spool, w);
  r.mode = w >= 1.0 ? b.mode : a.mode;  // the operator's mode holds until the next row
  return r;
}

namespace {

void load_common(RunRecording& rec, const fs::path& truth_dir) {
  std::error_code ec;
  if (fs::exists(truth_dir / "truth.csv", ec)) rec.truth = load_truth_csv(truth_dir / "truth.csv");
  if (fs::exists(truth_dir / "profile_before.csv", ec)) {
    rec.profile_before = load_profile_csv(truth_dir / "profile_before.csv");
  }
  if (fs::exists(truth_dir / "profile_after.csv", ec)) {
    rec.profile_after = load_profile_csv(truth_dir / "profile_after.csv");
  }
  if (fs::exists(truth_dir / "meta.json", ec)) {
    const json meta = read_json_file(truth_dir / "meta.json");
    if (meta.contains("scenario") && meta["scenario"].is_string()) rec.scenario = meta["scenario"].get<std::string>();
    if (meta.contains("epoch_ns") && meta["epoch_ns"].is_number_integer()) {
      rec.epoch_ns = meta["epoch_ns"].get<std::int64_t>();
    }
  }
}

// In-process: the figures whose per-cycle series only the runner had come from its summary.json.
void carry_from_summary(RunRecording& rec) {
  const fs::path file = rec.dir / "summary.json";
  std::error_code ec;
  if (!fs::exists(file, ec)) {
    rec.notes.emplace_back("soil_moved_m3, map_rmse_m, lidar_to_path_latency_ms, loop_overruns, "
                           "loop_compute_us_p99: no summary.json; from control.csv's 20 ms samples or 0");
    return;
  }
  const json j = read_json_file(file);
  auto get = [&](const char* key) -> std::optional<double> {
    if (!j.contains(key)) return std::nullopt;
    return number(j, key, file, 0);
  };
  auto note = [&](const char* key) { rec.notes.push_back(std::string(key) + ": from the run's summary.json (no per-cycle series in the folder)"); };
  if ((rec.overrides.soil_moved_m3 = get("soil_moved_m3"))) note("soil_moved_m3");
  if ((rec.overrides.map_rmse_m = get("map_rmse_m"))) note("map_rmse_m");
  if (j.contains("lidar_to_path_latency_ms") && j["lidar_to_path_latency_ms"].is_object()) {
    const json& l = j["lidar_to_path_latency_ms"];
    rec.overrides.latency_p50_ms = number(l, "p50", file, 0);
    rec.overrides.latency_p99_ms = number(l, "p99", file, 0);
    note("lidar_to_path_latency_ms");
  }
  // Figures of the run itself that no file of the folder has the series of: carried as they are.
  if (j.contains("frame_to_path_latency_ms") && j["frame_to_path_latency_ms"].is_object()) {
    const json& l = j["frame_to_path_latency_ms"];
    rec.overrides.frame_latency_p50_ms = number(l, "p50", file, 0);
    rec.overrides.frame_latency_p99_ms = number(l, "p99", file, 0);
    note("frame_to_path_latency_ms");
  }
  if (j.contains("worksite") && j["worksite"].is_object()) {
    rec.overrides.worksite_json = j["worksite"].dump();
    note("worksite");
  }
  if (j.contains("design") && j["design"].is_object()) {  // the final surface vs the design (design_figures.hpp)
    rec.overrides.design_json = j["design"].dump();
    note("design");
  }
  if (const auto v = get("loop_overruns")) {
    rec.overrides.loop_overruns = static_cast<std::uint64_t>(*v);
    note("loop_overruns");
  }
  if ((rec.overrides.loop_compute_us_p99 = get("loop_compute_us_p99"))) note("loop_compute_us_p99");
}

void load_in_process(RunRecording& rec) {
  rec.series.rows = load_control_csv(rec.dir / "control.csv");
  for (const ControlRecord& r : rec.series.rows) rec.series.compute_us.push_back(r.compute_us);
  load_common(rec, rec.dir);
  std::error_code ec;
  if (fs::exists(rec.dir / "paths.csv", ec)) {
    const Csv csv(rec.dir / "paths.csv");
    const std::size_t c_t = csv.column("t"), c_seq = csv.column("seq"), c_valid = csv.column("valid");
    for (std::size_t i = 0; i < csv.rows(); ++i) {
      PathRecord p;
      p.t = csv.get(i, c_t);
      p.seq = static_cast<std::uint64_t>(csv.get(i, c_seq));
      p.valid = csv.get(i, c_valid) != 0.0;
      rec.paths.push_back(p);
    }
  }
  carry_from_summary(rec);
}

void load_live(RunRecording& rec) {
  const fs::path sim = rec.dir / "sim";
  load_common(rec, sim);
  if (rec.truth.empty()) throw RunFolderError((sim / "truth.csv").string() + ": missing (live runs need the simulator's truth)");
  if (rec.epoch_ns == 0) throw RunFolderError((sim / "meta.json").string() + ": missing or without epoch_ns");
  const auto to_t = [&](std::int64_t ns) { return static_cast<double>(ns - rec.epoch_ns) * 1e-9; };

  // Nominal paths first: the path age of each status row needs them.
  std::error_code ec;
  const fs::path path_file = rec.dir / "nominal-path.jsonl";
  if (fs::exists(path_file, ec)) {
    for (const auto& row : read_jsonl(path_file)) {
      const json& d = row.first;
      const std::size_t line = row.second;
      PathRecord p;
      p.t = to_t(stamp_ns(member(member(d, "header", path_file, line), "stamp", path_file, line), path_file, line));
      p.seq = static_cast<std::uint64_t>(number(d, "seq", path_file, line));
      p.valid = number(d, "valid", path_file, line) != 0.0;
      p.newest_lidar_t = to_t(stamp_ns(member(d, "newest_lidar_stamp", path_file, line), path_file, line));
      if (!rec.paths.empty() && rec.paths.back().seq == p.seq) continue;  // latched sample seen again
      rec.paths.push_back(p);
    }
    std::stable_sort(rec.paths.begin(), rec.paths.end(), [](const PathRecord& a, const PathRecord& b) { return a.t < b.t; });
  } else {
    rec.notes.emplace_back("path_age_max_s, lidar_to_path_latency_ms: no nominal-path.jsonl");
  }
  // FrameLatencyTimer's rule, and only for paths fitted while the simulator ran: the last fit
  // after its end holds the final frames, which simply waited for the 1 Hz fit.
  FrameLatencyTimer latency;
  const double sim_end = rec.truth.back().t;  // truth is required for live runs (above)
  for (const PathRecord& p : rec.paths) {
    if (p.t > sim_end) continue;
    latency.on_path(p.t, p.newest_lidar_t, p.valid, rec.series.lidar_to_path_latency);
  }
  if (!rec.series.lidar_to_path_latency.empty()) {
    rec.notes.emplace_back("lidar_to_path_latency_ms: path stamp (publish) − newest_lidar_stamp, without the "
                           "DDS hop to dozer-control");
  }

  const fs::path vehicle_file = rec.dir / "vehicle-state.jsonl";
  if (fs::exists(vehicle_file, ec)) {
    for (const auto& row : read_jsonl(vehicle_file)) {
      const json& d = row.first;
      const std::size_t line = row.second;
      EdgeEstimate e;
      e.t = to_t(stamp_ns(member(member(d, "header", vehicle_file, line), "stamp", vehicle_file, line), vehicle_file, line));
      const json& p = member(member(d, "pose_IE", vehicle_file, line), "position", vehicle_file, line);
      e.x = number(p, "x", vehicle_file, line);
      e.y = number(p, "y", vehicle_file, line);
      e.z = number(p, "z", vehicle_file, line);
      e.localization = static_cast<int>(number(d, "localization_status", vehicle_file, line));
      rec.edge_estimates.push_back(e);
    }
    std::stable_sort(rec.edge_estimates.begin(), rec.edge_estimates.end(),
                     [](const EdgeEstimate& a, const EdgeEstimate& b) { return a.t < b.t; });
  }

  const fs::path status_file = rec.dir / "control-status.jsonl";
  struct Status {
    std::uint64_t cycle;
    ControlRecord r;
    double overruns;
    std::int64_t path_lidar_ns, path_taken_ns;  // ControlStatus path_lidar_stamp, path_taken_stamp (0: none)
  };
  std::vector<Status> st;
  for (const auto& row : read_jsonl(status_file)) {
    const json& d = row.first;
    const std::size_t line = row.second;
    const auto num = [&](const char* k) { return number(d, k, status_file, line); };
    Status s{};
    s.cycle = static_cast<std::uint64_t>(num("cycle"));
    ControlRecord& r = s.r;
    r.t = to_t(stamp_ns(member(member(d, "header", status_file, line), "stamp", status_file, line), status_file, line));
    for_each_status_field([&](const char* name, auto member, auto) {
      using T = std::remove_reference_t<decltype(r.*member)>;
      if constexpr (std::is_same_v<T, bool>) {
        r.*member = num(name) != 0.0;
      } else {
        r.*member = static_cast<T>(num(name));
      }
    });
    s.overruns = num("loop_overruns");
    // Written by dozer-control since the path-latency fields (absent in older recordings).
    if (d.contains("path_taken_stamp") && d.contains("path_lidar_stamp")) {
      s.path_taken_ns = stamp_ns(member(d, "path_taken_stamp", status_file, line), status_file, line);
      s.path_lidar_ns = stamp_ns(member(d, "path_lidar_stamp", status_file, line), status_file, line);
    }
    st.push_back(s);
  }
  if (st.empty()) throw RunFolderError(status_file.string() + ": no ControlStatus samples");
  std::stable_sort(st.begin(), st.end(), [](const Status& a, const Status& b) { return a.cycle < b.cycle; });
  st.erase(std::unique(st.begin(), st.end(), [](const Status& a, const Status& b) { return a.cycle == b.cycle; }),
           st.end());

  // Where dozer-control says when it took each path into use, that is the latency: lidar frame →
  // path in use, the DDS hop and the loop's pick-up included (FrameLatencyTimer's rule, while the
  // simulator ran). It replaces the publish-time figure above.
  {
    FrameLatencyTimer taken;
    std::vector<double> in_use;
    std::int64_t last_taken = 0;
    for (const Status& s : st) {
      if (s.path_taken_ns == 0 || s.path_taken_ns == last_taken) continue;
      last_taken = s.path_taken_ns;
      if (to_t(s.path_taken_ns) > sim_end) continue;
      taken.on_path(to_t(s.path_taken_ns), to_t(s.path_lidar_ns), true, in_use);
    }
    if (!in_use.empty()) {
      rec.series.lidar_to_path_latency = std::move(in_use);
      std::erase_if(rec.notes, [](const std::string& n) { return n.rfind("lidar_to_path_latency_ms", 0) == 0; });
      rec.notes.emplace_back("lidar_to_path_latency_ms: ControlStatus path_taken_stamp − path_lidar_stamp (the cycle "
                             "dozer-control took the path into use)");
    }
  }

  std::size_t k = 0;  // newest valid path at or before t
  const PathRecord* in_use = nullptr;
  for (const Status& s : st) {
    ControlRecord r = s.r;
    const TruthRow tr = truth_at(rec.truth, r.t);
    r.distance = tr.distance;
    r.engaged = tr.mode == kOperatorEngaged;
    r.z_edge_true = tr.edge_z;
    r.spool_true = tr.spool;
    while (k < rec.paths.size() && rec.paths[k].t <= r.t) {
      if (rec.paths[k].valid) in_use = &rec.paths[k];
      ++k;
    }
    r.path_age = in_use != nullptr ? r.t - in_use->t : 0.0;
    if (!rec.series.rows.empty() && r.t < rec.series.rows.back().t) continue;  // stamps must increase
    rec.series.rows.push_back(r);
    rec.series.compute_us.push_back(r.compute_us);
  }
  rec.overrides.loop_overruns = static_cast<std::uint64_t>(std::max(0.0, st.back().overruns - st.front().overruns));
  rec.notes.emplace_back("loop_overruns: the ControlStatus counter, last − first sample");
  rec.notes.emplace_back("loop_compute_us_p99: of ControlStatus loop_compute_us (max over each 4 cycles)");
  rec.overrides.soil_moved_m3 = rec.truth.back().soil_moved - rec.truth.front().soil_moved;
  rec.notes.emplace_back("soil_moved_m3: sim/truth.csv soil_moved, last − first row");
  rec.notes.emplace_back("map_rmse_m: not available in a live run (no true surface recorded)");
}

}  // namespace

RunRecording load_run(const fs::path& dir, double s0, double period) {
  RunRecording rec;
  rec.kind = detect_run_kind(dir);
  rec.dir = dir;
  rec.series.s0 = s0;
  rec.series.period = period;
  if (rec.kind == RunKind::kInProcess) {
    load_in_process(rec);
  } else {
    load_live(rec);
  }
  std::error_code ec;
  if (fs::exists(dir / "volumes.csv", ec)) rec.volumes = read_volumes_csv(dir / "volumes.csv");
  return rec;
}

Summary summarize(const RunRecording& rec) {
  Summary s = compute_summary(rec.series);
  const SummaryOverrides& o = rec.overrides;
  if (o.soil_moved_m3) s.soil_moved_m3 = *o.soil_moved_m3;
  if (o.map_rmse_m) s.map_rmse_m = *o.map_rmse_m;
  if (o.latency_p50_ms) s.latency_p50_ms = *o.latency_p50_ms;
  if (o.latency_p99_ms) s.latency_p99_ms = *o.latency_p99_ms;
  if (o.frame_latency_p50_ms && o.frame_latency_p99_ms) {
    s.has_frame_latency = true;
    s.frame_latency_p50_ms = *o.frame_latency_p50_ms;
    s.frame_latency_p99_ms = *o.frame_latency_p99_ms;
  }
  if (!o.worksite_json.empty()) s.worksite_json = o.worksite_json;
  if (!o.design_json.empty()) s.design_json = o.design_json;
  if (o.loop_overruns) s.loop_overruns = *o.loop_overruns;
  if (o.loop_compute_us_p99) s.loop_compute_us_p99 = *o.loop_compute_us_p99;
  s.volumes = summarize_volumes(rec.volumes);
  return s;
}

}  // namespace dozer::closedloop
