// Run recordings (issue 6 item 2, docs/report.md): loads a run folder into a RunSeries so that
// compute_summary() gives the same summary.json for both kinds of run.
//
// In-process run (dozer-sim --in-process --out DIR): control.csv (one row per 20 ms, the
// ControlRecord fields), truth.csv, profile_before/after.csv, meta.json, summary.json, map.csv.
// Live run (tests/demo/run-demo.sh): the JSON lines of `dozer-spy echo` (docs/spy.md) —
// control-status.jsonl (rt/dozer/control/status), vehicle-state.jsonl (rt/dozer/state/vehicle),
// nominal-path.jsonl (rt/dozer/reference/nominal_path) — and the simulator's run folder sim/
// (truth.csv, meta.json, profile_*.csv), optionally map-store/ (dozer-mapping's tile files).
//
// Frames and units: I worksite ENU, SI. Time t is plant time [s] from the simulator's start:
// live stamps (ns since the Unix epoch, the controller's wall clock) map to
// t = (stamp − epoch_ns) · 1e-9 with sim/meta.json's epoch_ns (the simulator runs at speed 1).
// Distance is the plant's odometer (truth.csv `distance`, linear in t between rows).
//
// All loaders validate once at the boundary and throw RunFolderError naming the file, the line
// and the offending key or value.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "dozer/closedloop/summary.hpp"
#include "dozer/closedloop/volumes.hpp"

namespace dozer::closedloop {

class RunFolderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class RunKind {
  kInProcess,  // control.csv present
  kLive,       // control-status.jsonl present (the demo's recording)
};
const char* to_string(RunKind k);

// Which kind of run `dir` holds; throws RunFolderError (naming what is missing) when it is not
// a run folder.
RunKind detect_run_kind(const std::filesystem::path& dir);

// One truth.csv row (the fields used here).
struct TruthRow {
  double t = 0.0;         // [s] plant time
  double distance = 0.0;  // [m]
  double x = 0.0, y = 0.0;            // [m] V in I
  double edge_x = 0.0, edge_y = 0.0, edge_z = 0.0;  // [m] cutting-edge centre in I
  double soil_moved = 0.0;            // [bank m³]
  double spool = 0.0;                 // [-1, 1] valve spool position
  int mode = 0;                       // sim::OperatorMode (2 = engaged)
};

// One profile_before/after.csv row: terrain along the pass line.
struct ProfileRow {
  double s = 0.0;          // [m] along the pass line from start_I
  double x = 0.0, y = 0.0; // [m] in I
  double z_surface = 0.0;  // [m]
  double z_frozen = 0.0;   // [m]
};

// One observed elevation-map cell (map.csv, or a decoded map-store tile).
struct MapCell {
  double x = 0.0, y = 0.0;  // [m] cell centre in I
  double z = 0.0;           // [m]
  double variance = 0.0;    // [m²]
  std::uint32_t count = 0;  // observations fused
};

// One nominal path as received (nominal-path.jsonl) or fitted (paths.csv).
struct PathRecord {
  double t = 0.0;               // [s] fit time (plant time)
  std::uint64_t seq = 0;
  bool valid = false;
  double newest_lidar_t = 0.0;  // [s] newest lidar frame in the map it was fitted on (live only)
};

// The controller's estimate of the edge (VehicleState pose_IE, live runs).
struct EdgeEstimate {
  double t = 0.0;                   // [s] plant time
  double x = 0.0, y = 0.0, z = 0.0; // [m] p_IE_I
  int localization = 0;             // VehicleState_Constants LOC_* (2 = OK)
};

// Summary figures whose raw series the folder does not hold, with where they came from.
// compute_summary() leaves them at what RunSeries gives; summarize() replaces them.
struct SummaryOverrides {
  std::optional<double> soil_moved_m3;
  std::optional<double> map_rmse_m;
  std::optional<double> latency_p50_ms, latency_p99_ms;
  std::optional<double> frame_latency_p50_ms, frame_latency_p99_ms;  // in-process only
  std::string worksite_json;  // summary.json's "worksite" object, as it was ("": none)
  std::string design_json;    // summary.json's "design" object, as it was ("": no design)
  std::optional<std::uint64_t> loop_overruns;
  std::optional<double> loop_compute_us_p99;
};

struct RunRecording {
  RunKind kind = RunKind::kInProcess;
  std::filesystem::path dir;
  RunSeries series;                 // ready for compute_summary()
  SummaryOverrides overrides;
  std::vector<std::string> notes;   // one line per figure not recomputed from raw series: key: source
  std::vector<TruthRow> truth;      // empty without truth.csv
  std::vector<ProfileRow> profile_before, profile_after;  // empty when the file is missing
  std::vector<PathRecord> paths;
  std::vector<EdgeEstimate> edge_estimates;  // live: vehicle-state.jsonl (empty without it)
  std::string scenario;             // meta.json "scenario" ("" without it)
  std::int64_t epoch_ns = 0;        // meta.json epoch_ns (0 without it)
  std::vector<PassVolumeRow> volumes;  // volumes.csv (empty without it)
};

// Loaders of the single files (exposed for tests). Each throws RunFolderError on a malformed
// file (name, line, column or key, value).
std::vector<ControlRecord> load_control_csv(const std::filesystem::path& file);
std::vector<TruthRow> load_truth_csv(const std::filesystem::path& file);
std::vector<ProfileRow> load_profile_csv(const std::filesystem::path& file);
std::vector<MapCell> load_map_csv(const std::filesystem::path& file);

// Loads the run folder `dir` of either kind. `s0` [-] is the eq. 10 slip threshold the run used
// (control.blade.s0) and `period` [s] the control period; both go into the RunSeries.
//
// In-process: rows from control.csv; compute_us from the rows' compute times (a 20 ms sample of
// the cycles). soil moved, map RMSE, latency, overruns and compute p99 need per-cycle series the
// folder does not hold: they are taken from the run's own summary.json when present (noted).
//
// Live: one row per ControlStatus sample in stamp order (duplicates by cycle dropped);
// engaged = the operator script's mode (truth.csv) is "engaged" at t; distance and z_edge_true
// from truth.csv at t; compute_us = the status's loop_compute_us (max over its 4 cycles);
// path_age = t − stamp of the newest valid nominal path stamped at or before t (0 before any);
// lidar_to_path_latency = per valid path, its stamp − newest_lidar_stamp (publish, not receipt,
// by control); loop_overruns = last − first status counter; soil_moved_m3 = truth.csv's last −
// first soil_moved. map_rmse_m has no truth surface in a live folder: left at 0, noted.
// edge_estimates from vehicle-state.jsonl (pose_IE position, localization status).
RunRecording load_run(const std::filesystem::path& dir, double s0 = 0.15, double period = 0.005);

// compute_summary(rec.series) with rec.overrides applied.
Summary summarize(const RunRecording& rec);

// Linear interpolation of truth at plant time t (clamped to the first/last row); truth must be
// non-empty and increasing in t.
TruthRow truth_at(const std::vector<TruthRow>& truth, double t);

}  // namespace dozer::closedloop
