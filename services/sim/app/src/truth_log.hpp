// The ground truth of a run (RunnerOptions::run_dir): truth.csv rows at a fixed rate, terrain
// profiles along the pass line and meta.json. Columns: docs/simulator.md "Running dozer-sim".
// Private to sim_runner.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "dozer/sim/plant.hpp"
#include "dozer/sim/runner.hpp"
#include "dozer/sim/sensors/noise.hpp"

namespace dozer::sim {

// The line a terrain profile runs along, in I.
struct ProfileLine {
  Eigen::Vector2d a_I;  // start of the pass line [m]
  Eigen::Vector2d u_I;  // unit direction
  double length;        // [m]
};
// The scenario's pass line from its start along its start yaw, pass_length + margin [m] long.
ProfileLine pass_line(const Scenario& sc, double margin);

// profile_before/after.csv: s,x,y,z_surface,z_frozen every `step` [m] along the line.
// Throws std::runtime_error when the file cannot be written.
void write_profile(const std::filesystem::path& file,
                   const Terrain& terrain,
                   const ProfileLine& line,
                   double step);

// meta.json: the run's identity, where it ended, and its counters (name, value) then `extra`.
struct RunMeta {
  std::uint64_t seed = 0;
  std::string scenario, machine;
  std::int64_t epoch_ns = 0;  // [ns] Unix time of t = 0
  double step = 0.0;          // [s]
  bool open_loop = false;
  double end_t = 0.0;       // [s]
  double distance = 0.0;    // [m]
  double soil_moved = 0.0;  // [m³] bank volume
  OperatorMode mode = OperatorMode::kWaiting;
};
void write_meta(const std::filesystem::path& file,
                const RunMeta& meta,
                std::span<const std::pair<const char*, std::uint64_t>> counters,
                const std::vector<std::pair<std::string, double>>& extra);

class TruthLog {
 public:
  // Creates `dir` and writes truth.csv's header. Throws std::runtime_error when it cannot.
  TruthLog(const std::filesystem::path& dir, double rate_hz);
  ~TruthLog() { close(); }
  TruthLog(const TruthLog&) = delete;
  TruthLog& operator=(const TruthLog&) = delete;

  // A row for every truth instant up to the state's time (the state of the step that reached
  // it). soil_moved (O(grid)) is re-evaluated at most every kSoilEvery seconds.
  void update(const Plant& plant, OperatorMode mode, bool force = false);
  void close();
  std::uint64_t rows() const { return rows_; }
  const std::filesystem::path& dir() const { return dir_; }

 private:
  static constexpr double kSoilEvery = 0.5;  // [s]
  std::filesystem::path dir_;
  sensors::RateClock clock_;
  std::FILE* file_ = nullptr;
  double soil_moved_ = 0.0;
  double next_soil_t_ = 0.0;
  std::uint64_t rows_ = 0;
};

}  // namespace dozer::sim
