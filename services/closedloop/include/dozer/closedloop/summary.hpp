// Run summary of a closed-loop pass (issue 6 item 3, docs/results.md): the figures of merit
// computed from the recorded series of one run. Pure computation on plain vectors so it can be
// tested on hand-made series. Units SI; distances along the travelled path [m], time plant
// time [s] (the in-process runner's clock).
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "dozer/closedloop/volumes.hpp"

namespace dozer::closedloop {

// One control record (every 20 ms), the fields of control.csv.
struct ControlRecord {
  double t = 0.0;            // [s]
  double distance = 0.0;     // [m] travelled (truth, the plant's odometer)
  int mode = 0;              // control::Mode
  int subtask = 0;           // control::Subtask
  bool engaged = false;      // the operator requests automatic control
  double c_L_raw = 0.0, c_L_filtered = 0.0, alpha = 0.0, c_Ld = 0.0;  // [-]
  double slip_left = 0.0, slip_right = 0.0;                           // [-] eq. 15
  double z_d = 0.0, zdot_d = 0.0;   // [m], [m/s] blade reference
  double z_G = 0.0, dzG_ds = 0.0;   // [m], [1] nominal path at the blade
  double z_edge = 0.0;              // [m] edge height as the controller measures it
  double z_edge_true = 0.0;         // [m] the plant's edge height (ground truth)
  double spool_true = 0.0;          // [-1, 1] the plant's valve spool position (ground truth)
  double valve = 0.0;               // [-1, 1] spool command sent
  bool feedforward_active = false;
  std::uint32_t faults = 0;         // control fault flags
  double compute_us = 0.0;          // [µs] wall time of the control step of this cycle
  double path_age = 0.0;            // [s] t − fit time of the path in use (0 without one)
};

// The columns of control.csv in file order: f(name, field) for each ControlRecord field. The
// in-process loop's writer and load_control_csv both walk this list, so a field is named once.
template <class Record, class F>
void for_each_column(Record& r, F&& f) {
  f("t", r.t);
  f("distance", r.distance);
  f("mode", r.mode);
  f("subtask", r.subtask);
  f("engaged", r.engaged);
  f("c_L_raw", r.c_L_raw);
  f("c_L_filtered", r.c_L_filtered);
  f("alpha", r.alpha);
  f("c_Ld", r.c_Ld);
  f("slip_left", r.slip_left);
  f("slip_right", r.slip_right);
  f("z_d", r.z_d);
  f("zdot_d", r.zdot_d);
  f("z_G", r.z_G);
  f("dzG_ds", r.dzG_ds);
  f("z_edge", r.z_edge);
  f("z_edge_true", r.z_edge_true);
  f("valve", r.valve);
  f("feedforward_active", r.feedforward_active);
  f("faults", r.faults);
  f("compute_us", r.compute_us);
  f("path_age", r.path_age);
  f("spool_true", r.spool_true);  // absent from files written before 2026-12-14 (read as 0)
}

struct RunSeries {
  std::vector<ControlRecord> rows;  // increasing t
  std::vector<double> compute_us;   // [µs] every control cycle (not only the recorded ones)
  double period = 0.005;            // [s] control period (overrun: compute > period)
  std::vector<double> lidar_to_path_latency;  // [s] per fitted path seen by control
  // [s] per lidar frame integrated after control took its first valid path: from its stamp
  // until control takes the first valid path that holds it (every frame, not only each path's
  // newest: a frame that waited for the next fit counts that wait)
  std::vector<double> frame_to_path_latency;
  std::vector<double> map_errors;   // [m] map − truth of cells ahead of the blade
  double soil_moved_m3 = 0.0;       // bank m³ cut during the pass (plant truth)
  double s0 = 0.15;                 // eq. 10 slip threshold (full slip: max slip > s0)
  double valve_deadband = 0.05;     // |u| below this counts as neutral for reversals
  double spool_deadband = 0.1;      // the valve's overlap: |spool| below it passes no oil (dh13k)
  double roughness_step = 0.1;      // [m] resampling step of z_d(s) for zd_roughness
};

// lidar_to_path_latency's rule, for the in-process loop and for live folders alike: a lidar
// frame is timed once, with the first valid path that includes it; a path whose newest frame
// was already timed (fitted without a new frame) times nothing.
class FrameLatencyTimer {
 public:
  // A path seen at t_seen [s] holding lidar frames up to newest_frame_t [s]; appends
  // t_seen − newest_frame_t to `out` when that frame is timed now.
  void on_path(double t_seen, double newest_frame_t, bool valid, std::vector<double>& out) {
    if (!valid || !(newest_frame_t > timed_)) return;
    out.push_back(t_seen - newest_frame_t);
    timed_ = newest_frame_t;
  }

 private:
  double timed_ = -std::numeric_limits<double>::infinity();  // newest frame timed so far [s]
};

// A scenario with objects (sim::SceneObject): how control met the first one it stopped for.
// Distances are from the true edge along the machine's heading to the object's near face [m].
struct ObstacleStop {
  bool stopped = false;      // left AUTO with FAULT_OBSTACLE while an object was present
  double t_stop = 0.0;       // [s] the first such cycle
  double distance_m = 0.0;   // [m] at t_stop
  double t_in_range = -1.0;  // [s] an object first within the obstacle layer's max_range of the lidar (−1: never)
  double min_distance_auto_m = std::numeric_limits<double>::infinity();  // [m] nearest approach while in AUTO
  bool reengaged = false;    // AUTO again after t_stop without the operator's engage going false first
  double t_clear = -1.0;     // [s] first time after t_stop control hears "no obstacle" again (−1: never)
  int mode_at_end = 0;       // control::Mode at the end of the run
};

// One engagement of a run with several (a multi-pass run, a route: the operator engages each
// pass and releases at its end): the figures of compute_summary over that engagement's records
// alone, so that the backing up and turning between passes (not engaged, no load) stay out.
struct PassSummary {
  double t_start = 0.0, t_end = 0.0;  // [s] first and last engaged record
  double distance_m = 0.0;            // [m] travelled while engaged
  bool reached = false;
  double load_rms_error = 0.0, slip_max = 0.0, slip_recovery_max_m = 0.0;
  double edge_rmse_m = 0.0, zd_roughness = 0.0;
  std::uint64_t faults = 0;
  std::uint32_t fault_flags = 0;
};

struct Summary {
  bool reached = false;          // the load reached c_Ld while engaged
  double t_reached = 0.0;        // [s] first time c_L_filtered ≥ c_Ld while engaged
  double distance_reached = 0.0; // [m]
  bool carrying = false;         // subtask carrying seen after reaching
  double distance_m = 0.0;       // [m] distance travelled in the whole run
  double load_rms_error = 0.0;   // RMS of c_L_filtered − c_Ld
  double load_max_overshoot = 0.0;  // max(c_L_filtered − c_Ld, 0)
  double slip_max = 0.0;         // max of max(slip_L, slip_R)
  double full_slip_s = 0.0;      // [s] time with max(slip_L, slip_R) > s0
  // [m] longest full-slip episode: travelled distance from slip first > s0 until it is ≤ s0
  // again (to the last record when it never is). Issue 15: where a frozen layer makes full
  // slip unavoidable, slip must fall below s0 within 3 m.
  double slip_recovery_max_m = 0.0;
  double edge_rmse_m = 0.0;      // [m] RMS of z_edge − z_d
  double edge_true_rmse_m = 0.0; // [m] RMS of z_edge_true − z_d
  // [m] max |z_edge − z_edge_true| in AUTO_*: how far the controller's edge estimate (the
  // localization) was from the true edge. With RTK float the blade is as wrong as this figure
  // (issue 15: within 5 cm, or control leaves AUTO).
  double edge_estimate_error_max_m = 0.0;
  double zd_roughness = 0.0;     // [1/m] RMS second difference of z_d(s) / step²
  double valve_reversals_per_10m = 0.0;  // sign changes of the valve command (|u| > valve_deadband)
  double spool_reversals_per_10m = 0.0;  // flow reversals: the true spool past the deadband on the other side
  double soil_moved_m3 = 0.0;    // [m³] bank
  double map_rmse_m = 0.0;       // [m]
  double path_age_max_s = 0.0;   // [s]
  double latency_p50_ms = 0.0, latency_p99_ms = 0.0;
  double frame_latency_p50_ms = 0.0, frame_latency_p99_ms = 0.0;  // of frame_to_path_latency
  bool has_frame_latency = false;  // frame_to_path_latency_ms is written (in-process runs)
  std::uint64_t loop_overruns = 0;
  double loop_compute_us_p99 = 0.0;
  std::uint64_t faults = 0;      // entries into FAULT mode while engaged
  std::uint32_t fault_flags = 0; // OR of the flags while engaged (faults and conditions such as a stale path)
  std::uint64_t fault_records = 0;  // 20 ms records with any flag while engaged
  double feedforward_off_s = 0.0;   // [s] in AUTO_* without the nominal-path feedforward
  bool has_obstacle = false;        // the scenario has objects: `obstacle` is written to summary.json
  ObstacleStop obstacle;
  // Volumes per pass (volumes.csv of the run folder; written as "volumes" when present).
  VolumeSummary volumes;
  std::string worksite_json;        // summary.json's "worksite" object (worksite.hpp); "" = none
  std::string design_json;          // summary.json's "design" object (design_figures.hpp); "" = no design
  // Per engagement, in order, when the run has two or more (summary.json "passes": {"0": …});
  // empty for a run of one engagement (its figures are the run's).
  std::vector<PassSummary> passes;
};

// Figures after the load first reaches c_Ld (while engaged) up to the last engaged record,
// except distance_m (whole run), soil_moved_m3, latency, compute time and overruns (whole run),
// faults (whole engaged period). Without reaching, the "after" figures cover the engaged period.
// With several engagements these run-wide figures span the records between them too (backing up,
// turning); `passes` has each engagement's own.
Summary compute_summary(const RunSeries& s);

// Nearest-rank percentile (p in [0, 100]) of v; 0 for an empty v.
double percentile(std::vector<double> v, double p);

// summary.json text (keys of issue 6 item 3 plus the extras above).
std::string to_json(const Summary& s);

}  // namespace dozer::closedloop
