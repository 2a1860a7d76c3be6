// The final surface of an in-process run against its design surface (issue 16 item 4;
// docs/design.md "Design scenarios"): what the plant's TRUE terrain is at the end, relative to the
// design, over the nodes the blade worked and over the whole design. Frames and units: I
// (DESIGN §4), metres; dz = z_true − z_design (> 0 above the design, < 0 below).
//
// "Where a pass reached grade": a terrain node the true cutting edge last crossed in AUTO
// (|lateral offset| ≤ half the blade width less `edge_margin`) while dozer-control held its
// reference on the design floor (design_state CLAMPED, or FINISHING with at most
// `max_finish_lift` of lift): the controller's own verdict at the time, not the outcome, so the
// figure can fail. A later crossing not on the floor takes the mark back, and so does the pile the
// operator leaves ahead of the blade at a pass end (on_pile_left). Main thread only; not
// real-time (allocates at construction, a grid of one byte per terrain node).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "dozer/design/grid.hpp"
#include "dozer/design/tin.hpp"
#include "dozer/sim/terrain.hpp"

namespace dozer::closedloop {

struct DesignFigures {
  std::string name;                 // the design's name
  std::uint64_t design_nodes = 0;   // terrain nodes inside the design
  std::uint64_t worked_nodes = 0;   // of those, crossed by the edge in AUTO
  std::uint64_t graded_nodes = 0;   // of those, the last crossing on the design floor
  double graded_fraction = 0.0;     // graded / worked
  double graded_dz_mean_m = 0.0, graded_dz_rms_m = 0.0;  // over the graded nodes
  double graded_dz_min_m = 0.0, graded_dz_max_m = 0.0;
  double graded_dz_p02_m = 0.0, graded_dz_p98_m = 0.0;   // 2nd / 98th percentiles
  double graded_within_3cm = 0.0;   // fraction of graded nodes with |dz| ≤ 0.03 m
  double dz_min_m = 0.0;            // anywhere inside the design (the lowest node)
  double dz_min_x = 0.0, dz_min_y = 0.0;  // [m] where
  std::uint64_t below_2cm_nodes = 0;  // nodes inside the design with dz < −0.02 m
  // The true edge (its lowest end point) against the design, in AUTO over the design: the least
  // height above it [m] (negative: the edge dipped below), and how long it was below [s].
  double edge_clearance_min_m = 0.0;
  double edge_below_s = 0.0;
  // dozer-control's own figure (ControlStatus design_clearance, its estimated edge) in AUTO.
  double reported_clearance_min_m = 0.0;
  bool any_auto = false;  // the edge was over the design in AUTO at least once
};

class DesignTracker {
 public:
  // `terrain`: the plant's (its grid is the one marked); `blade_width` [m].
  DesignTracker(const design::Tin& tin, const sim::Terrain& terrain, double blade_width);

  // Every control cycle: the true edge centre p_IE_I and R_IV, whether control is in AUTO, its
  // design state (control::DesignState as int), lift [m] and reported clearance [m].
  void on_cycle(const Eigen::Vector3d& p_IE_I, const Eigen::Quaterniond& q_IV, bool is_auto,
                int design_state, double design_lift, double reported_clearance, double dt);

  // The operator left the pile ahead of the edge (the plant's lifting phase began): the nodes
  // from the edge to `length` [m] ahead of it across the blade are no longer at grade.
  void on_pile_left(const Eigen::Vector3d& p_IE_I, double yaw, double length);

  // The figures over `terrain` (the final surface).
  DesignFigures finish(const sim::Terrain& terrain) const;
  // design_surface.csv: on a `step` [m] lattice inside the design, x, y, z_true, z_design, dz,
  // graded (0/1), worked (0/1).
  void write_csv(const std::filesystem::path& file, const sim::Terrain& terrain, double step) const;

  const design::DesignGrid& grid() const { return grid_; }

  double edge_margin = 0.1;       // [m] in from each blade end
  double max_finish_lift = 0.01;  // [m]

 private:
  std::size_t flat(int ix, int iy) const {
    return static_cast<std::size_t>(iy) * static_cast<std::size_t>(nx_) + static_cast<std::size_t>(ix);
  }
  design::DesignGrid grid_;
  double half_width_;
  Eigen::Vector2d origin_;
  double cell_;
  int nx_, ny_;
  std::vector<std::uint8_t> mark_;  // 0 never worked, 1 worked off grade, 2 worked on grade
  double clearance_min_ = 1e9, reported_min_ = 1e9, below_s_ = 0.0;
  bool any_auto_ = false;
};

std::string to_json(const DesignFigures& f);

}  // namespace dozer::closedloop
