// Blade elevation reference (paper §IV, eq. 7–11): the reference z_d [m, in I] of the cutting edge
// is integrated from
//   ż_d = v_e ∂z_G/∂s + v_t ż_i                                                 (eq. 7)
// where ∂z_G/∂s comes from the nominal path (common/spline; 0 when the feedforward is off or the
// path is stale — the paper's reactive-only baseline), v_e is the edge's horizontal speed along
// the path [m/s], v_t the track speed from rpm [m/s], and ż_i [m/m] the subtask term:
//   loading  (eq. 8–9):  ż_LOAD = α_Δp α_ct Δz,
//                        α_Δp = min(1, ‖p_B − p_0‖ / Δp),
//                        α_ct = clamp((c_L0 − ĉ_L) / (c_L0 − c_L1), 0, 1)
//   carrying (eq. 10–11): ż_CARRY = k_f f_ε(ĉ_L − c_Ld) + k_s (max(s_L, s_R) − s_0)
//                        (slip term only while max(s) > s_0 and max(ṡ) > 0),
//                        f_ε(u) = sign(u) u² / (sign(u) u + ε), ε = ε+ for u > 0, ε− for u < 0.
// Grade prediction (ours, not the paper's): c_L = F_L / W_v carries the grade under the tracks,
// so a crest or a ledge moves it at once by the change of grade. The machine drives on the
// surface its own edge cut, so that change is known metres ahead: the law records the edge's
// path (the cut surface; the nominal path where the blade runs above it) along its travel, takes
// the grade a track of length l sees now and after grade_lookahead of travel (secants over l of
// that record, behind the edge by the edge-to-track distance), and regulates the predicted load
// in eq. 10: u = ĉ_L + k_g (g_ahead − g_now) − c_Ld. Once the tracks are there ĉ_L holds the
// grade itself and the prediction is 0 again, so it moves the timing, not the target.
// Loading → carrying when ĉ_L ≥ c_Ld, or max(s) ≥ s_0, or (optional) after max_loading_distance.
// Since ż_i multiplies v_t, Δz, k_f and k_s are slopes: metres of elevation per metre travelled.
// Real-time safe (no allocation, lock or exception); explicit dt.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>

#include "dozer/spline/piecewise_cubic.hpp"
#include "dozer/time/never.hpp"

namespace dozer::control {

enum class Subtask : std::uint8_t { kNone = 0, kLoading = 1, kCarrying = 2 };  // as ControlStatus

struct BladeLawParams {
  double dig_slope = -0.05;      // Δz of eq. 8 [m/m] (negative: the blade goes down)
  double ramp_distance = 1.0;    // Δp of eq. 9b [m]
  double c_L0_ratio = 0.75;      // c_L0 = ratio · c_Ld: no further digging above it (eq. 9c) [-]
  double c_L1_ratio = 0.60;      // c_L1 = ratio · c_Ld: digging starts to reduce above it [-]
  double max_loading_distance = 15.0;  // [m] loading ends after this much travel (0: never)
  double k_f = 0.3;              // eq. 10 load gain [m/m]
  double k_s = 0.5;              // eq. 10 slip gain [m/m]
  double s0 = 0.15;              // eq. 10 slip threshold s_0 [-]
  double eps_plus = 0.05;        // eq. 11 ε for ĉ_L > c_Ld (fast reaction) [-]
  double eps_minus = 0.15;       // eq. 11 ε for ĉ_L < c_Ld (gradual), ε+ < ε− [-]
  double zdot_max = 0.3;         // |ż_d| limit [m/s]
  // [m] ∂z_G/∂s of eq. 7 as the secant over this window centred on the edge,
  // (z_G(s + w/2) − z_G(s − w/2)) / w, instead of the spline's point slope: the blade is a
  // rigid edge, and the cubic between 0.2 m knots carries the map's cell-to-cell noise into
  // its slope. 0: the point slope. 2 m ≈ the track's 2.5 m on the ground: the body follows
  // the ground over that length anyway.
  double slope_window = 2.0;
  // [m] falling ground taken this much later than rising ground (0: off, the centred secant).
  // The reference follows the higher of two window averages of z_G: the centred one and one
  // shifted back by this lag; eq. 7's slope is the derivative of that envelope. A rise is still
  // anticipated by the centred window, a drop (a ledge's lip, a wave's back) is followed only
  // when the lagged window reaches it, so the edge does not cut deeper before the ground falls
  // (the paper §I: positive gradients cause slip, and cutting into a drop early adds depth
  // while the pile is full). Both averages agree on uniform ground, so the envelope ends a
  // feature at the same height as the centred one: no drift, only timing. At most slope_window.
  double slope_lag_down = 0.0;
  // Step lag (ours; docs/control.md "Step lag"): [1] ground falling faster than this grade is a
  // step, not terrain a smooth window describes (0: off, the centred secant). The path is split
  // into a step part, the fall beyond this grade, z_S(s) = ∫ min(0, ∂z_G/∂s + g) ds, and the
  // rest, which falls nowhere faster than g; eq. 7's slope is the centred secant of the rest plus
  // the secant of the step part slope_step_lag [m] behind the edge. Ground that falls nowhere
  // faster than g (a grade, a wave: periodic_3m's 3 m, 0.12 m waves fall at most 0.25) keeps
  // the centred secant exactly; with g below that, the steepest part of each flank is lagged,
  // continuously (no kink). A ledge's face falls faster, and with the lag w/2 its drop starts
  // when the edge is at the lip instead of w/2 before it. Rising steps keep the centred secant (anticipated as before).
  // Behind the edge, where the path has no data (it starts at the edge), every window of it
  // (the centred one too) reads z_G as the paths said at the edge when it passed there (a record
  // like the surface record below), not the path's linear extension the option-off secant reads:
  // so with the option on the slope differs on any ground behind the edge (docs: sweep 3).
  // slope_step_follow false: the step part is not fed forward at all (the lagged secant is left
  // out): eq. 10's load term finds the lower level, as in the reactive-only law, while the
  // smooth part of the path is followed as before. A fall beyond g that is no ledge (the
  // steepest part of a wave's flank) then leaves the reference that much higher per flank, to
  // be taken back by eq. 10.
  double slope_step_grade = 0.0;
  double slope_step_lag = 1.0;
  bool slope_step_follow = true;
  // [m] when a new path arrives, the step between its slope and the last one at the edge fades
  // linearly over this distance of travel (successive paths differ at the window's ends; without
  // it every 1 s handover is a step in ∂z_G/∂s of up to 0.01). 0: the step at once.
  double slope_handover_length = 2.0;
  // [1] the largest step in that slope the handover fades, for a new path that rises more than
  // the last one (up) and one that falls more (down); the part of a step beyond it is taken at
  // once. Successive paths differ by up to ~0.01 at the window's ends (noise); a larger step is
  // terrain the newer path sees better (a ledge coming into view), and fading it carries the
  // older path's error over the handover length (on a 0.25 m ledge up: the rise cancelled, the
  // blade against the face). 0: no limit.
  double slope_handover_max_up = 0.01;
  double slope_handover_max_down = 0.01;
  // Handover rise (ours; docs/control.md "Handover rise"): [m] when a new path puts the ground at
  // the edge more than slope_handover_rise_min [m] higher than the path in use did, that rise is
  // fed forward as an extra slope rise / length over this much travel (0: off). The slope is
  // eq. 7's only input from the path, so a level step between two paths at the edge (a natural
  // start on a ledge's top: the map's window median put the face behind the edge) is otherwise
  // lost, and the edge meets the face that much too low. Falls are not fed (the load term finds
  // a lower level without digging into it early).
  double slope_handover_rise_length = 0.0;
  double slope_handover_rise_min = 0.03;
  // Grade prediction (header comment): gain k_g on the predicted change of the tracks' grade
  // [-] (0: off, the paper's law) and how far ahead [m] of travel it looks (at most the distance
  // from the edge back to the track's front end, where the record ends).
  double grade_gain = 1.0;
  double grade_lookahead = 1.5;
};

// Eq. 9 (α_L = α_Δp α_ct).
double eq9_alpha(double distance, double c_L_hat, double c_L0, double c_L1, double ramp_distance);
// Eq. 11.
double eq11_f_eps(double u, double eps_plus, double eps_minus);
// Eq. 10.
double eq10_carry(double c_L_hat, double c_Ld, double slip_max, double slip_rate_max,
                  const BladeLawParams& p);

// The nominal path as the control loop holds it: z_G(s) along `heading` from `start_I`.
struct PathView {
  const spline::PiecewiseCubic* curve = nullptr;
  Eigen::Vector2d start_I = Eigen::Vector2d::Zero();  // [m] (x, y) in I where s = 0
  double heading = 0.0;  // [rad] yaw in I of the direction of s
  double t_fit = kNever;  // [s] when the path was fitted: a new value is a new path (handover)
  bool usable = false;   // fresh, valid and checked: feedforward may use it
};

struct BladeLawInput {
  Eigen::Vector3d p_IE_I = Eigen::Vector3d::Zero();  // [m] measured edge position in I
  Eigen::Vector3d v_IE_I = Eigen::Vector3d::Zero();  // [m/s] measured edge velocity in I
  double v_track = 0.0;       // v_t [m/s]
  double c_L_hat = 0.0;       // ĉ_L [-]
  double c_Ld = 0.5;          // target [-]
  double slip_left = 0.0, slip_right = 0.0;            // [-] low-passed
  double slip_rate_left = 0.0, slip_rate_right = 0.0;  // [1/s]
  bool feedforward = true;    // operator's switch
  PathView path;
  // Grade prediction: horizontal distance from the edge back to the middle of the tracks'
  // contact along the heading [m], and the tracks' length on the ground [m].
  double track_behind_edge = 0.0;
  double track_length = 0.0;
};

struct BladeLawOutput {
  Subtask subtask = Subtask::kNone;
  double z_d = 0.0;        // [m]
  double zdot_d = 0.0;     // [m/s]
  double zdot_i = 0.0;     // [m/m] subtask term
  double alpha_L = 0.0;    // eq. 9 [-] (loading)
  double z_G = 0.0;        // [m] nominal path at the edge (0 without a path)
  double dzG_ds = 0.0;     // [1] gradient used in eq. 7
  double s = 0.0;          // [m] edge arc length on the path
  double v_e = 0.0;        // [m/s]
  double distance = 0.0;   // [m] ‖p_B − p_0‖ since engage
  double travel = 0.0;     // [m] the edge's travel along the heading since engage (∫ v_e dt)
  double grade_now = 0.0;    // [1] grade of the recorded surface under the tracks (0: unknown)
  double grade_change = 0.0; // [1] predicted change of that grade after grade_lookahead
  bool grade_known = false;  // the record covers the tracks now and ahead
  bool feedforward_active = false;
  bool transitioned = false;  // loading → carrying happened this cycle
};

class BladeLaw {
 public:
  explicit BladeLaw(const BladeLawParams& p = {});
  // Engage: loading from the current edge position and elevation.
  void engage(const Eigen::Vector3d& p_IE_I);
  void disengage();
  const BladeLawOutput& step(const BladeLawInput& in, double dt);
  const BladeLawOutput& output() const { return out_; }
  // The position controller saturated against the reference: hold z_d where the edge can go
  // (anti-windup of the reference), e.g. on the frozen layer.
  void hold_reference(double z);

  // The surface record: one sample of the surface the edge left every kSurfaceStep of travel,
  // the newest kSurfaceSamples of them (kSurfaceSamples · kSurfaceStep metres behind the edge).
  static constexpr double kSurfaceStep = 0.1;  // [m]
  static constexpr int kSurfaceSamples = 80;   // 8 m: the edge-to-track-rear distance and margin
  // Step lag: z_S is summed over cells of this length on a grid fixed in s (so the slope moves
  // continuously with the edge), at most kStepCells of them (slope_window + slope_step_lag, each
  // at most 5 m).
  static constexpr double kStepCell = 0.1;  // [m]
  static constexpr int kStepCells = 104;

 private:
  // z: the surface the edge leaves; z_path: the nominal path at the edge (NaN: none usable).
  void record_surface(double z, double z_path);
  // The recorded surface at travel d [m]; false outside the record.
  bool surface_at(double d, double& z) const { return record_at(surface_, d, z); }
  // Either ring at travel d [m]; false outside the record (a NaN sample reads as one).
  bool record_at(const std::array<double, kSurfaceSamples>& ring, double d, double& z) const;
  // z_G at s for the step lag: the path ahead of the edge, and behind it (where the path has no
  // data: it starts at the edge) what the paths said at the edge when it passed there.
  double step_lag_z(const spline::PiecewiseCubic& curve, double s_edge, double x) const;
  // Grade over the track's length centred at travel d; false outside the record.
  bool grade_at(double d, double length, double& g) const;
  void predict_grade(const BladeLawInput& in);
  // ∂z_G/∂s at s of eq. 7 from the window (slope_window, slope_lag_down, slope_step_grade;
  // header of the params).
  double path_slope(const spline::PiecewiseCubic& curve, double s) const;
  // The step part's secant correction of slope_step_grade: (ΔS(s − lag) − ΔS(s)) / w, ΔS the
  // rise of z_S over the window centred there.
  double step_correction(const spline::PiecewiseCubic& curve, double s) const;


  BladeLawParams p_;
  BladeLawOutput out_;
  Eigen::Vector2d p0_ = Eigen::Vector2d::Zero();
  // Path handover of ∂z_G/∂s (see slope_handover_length).
  double slope_out_ = 0.0;        // the slope last used
  bool have_slope_ = false;       // slope_out_ holds a value (since the path appeared)
  double last_t_fit_ = kNever;    // [s] fit time of the path in use
  double handover_offset_ = 0.0;  // old − new slope at the handover
  double handover_d_ = 0.0;       // [m] travelled since the handover
  double rise_ = 0.0;             // [m] handover rise being fed (slope_handover_rise_length)
  double rise_d_ = 0.0;           // [m] travelled since it started
  std::array<double, kSurfaceSamples> surface_{};  // ring: sample k at surface_[k % N]
  std::array<double, kSurfaceSamples> nominal_{};  // z_G at the edge, same samples (step lag)
  double step_grid_origin_ = 0.0;  // [m] the path start along its heading in I (step lag grid)
  long surface_next_ = 0;         // index of the next sample to take (travel kSurfaceStep · k)
};

}  // namespace dozer::control
