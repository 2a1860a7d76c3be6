// Volumes per pass (issue 16 item 3) in a run folder: what dozer-mapping's survey measured on
// its as-built surface (mapping::VolumeSurvey) beside the simulator's truth for the same pass,
// the file volumes.csv (one row per pass) and the summary's "volumes" figures.
//
// Truth per pass (TruthVolumes, in-process runs only): the plant's surface at the start of the
// pass (the operator begins driving it) against its surface at the start of the next pass, or
// at the end of the run: cut = Σ max(0, z_before − z_after)·A, placed = Σ max(0, z_after −
// z_before)·A over every node of the terrain; carried = the loose m³ of the pile the operator
// left at the pass's end (Plant state released_loose_volume) plus the pile still on the blade
// when the run ended. m³, frame I.
#pragma once

#include <cmath>
#include <filesystem>
#include <limits>
#include <vector>

namespace dozer::sim {
class Plant;
class Terrain;
}

namespace dozer::closedloop {

struct PassVolumeRow {
  int pass = 0;
  double t_start = 0.0, t_end = 0.0;  // [s] plant time (the map's pass)
  double cut_bank_m3 = 0.0;           // map: ground lowered [bank m³]
  double placed_loose_m3 = 0.0;       // map: ground raised [loose m³]
  double placed_bank_m3 = 0.0;        // map: placed / swell [bank m³]
  double carried_loose_m3 = 0.0;      // map: placed ahead of where the blade stopped [loose m³]
  double cells = 0.0;                 // map: cells compared
  double placed_est_loose_m3 = 0.0;   // map + the heap's hidden lee side at the angle of repose [loose m³]
  double carried_est_loose_m3 = 0.0;  // the same, ahead of where the blade stopped [loose m³]
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  double truth_cut_bank_m3 = kNaN;       // plant surface lowered [m³] (NaN: no truth)
  double truth_placed_loose_m3 = kNaN;   // plant surface raised [m³]
  double truth_carried_loose_m3 = kNaN;  // pile pushed to the pass end [loose m³]
};

// Summary figures over the passes: totals and the worst relative error of the map's cut
// against the truth's (volume_error_ratio = max over passes |cut − truth| / truth), and the
// same for the placed soil.
struct VolumeSummary {
  bool present = false;
  int passes = 0;
  double cut_bank_m3 = 0.0, truth_cut_bank_m3 = 0.0;
  double placed_loose_m3 = 0.0, truth_placed_loose_m3 = 0.0;
  double volume_error_ratio = 0.0;  // [1] cut, worst pass
  double placed_error_ratio = 0.0;  // [1] placed, worst pass
};
VolumeSummary summarize_volumes(const std::vector<PassVolumeRow>& rows);

// volumes.csv: a header naming the PassVolumeRow fields, then one row per pass ("nan" for no
// truth). Throws std::runtime_error naming the file (and line) on failure.
void write_volumes_csv(const std::filesystem::path& file, const std::vector<PassVolumeRow>& rows);
std::vector<PassVolumeRow> read_volumes_csv(const std::filesystem::path& file);

// The plant's truth pass by pass. on_step after every runner step; finish at the end.
class TruthVolumes {
 public:
  explicit TruthVolumes(const sim::Plant& plant);
  void on_step(const sim::Plant& plant);
  void finish(const sim::Plant& plant);
  struct Pass {
    double t_start = 0.0, t_end = 0.0;
    double cut_m3 = 0.0, placed_m3 = 0.0, carried_loose_m3 = 0.0;
  };
  const std::vector<Pass>& passes() const { return passes_; }
  // The plant's surface at the start of the run [m] at the node nearest (x, y) (the truth the
  // as-built's "before" is checked against: as_built.csv z_true_before).
  double initial_surface(const sim::Terrain& t, double x, double y) const;
  // Diagnostics (volume_cells.csv): keep the plant's surface of every node at each pass
  // boundary; snapshot k is the surface at the start of pass k (k = passes: the end of the run).
  void keep_surfaces(bool on) { keep_ = on; if (on && surfaces_.empty()) surfaces_.push_back(initial_); }
  // Mean of snapshot k over the nodes inside the square of side `side` centred on (x, y) [m].
  double snapshot_mean(const sim::Terrain& t, std::size_t k, double x, double y, double side) const;
  std::size_t snapshots() const { return surfaces_.size(); }

 private:
  void close(const sim::Plant& plant);
  std::vector<double> before_;  // surface of every node at the start of the pass [m]
  std::vector<double> initial_;  // and at the start of the run [m]
  int pass_ = 0;
  double t_start_ = 0.0;
  double released0_ = 0.0;
  bool finished_ = false;
  std::vector<Pass> passes_;
  bool keep_ = false;
  std::vector<std::vector<double>> surfaces_;
};

}  // namespace dozer::closedloop
