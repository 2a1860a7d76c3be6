// Control to a design surface (issue 16, docs/design.md): the blade reference z_d [m, in I]
// never goes below the design at the cutting edge, and a finishing mode follows the design when
// the terrain is near grade.
//
//   floor: the edge is checked at `edge_points` points across the blade, from one end to the
//     other: p_k = p_IE + o_k R_IV ŷ, o_k ∈ [−w/2, w/2] (w the blade width, R_IV carries the
//     machine's roll and pitch; the edge runs along V's y axis). With the centre at z_d the
//     point k is at z_d + o_k (R_IV ŷ)_z, so it stays on or above the design z_D(p_k) when
//       z_d ≥ z_floor = max_k (z_D(p_k) − o_k (R_IV ŷ)_z).
//     The control step applies z_d = max(z_d of the loading/carrying law, z_floor) — after the
//     reference anti-windup, so nothing lowers it again — and the law integrates on from there.
//     Points outside the design do not constrain; none inside: no floor.
//   finishing: entered in AUTO when the terrain (the nominal path z_G) at the edge and
//     `finish_lookahead` ahead is within ±`finish_tolerance` of the design; left when it is
//     more than `finish_exit` off at either (material above grade, or a hole below it: the
//     floor alone then). Never entered without a usable path. There the reference is
//       z_d = z_floor + h,  ḣ = v_t ż_CARRY (eq. 10–11),  0 ≤ h ≤ finish_max_lift,
//     so an underloaded blade sits on grade and the load and slip terms still lift it when the
//     machine is overloaded or slips (the paper's guards, relative to the design).
// The design itself (a rasterised grid, design::DesignGrid) is the caller's: the loop holds it
// through design::DesignExchange. A design not confirmed by its source within `max_age` is
// still followed (it is site data; dropping it would remove the guard) and reported.
// Real-time safe: step() does not allocate, lock or throw; explicit dt.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <limits>

#include "dozer/control/blade_law.hpp"
#include "dozer/design/grid.hpp"
#include "dozer/time/never.hpp"

namespace dozer::control {

struct DesignLawParams {
  bool enabled = true;             // false: a received design is reported but not followed
  double blade_width = 3.2;        // [m] machine (apply): the machine file's blade.width
  int edge_points = 5;             // points across the edge checked, both ends included (2..33)
  double finish_tolerance = 0.03;  // [m] terrain within ± this of the design: finishing
  double finish_exit = 0.08;       // [m] terrain more than this off it: finishing left
  double finish_lookahead = 2.0;   // [m] the terrain is also checked this far ahead on the path
  double finish_max_lift = 0.3;    // [m] finishing's load/slip guard lifts at most this
  double max_age = 30.0;           // [s] unconfirmed longer: FAULT flag DESIGN_STALE (still followed)
  // [m] the floor this far above the design: the edge follows its reference with the position
  // controller's error, so an edge that must itself stay on or above the design needs a margin
  // of that error (docs/design.md "Tolerances"). 0: the reference on the design.
  double clearance_target = 0.0;
};

// The design's state in ControlStatus.design_state.
enum class DesignState : std::uint8_t {
  kNone = 0,       // no design, or the edge is outside it, or not followed
  kGuarding = 1,   // the floor is below the law's reference
  kClamped = 2,    // the law's reference was below the floor: z_d = z_floor
  kFinishing = 3,  // following the design (z_d = z_floor + h)
};

struct DesignLawInput {
  const design::DesignGrid* grid = nullptr;  // nullptr: no design
  double t = 0.0;                  // [s] cycle time
  double t_confirmed = kNever;     // [s] the design's last confirmation (same clock)
  bool auto_active = false;        // the mode logic's AUTO this cycle
  Eigen::Vector3d p_IE_I = Eigen::Vector3d::Zero();  // [m] edge centre
  Eigen::Vector3d v_IE_I = Eigen::Vector3d::Zero();  // [m/s]
  Eigen::Matrix3d R_IV = Eigen::Matrix3d::Identity();
  PathView path;                   // the nominal path (terrain ahead), with `usable`
  double v_track = 0.0;            // v_t [m/s]
  double c_L_hat = 0.0, c_Ld = 0.5;  // [-]
  double slip_max = 0.0, slip_rate_max = 0.0;  // [-], [1/s]
  double z_d = 0.0;                // [m] the law's reference this cycle (after its anti-windup)
  double zdot_d = 0.0;             // [m/s] its rate
};

struct DesignLawOutput {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  bool present = false;     // a design is loaded and followed
  bool stale = false;       // not confirmed within max_age
  DesignState state = DesignState::kNone;
  double z_floor = kNaN;    // [m] lowest z_d keeping every edge point on or above the design
  double zdot_floor = 0.0;  // [m/s] its rate along the edge's motion
  double z_design = kNaN;   // [m] design under the edge centre
  double clearance = kNaN;  // [m] min over the edge points of (their z − design) at z_edge, measured
  double lift = 0.0;        // [m] finishing: h above the design
  double z_d = 0.0;         // [m] the reference to use: max(law, floor), or floor + h
  double zdot_d = 0.0;      // [m/s] its rate
};

class DesignLaw {
 public:
  explicit DesignLaw(const DesignLawParams& p = {}, const BladeLawParams& blade = {});
  const DesignLawOutput& step(const DesignLawInput& in, double dt);
  const DesignLawOutput& output() const { return out_; }
  const DesignLawParams& params() const { return p_; }

 private:
  void edge_floor(const DesignLawInput& in);
  bool terrain_near_grade(const DesignLawInput& in, double limit) const;

  DesignLawParams p_;
  BladeLawParams blade_;
  DesignLawOutput out_;
  bool finishing_ = false;
};

}  // namespace dozer::control
