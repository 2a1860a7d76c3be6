// dozer::closedloop — the shipped system in one process with in-memory transports, faster than
// real time and deterministic for a seed (except the measured compute times). Every 5 ms the
// simulator runner's CAN frames and NMEA sentences (the encodings dozer-sim puts on the wire) go
// into dozer-control's node (control_intake::ControlNode: intake → ControlStep → valve frame),
// whose LIFT_VALVE_CMD goes into the runner's valve driver; the controller's VehicleState
// messages and the lidar as PointCloud2 go into dozer-mapping's pipeline (mapping::
// MappingPipeline, on its own thread); its encoded tiles go into control's map mirror and its
// NominalPath messages through control's map check (control_rt::DdsIntake) back to the node.
// The configs are the services' own files, read by their readers, with the plant's machine
// description plus each file's machine_override. The scripted operator engages at the
// scenario's engage distance with its target c_Ld (OperatorCommand as dozer-sim publishes it).
//
// Run folder (options.out, created): the runner's truth.csv, profile_before/after.csv,
// scenario.yaml, meta.json; control.csv (one row per 20 ms, columns of ControlRecord);
// paths.csv (one row per fitted path: t, seq, valid, start x/y/z, heading, confidence, invalid
// reason, coverage, interpolated and held points, s_data_end [m], obstacle (0/1) and obstacle_s
// [m]: the obstacle signal the path carries to control, then z_G every 0.5 m);
// summary.json (summary.hpp, docs/results.md); overrides.yaml when options set any (below). Frames and units: DESIGN §4 (I worksite ENU, SI).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "dozer/closedloop/design_figures.hpp"
#include "dozer/closedloop/summary.hpp"
#include "dozer/closedloop/worksite.hpp"
#include "dozer/control/control_step.hpp"

namespace dozer::closedloop {

struct ClosedLoopOptions {
  std::filesystem::path scenario = "config/scenarios/gentle.yaml";
  std::filesystem::path machine;  // empty: the scenario's machine
  std::filesystem::path control_config = "config/control.yaml";  // its `control:` section
  std::filesystem::path mapping_config = "config/mapping.yaml";  // its `mapping:` section
  std::filesystem::path out;      // run folder; empty: nothing written
  bool feedforward = true;        // false: the reactive-only baseline
  std::optional<std::uint64_t> seed;
  std::optional<double> pass_length;  // [m] overrides the scenario's pass length
  std::optional<double> duration;     // [s] ends the run earlier
  // key.path=value assignments applied on top of each file before it is read (config::Overrides
  // set, value in YAML syntax), in order: `control_set` to control_config ("control.blade.k_f=0.4"),
  // `mapping_set` to mapping_config, `scenario_set` to the scenario ("driver.speed=0.3"). Errors
  // name the file and the assignment ("config/control.yaml (--control-set ...): ..."); with a run
  // folder they are listed in its overrides.yaml.
  std::vector<std::string> control_set;
  std::vector<std::string> mapping_set;
  std::vector<std::string> scenario_set;
  // Cast the lidar on its own thread while the loop steps (sim::LidarMode::kThreaded): the same
  // frames in the same steps as on the stepping thread (kInline), so the run is the same.
  bool lidar_thread = true;
  // A candump log (can::CandumpWriter, interface "can0") of every CAN frame on the bus: the
  // simulator's sensor frames as control's intake takes them and control's valve frames as the
  // plant takes them, stamped on the wire clock (epoch_ns + t). Empty: none.
  std::filesystem::path candump;
  // Called every simulated second with (t, distance, mode, c_L filtered) (progress line).
  std::function<void(double, double, int, double)> progress;
  // Called after every control cycle with the inputs the control step took (operator and path
  // included; in.path.view.curve points into the node's own copy of the path, valid until the
  // next cycle) and the step itself (its params and outputs). bench_control replays them.
  std::function<void(const control::ControlInputs&, const control::ControlStep&)> on_control_cycle;
};

// dozer-mapping's load in the run (issue 17 item 2): the mapping worker's CPU time, per frame
// and per simulated second, the frame → tile latency of the loop's schedule, and the process's
// memory. CPU figures are measured (they vary with the machine's load), the latency is plant
// time (deterministic). Written to mapping_load.json in the run folder, not to summary.json.
struct MappingLoad {
  double sim_time = 0.0;             // [s] plant time of the run
  double cpu_s = 0.0;                // [s] mapping worker CPU, all of it (frames, tiles, paths)
  double cpu_ms_per_s = 0.0;         // [ms] of it per simulated second (= % of one core × 10 at real time)
  std::uint64_t frames = 0;          // integrated
  std::uint64_t points = 0;          // in those frames (PointCloud2 width × height)
  double frame_cpu_ms_p50 = 0.0;     // [ms] CPU of one frame's integration (decode, filter, map, obstacles)
  double frame_cpu_ms_max = 0.0;
  double tiles_cpu_ms_per_s = 0.0;   // [ms] CPU of tile encoding per simulated second
  double frame_to_tile_ms_mean = 0.0;  // [ms] plant time from a frame's last point to the tile batch carrying it
  double frame_to_tile_ms_max = 0.0;
  double rss_peak_mib = 0.0;         // [MiB] the process's peak resident set at the end
};
std::string to_json(const MappingLoad& load);

struct RunResult {
  Summary summary;
  MappingLoad mapping_load;
  RunSeries series;
  std::uint64_t lidar_frames = 0;
  std::uint64_t paths = 0, valid_paths = 0;
  std::uint64_t paths_confirmed = 0;  // of the fits, re-sends of the path in use (path.confirm_tolerance)
  double sim_time = 0.0;  // [s]
  std::vector<PassVolumeRow> volumes;  // per pass: the map's survey and the plant's truth
  // Worksite figures (worksite.hpp): filled when the scenario has a route or a terrain window, or
  // the mapping config a store.directory (then summary.json has "worksite").
  bool has_worksite = false;
  WorksiteFigures worksite;
  // A run with a design (the scenario's `design:` or the mapping config's): the plant's final
  // surface against it (design_figures.hpp; summary.json "design", design_surface.csv).
  std::optional<DesignFigures> design;
};

// Runs the pass to its end. Throws dozer::config::Error / std::invalid_argument on bad input,
// std::runtime_error when the run folder cannot be written.
RunResult run_closed_loop(const ClosedLoopOptions& options);

}  // namespace dozer::closedloop
