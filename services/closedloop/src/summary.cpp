#include "dozer/closedloop/summary.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "dozer/control/blade_law.hpp"
#include "dozer/control/modes.hpp"

namespace dozer::closedloop {

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double rank = std::ceil(p / 100.0 * static_cast<double>(v.size()));
  const std::size_t k = rank < 1.0 ? 0 : static_cast<std::size_t>(rank) - 1;
  return v[std::min(k, v.size() - 1)];
}

namespace {

// Sign changes of a signal that counts as neutral inside ±deadband (neutral samples are skipped:
// + 0 + is no reversal, + 0 − is one).
struct ReversalCounter {
  explicit ReversalCounter(double neutral_band) : deadband(neutral_band) {}
  void add(double v) {
    const int sign = v > deadband ? 1 : (v < -deadband ? -1 : 0);
    if (sign == 0) return;
    if (last != 0 && sign != last) ++reversals;
    last = sign;
  }
  double deadband;
  int last = 0;
  std::uint64_t reversals = 0;
};

double rms(double sum_sq, std::size_t n) { return n ? std::sqrt(sum_sq / static_cast<double>(n)) : 0.0; }

// z_d resampled every `step` along distance (linear between records), RMS of the second
// difference divided by step².
double roughness(const std::vector<ControlRecord>& rows, std::size_t lo, std::size_t hi, double step) {
  if (hi <= lo + 1) return 0.0;
  std::vector<double> z;
  const double s_begin = rows[lo].distance, s_end = rows[hi - 1].distance;
  std::size_t k = lo;
  for (double s = s_begin; s <= s_end; s += step) {
    while (k + 1 < hi && rows[k + 1].distance < s) ++k;
    if (k + 1 >= hi) break;
    const ControlRecord& a = rows[k];
    const ControlRecord& b = rows[k + 1];
    const double ds = b.distance - a.distance;
    const double w = ds > 1e-12 ? std::clamp((s - a.distance) / ds, 0.0, 1.0) : 0.0;
    z.push_back(a.z_d + w * (b.z_d - a.z_d));
  }
  if (z.size() < 3) return 0.0;
  double sum = 0.0;
  for (std::size_t i = 1; i + 1 < z.size(); ++i) {
    const double d2 = (z[i + 1] - 2.0 * z[i] + z[i - 1]) / (step * step);
    sum += d2 * d2;
  }
  return rms(sum, z.size() - 2);
}

}  // namespace

Summary compute_summary(const RunSeries& s) {
  Summary out;
  const auto& r = s.rows;
  if (!r.empty()) out.distance_m = r.back().distance - r.front().distance;
  out.soil_moved_m3 = s.soil_moved_m3;
  // Engaged period and the first time the load reaches the target.
  std::size_t first_engaged = r.size(), last_engaged = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    if (!r[i].engaged) continue;
    first_engaged = std::min(first_engaged, i);
    last_engaged = i;
  }
  std::size_t lo = first_engaged, hi = first_engaged < r.size() ? last_engaged + 1 : 0;
  for (std::size_t i = first_engaged; i < hi; ++i) {
    if (r[i].c_Ld > 0.0 && r[i].c_L_filtered >= r[i].c_Ld) {
      out.reached = true;
      out.t_reached = r[i].t;
      out.distance_reached = r[i].distance;
      lo = i;
      break;
    }
  }
  double sum_load = 0.0, sum_edge = 0.0, sum_edge_true = 0.0;
  std::size_t n = 0;
  ReversalCounter command(s.valve_deadband), flow(s.spool_deadband);
  constexpr int kAutoLoading = static_cast<int>(control::Mode::kAutoLoading);
  constexpr int kAutoCarrying = static_cast<int>(control::Mode::kAutoCarrying);
  double slip_from = -1.0;  // [m] distance where the current full-slip episode began (−1: none)
  for (std::size_t i = lo; i < hi; ++i) {
    const ControlRecord& x = r[i];
    const double e = x.c_L_filtered - x.c_Ld;
    sum_load += e * e;
    out.load_max_overshoot = std::max(out.load_max_overshoot, e);
    const double slip = std::max(x.slip_left, x.slip_right);
    out.slip_max = std::max(out.slip_max, slip);
    if (slip > s.s0 && i + 1 < hi) out.full_slip_s += r[i + 1].t - x.t;
    if (slip > s.s0 && slip_from < 0.0) slip_from = x.distance;
    if (slip_from >= 0.0 && (slip <= s.s0 || i + 1 == hi)) {
      out.slip_recovery_max_m = std::max(out.slip_recovery_max_m, x.distance - slip_from);
      slip_from = -1.0;
    }
    if (x.mode == kAutoLoading || x.mode == kAutoCarrying)
      out.edge_estimate_error_max_m =
          std::max(out.edge_estimate_error_max_m, std::abs(x.z_edge - x.z_edge_true));
    sum_edge += (x.z_edge - x.z_d) * (x.z_edge - x.z_d);
    sum_edge_true += (x.z_edge_true - x.z_d) * (x.z_edge_true - x.z_d);
    ++n;
    if (x.subtask == static_cast<int>(control::Subtask::kCarrying)) out.carrying = true;
    command.add(x.valve);
    flow.add(x.spool_true);
    out.path_age_max_s = std::max(out.path_age_max_s, x.path_age);
  }
  out.load_rms_error = rms(sum_load, n);
  out.edge_rmse_m = rms(sum_edge, n);
  out.edge_true_rmse_m = rms(sum_edge_true, n);
  out.zd_roughness = roughness(r, lo, hi, s.roughness_step);
  const double span = hi > lo ? r[hi - 1].distance - r[lo].distance : 0.0;
  out.valve_reversals_per_10m = span > 0.0 ? static_cast<double>(command.reversals) * 10.0 / span : 0.0;
  out.spool_reversals_per_10m = span > 0.0 ? static_cast<double>(flow.reversals) * 10.0 / span : 0.0;
  constexpr int kFaultMode = static_cast<int>(control::Mode::kFault);
  for (std::size_t i = first_engaged; i < hi; ++i) {
    out.fault_flags |= r[i].faults;
    if (r[i].faults) ++out.fault_records;
    if (r[i].mode == kFaultMode && (i == 0 || r[i - 1].mode != kFaultMode)) ++out.faults;
    const bool is_auto = r[i].mode == kAutoLoading || r[i].mode == kAutoCarrying;
    if (is_auto && !r[i].feedforward_active && i + 1 < r.size()) out.feedforward_off_s += r[i + 1].t - r[i].t;
  }
  double sum_map = 0.0;
  for (double e : s.map_errors) sum_map += e * e;
  out.map_rmse_m = rms(sum_map, s.map_errors.size());
  out.latency_p50_ms = 1e3 * percentile(s.lidar_to_path_latency, 50.0);
  out.latency_p99_ms = 1e3 * percentile(s.lidar_to_path_latency, 99.0);
  out.has_frame_latency = !s.frame_to_path_latency.empty();
  out.frame_latency_p50_ms = 1e3 * percentile(s.frame_to_path_latency, 50.0);
  out.frame_latency_p99_ms = 1e3 * percentile(s.frame_to_path_latency, 99.0);
  for (double c : s.compute_us)
    if (c * 1e-6 > s.period) ++out.loop_overruns;
  out.loop_compute_us_p99 = percentile(s.compute_us, 99.0);
  // Each engagement on its own: the records from an engage to the last engaged one before the
  // release, through the same rules (a sub-series of one engagement has no passes of its own).
  std::vector<std::pair<std::size_t, std::size_t>> episodes;  // [begin, end) of r
  for (std::size_t i = 0; i < r.size(); ++i) {
    if (!r[i].engaged) continue;
    if (episodes.empty() || episodes.back().second != i) episodes.emplace_back(i, i);
    episodes.back().second = i + 1;
  }
  if (episodes.size() >= 2) {
    RunSeries one;
    one.period = s.period;
    one.s0 = s.s0;
    one.valve_deadband = s.valve_deadband;
    one.spool_deadband = s.spool_deadband;
    one.roughness_step = s.roughness_step;
    for (const auto& [b, e] : episodes) {
      one.rows.assign(r.begin() + static_cast<std::ptrdiff_t>(b), r.begin() + static_cast<std::ptrdiff_t>(e));
      const Summary x = compute_summary(one);
      PassSummary p;
      p.t_start = r[b].t;
      p.t_end = r[e - 1].t;
      p.distance_m = x.distance_m;
      p.reached = x.reached;
      p.load_rms_error = x.load_rms_error;
      p.slip_max = x.slip_max;
      p.slip_recovery_max_m = x.slip_recovery_max_m;
      p.edge_rmse_m = x.edge_rmse_m;
      p.zd_roughness = x.zd_roughness;
      p.faults = x.faults;
      p.fault_flags = x.fault_flags;
      out.passes.push_back(p);
    }
  }
  return out;
}

std::string to_json(const Summary& s) {
  std::ostringstream o;
  auto num = [&](const char* k, double v, bool comma = true) {
    char b[64];
    std::snprintf(b, sizeof b, "%.6g", v);
    o << "  \"" << k << "\": " << b << (comma ? ",\n" : "\n");
  };
  o << "{\n";
  num("distance_m", s.distance_m);
  num("load_rms_error", s.load_rms_error);
  num("load_max_overshoot", s.load_max_overshoot);
  num("slip_max", s.slip_max);
  num("full_slip_s", s.full_slip_s);
  num("slip_recovery_max_m", s.slip_recovery_max_m);
  num("edge_rmse_m", s.edge_rmse_m);
  num("edge_true_rmse_m", s.edge_true_rmse_m);
  num("edge_estimate_error_max_m", s.edge_estimate_error_max_m);
  num("zd_roughness", s.zd_roughness);
  num("valve_reversals_per_10m", s.valve_reversals_per_10m);
  num("spool_reversals_per_10m", s.spool_reversals_per_10m);
  num("soil_moved_m3", s.soil_moved_m3);
  num("map_rmse_m", s.map_rmse_m);
  num("path_age_max_s", s.path_age_max_s);
  o << "  \"lidar_to_path_latency_ms\": {\"p50\": " << s.latency_p50_ms << ", \"p99\": " << s.latency_p99_ms
    << "},\n";
  if (s.has_frame_latency) {
    o << "  \"frame_to_path_latency_ms\": {\"p50\": " << s.frame_latency_p50_ms
      << ", \"p99\": " << s.frame_latency_p99_ms << "},\n";
  }
  num("loop_overruns", static_cast<double>(s.loop_overruns));
  num("loop_compute_us_p99", s.loop_compute_us_p99);
  num("faults", static_cast<double>(s.faults));
  num("fault_flags", static_cast<double>(s.fault_flags));
  num("fault_records", static_cast<double>(s.fault_records));
  num("feedforward_off_s", s.feedforward_off_s);
  o << "  \"reached\": " << (s.reached ? "true" : "false") << ",\n";
  num("t_reached_s", s.t_reached);
  num("distance_reached_m", s.distance_reached);
  if (s.has_obstacle) {
    const ObstacleStop& b = s.obstacle;
    o << "  \"obstacle\": {\"stopped\": " << (b.stopped ? "true" : "false") << ", \"t_stop_s\": " << b.t_stop
      << ", \"distance_at_stop_m\": " << b.distance_m << ", \"t_in_range_s\": " << b.t_in_range
      << ", \"min_distance_in_auto_m\": " << (std::isfinite(b.min_distance_auto_m) ? b.min_distance_auto_m : -1.0)
      << ", \"reengaged\": " << (b.reengaged ? "true" : "false") << ", \"t_clear_s\": " << b.t_clear
      << ", \"mode_at_end\": " << b.mode_at_end << "},\n";
  }
  if (s.volumes.present) {
    const VolumeSummary& v = s.volumes;
    char b[512];
    std::snprintf(b, sizeof b,
                  "  \"volumes\": {\"passes\": %d, \"cut_bank_m3\": %.6g, \"truth_cut_bank_m3\": %.6g, "
                  "\"placed_loose_m3\": %.6g, \"truth_placed_loose_m3\": %.6g, \"volume_error_ratio\": %.6g, "
                  "\"placed_error_ratio\": %.6g},\n",
                  v.passes, v.cut_bank_m3, v.truth_cut_bank_m3, v.placed_loose_m3, v.truth_placed_loose_m3,
                  v.volume_error_ratio, v.placed_error_ratio);
    o << b;
  }
  if (!s.worksite_json.empty()) o << "  \"worksite\": " << s.worksite_json << ",\n";
  if (!s.design_json.empty()) o << "  \"design\": " << s.design_json << ",\n";
  if (!s.passes.empty()) {
    o << "  \"passes\": {";
    for (std::size_t i = 0; i < s.passes.size(); ++i) {
      const PassSummary& p = s.passes[i];
      char b[512];
      std::snprintf(b, sizeof b,
                    "%s\n    \"%zu\": {\"t_start_s\": %.6g, \"t_end_s\": %.6g, \"distance_m\": %.6g, \"reached\": %s, "
                    "\"load_rms_error\": %.6g, \"slip_max\": %.6g, \"slip_recovery_max_m\": %.6g, \"edge_rmse_m\": %.6g, "
                    "\"zd_roughness\": %.6g, \"faults\": %llu, \"fault_flags\": %u}",
                    i == 0 ? "" : ",", i, p.t_start, p.t_end, p.distance_m, p.reached ? "true" : "false",
                    p.load_rms_error, p.slip_max, p.slip_recovery_max_m, p.edge_rmse_m, p.zd_roughness,
                    static_cast<unsigned long long>(p.faults), static_cast<unsigned>(p.fault_flags));
      o << b;
    }
    o << "\n  },\n";
  }
  o << "  \"carrying\": " << (s.carrying ? "true" : "false") << "\n}\n";
  return o.str();
}

}  // namespace dozer::closedloop
