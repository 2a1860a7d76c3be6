// Volumes per pass from the as-built surface (issue 16 item 3): cut (ground lowered), placed
// (ground raised) and carried (the part of the placed soil ahead of where the blade stopped: the
// pile the pass pushed), from the surface before and after the pass.
//
// "Before" is the surface as the lidar saw it ahead of the blade: a cell's reference follows the
// as-built surface until the edge comes within `approach` of it (ahead, inside the swath), then
// stays. "After" is the as-built surface when the pass ends: at the start of the next pass, so
// that the back-up leg, with the lidar looking at the cut, is part of the pass. Passes are told
// apart from the vehicle states alone (PassDetector): a pass starts when the machine drives
// forward for the first time or again after backing up.
//
// Lowered ground is counted as bank m³ (cut from the ground in place), raised ground as loose
// m³ and, divided by the swell factor, as bank m³. Changes smaller than min_change are map
// noise and left out. Frame I, metres, m³; times [s] on the VehicleState clock.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "dozer/mapping/as_built.hpp"
#include "dozer/mapping/elevation_map.hpp"
#include "dozer/mapping/pose_history.hpp"

namespace dozer::mapping {

struct VolumeParams {
  bool enabled = true;
  double swell = 1.25;             // [1] loose / bank volume of the soil
  double min_change = 0.02;        // [m] |Δz| below this is map noise
  double approach = 3.0;           // [m] a cell's reference stays once the edge is this near ahead
  double swath_half_width = 2.6;   // [m] half the blade plus windrows and a margin
  double window = 25.0;            // [m] half side of the square around the edge that is surveyed
  double start_speed = 0.1;        // [m/s] forward speed that starts a pass
  double reverse_speed = 0.1;      // [m/s] backward speed that counts as backing up
  double speed_tau = 0.3;          // [s] time constant of the speed estimate from positions
  // The heap's hidden lee side (the estimate): loose soil stands no steeper than its angle of
  // repose, so ahead of a visible heap cell, along the pass, the ground is at least that
  // cell's height less tan(repose_angle) per metre.
  double repose_angle = 0.65;      // [rad] of the loose soil
  // A cell's reference this far above all its known 8 neighbours' is not ground (dust): unseen.
  double spike = 0.3;              // [m]
  // The carried soil (the pile left at the pass's end) is counted from this far behind the
  // edge's farthest position on: the pile's face, vertical against the blade, slumps back into
  // the space the blade left when it backs off (a 1.3 m face at 37°: ~0.9 m).
  double heap_back = 1.0;          // [m]
};

std::string validate(const VolumeParams& p);

// config/mapping.yaml `survey:` (read by the service's config, service_config.hpp).
struct SurveyParams {
  AsBuiltParams as_built;  // blade_width is the machine file's blade.width (survey_with_machine)
  VolumeParams volumes;
};

struct PassVolume {
  int pass = 0;                 // from 0
  double t_start = 0.0;         // [s]
  double t_end = 0.0;           // [s]
  double cut_bank_m3 = 0.0;     // ground lowered [bank m³]
  double placed_loose_m3 = 0.0; // ground raised [loose m³]
  double placed_bank_m3 = 0.0;  // placed_loose / swell [bank m³]
  double carried_loose_m3 = 0.0;  // of the placed soil: ahead of the edge where the pass stopped (less heap_back)
  // The same with the heap's hidden lee side completed from its visible cells at the angle of
  // repose (an estimate: the least soil the visible heap implies; ≥ the measured figures).
  double placed_est_loose_m3 = 0.0;   // [loose m³]
  double carried_est_loose_m3 = 0.0;  // [loose m³]
  std::size_t cells = 0;        // cells with a reference and an after height
  std::size_t cells_changed = 0;
};

// Forward/backward motion from successive vehicle positions along the heading.
class PassDetector {
 public:
  explicit PassDetector(const VolumeParams& p) : p_(p) {}
  enum class Event : std::uint8_t { kNone, kPassStart };
  // Returns kPassStart at the first forward motion and at the first forward motion after the
  // machine has backed up.
  Event on_state(const VehicleSample& s);
  double speed() const { return v_; }  // [m/s] along the heading, > 0 forward

 private:
  VolumeParams p_;
  bool have_ = false;
  Eigen::Vector3d p_prev_ = Eigen::Vector3d::Zero();
  double t_prev_ = 0.0;
  double v_ = 0.0;
  bool in_pass_ = false;
  bool backed_ = false;
};

class VolumeSurvey {
 public:
  VolumeSurvey(double resolution, const VolumeParams& p);

  // Every vehicle state: pass detection (a new pass closes the one before and is returned).
  std::optional<PassVolume> on_state(const ElevationMap& map, const AsBuiltLayer& layer,
                                     const VehicleSample& s);
  // Every map update (e.g. the tile period): references of the cells around the edge.
  void update(const ElevationMap& map, const AsBuiltLayer& layer);
  // Closes the pass in progress (end of the run); nullopt when none.
  std::optional<PassVolume> finish(const ElevationMap& map, const AsBuiltLayer& layer, double t);

  const std::vector<PassVolume>& passes() const { return done_; }
  // The first pass's "before" heights [m] (cell key → z; empty until it closed): the surface
  // before any work, the reference of the run's cut/fill picture.
  std::optional<float> initial_height(const CellIndex& c) const {
    const auto it = initial_.find(key(c));
    return it == initial_.end() ? std::nullopt : std::optional<float>(it->second);
  }
  bool in_pass() const { return active_; }

  // Per closed pass, every cell compared (kept only after record_cells(true); diagnostics:
  // the run folder's volume_cells.csv).
  struct CellRecord {
    CellIndex c;
    float before = 0.0F;  // [m] reference
    float after = 0.0F;   // [m] as-built at the pass's end
    float after_est = 0.0F;  // [m] with the heap's hidden side completed (≥ after)
    bool interpolated = false;  // the reference is the mean of valid neighbours
  };
  void record_cells(bool on) { record_ = on; }
  const std::vector<std::vector<CellRecord>>& cell_records() const { return records_; }

 private:
  struct Ref {
    float z = 0.0F;
    bool frozen = false;
    bool valid = true;  // false: first seen with the edge already near (its "before" is unknown)
  };
  static std::uint64_t key(const CellIndex& c) {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(c.ix)) << 32) |
           static_cast<std::uint32_t>(c.iy);
  }
  PassVolume close(const ElevationMap& map, const AsBuiltLayer& layer, double t);
  // The as-built height of a cell, or where an earlier pass completed the heap's hidden side
  // and the as-built has not changed there since (by min_change), that completed height.
  std::optional<float> height(const ElevationMap& map, const AsBuiltLayer& layer, const CellIndex& c) const;

  double res_;
  VolumeParams p_;
  PassDetector detector_;
  bool active_ = false;
  int pass_ = 0;
  double t_start_ = 0.0;
  std::optional<VehicleSample> last_;     // newest state
  Eigen::Vector2d heading_ = Eigen::Vector2d::UnitX();  // of the pass, at its start
  std::optional<VehicleSample> front_;    // state with the edge farthest along the pass
  double front_s_ = 0.0;
  bool first_update_ = false;  // the update at the pass's start: every cell seen is "before"
  std::unordered_map<std::uint64_t, Ref> ref_;
  std::vector<PassVolume> done_;
  std::unordered_map<std::uint64_t, float> initial_;
  bool record_ = false;
  std::vector<std::vector<CellRecord>> records_;
  struct Carried {
    float z = 0.0F;     // [m] completed height at the close of the pass that completed it
    float seen = 0.0F;  // [m] the as-built height then
  };
  std::unordered_map<std::uint64_t, Carried> carry_;
};

}  // namespace dozer::mapping
