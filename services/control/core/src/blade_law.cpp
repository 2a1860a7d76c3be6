#include "dozer/control/blade_law.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace dozer::control {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

double eq9_alpha(double distance, double c_L_hat, double c_L0, double c_L1, double ramp_distance) {
  const double a_dp = ramp_distance > 0.0 ? std::min(1.0, distance / ramp_distance) : 1.0;  // 9b
  const double a_ct = std::clamp((c_L0 - c_L_hat) / (c_L0 - c_L1), 0.0, 1.0);               // 9c
  return a_dp * a_ct;                                                                         // 9a
}

double eq11_f_eps(double u, double eps_plus, double eps_minus) {
  if (u == 0.0) return 0.0;
  const double eps = u > 0.0 ? eps_plus : eps_minus;
  const double su = std::abs(u);  // sign(u) u
  return (u > 0.0 ? 1.0 : -1.0) * u * u / (su + eps);
}

double eq10_carry(double c_L_hat, double c_Ld, double slip_max, double slip_rate_max,
                  const BladeLawParams& p) {
  double z = p.k_f * eq11_f_eps(c_L_hat - c_Ld, p.eps_plus, p.eps_minus);
  if (slip_max > p.s0 && slip_rate_max > 0.0) z += p.k_s * (slip_max - p.s0);
  return z;
}

BladeLaw::BladeLaw(const BladeLawParams& p) : p_(p) {}

void BladeLaw::engage(const Eigen::Vector3d& p_IE_I) {
  out_ = BladeLawOutput{};
  surface_next_ = 0;
  out_.subtask = Subtask::kLoading;
  out_.z_d = p_IE_I.z();
  p0_ = p_IE_I.head<2>();
}

void BladeLaw::disengage() {
  out_.subtask = Subtask::kNone;
  out_.zdot_d = 0.0;
  out_.zdot_i = 0.0;
}

void BladeLaw::hold_reference(double z) { out_.z_d = z; }

void BladeLaw::record_surface(double z, double z_path) {
  // Every sample point passed since the last cycle gets this cycle's surface (at 0.45 m/s and
  // 5 ms the edge moves 2 mm per cycle, so this is one sample at most but after a gap; a gap
  // longer than the record restarts it there).
  if (!std::isfinite(out_.travel)) return;
  const long due = static_cast<long>(std::floor(out_.travel / kSurfaceStep)) + 1;
  if (due - surface_next_ > kSurfaceSamples) surface_next_ = due - kSurfaceSamples;
  while (surface_next_ * kSurfaceStep <= out_.travel) {
    surface_[static_cast<std::size_t>(surface_next_ % kSurfaceSamples)] = z;
    nominal_[static_cast<std::size_t>(surface_next_ % kSurfaceSamples)] = z_path;
    ++surface_next_;
  }
}

bool BladeLaw::record_at(const std::array<double, kSurfaceSamples>& ring, double d,
                         double& z) const {
  const long newest = surface_next_ - 1;
  const long oldest = std::max(0L, surface_next_ - kSurfaceSamples);
  if (newest < 1 || !(d >= oldest * kSurfaceStep) || d > newest * kSurfaceStep) return false;
  const long k = std::min(newest - 1, static_cast<long>(std::floor(d / kSurfaceStep)));
  const double f = d / kSurfaceStep - static_cast<double>(k);
  const double z0 = ring[static_cast<std::size_t>(k % kSurfaceSamples)];
  const double z1 = ring[static_cast<std::size_t>((k + 1) % kSurfaceSamples)];
  z = z0 + f * (z1 - z0);
  return std::isfinite(z);
}

bool BladeLaw::grade_at(double d, double length, double& g) const {
  double z_front = 0.0, z_rear = 0.0;
  if (!surface_at(d + 0.5 * length, z_front) || !surface_at(d - 0.5 * length, z_rear)) return false;
  g = (z_front - z_rear) / length;
  return true;
}

void BladeLaw::predict_grade(const BladeLawInput& in) {
  out_.grade_known = false;
  out_.grade_now = 0.0;
  out_.grade_change = 0.0;
  if (p_.grade_gain <= 0.0 || in.track_length <= 0.0) return;
  // The record ends at the edge: the track's front end may look at most that far ahead.
  const double reach = in.track_behind_edge - 0.5 * in.track_length;
  const double ahead = std::min(p_.grade_lookahead, reach);
  if (ahead <= 0.0) return;
  const double d_track = out_.travel - in.track_behind_edge;
  double g_now = 0.0, g_ahead = 0.0;
  if (!grade_at(d_track, in.track_length, g_now) ||
      !grade_at(d_track + ahead, in.track_length, g_ahead))
    return;
  out_.grade_known = true;
  out_.grade_now = g_now;
  out_.grade_change = g_ahead - g_now;
}

double BladeLaw::path_slope(const spline::PiecewiseCubic& curve, double s) const {
  const double w = p_.slope_window;
  const double h = 0.5 * w;
  auto secant = [&](double c) { return (curve.evaluate(c + h).z - curve.evaluate(c - h).z) / w; };
  if (p_.slope_step_grade > 0.0) {
    // The step lag's windows read the ground behind the edge from the record (step_lag_z), the
    // centred secant too, or the two would disagree once the lip is behind the edge.
    const double centred = (curve.evaluate(s + h).z - step_lag_z(curve, s, s - h)) / w;
    return centred + step_correction(curve, s);
  }
  const double centred = secant(s);
  const double lag = std::min(p_.slope_lag_down, w);
  if (!(lag > 0.0)) return centred;
  // The envelope max(A(s), A(s − lag)) of the window average A (header): its slope is the
  // secant of the higher one. A(s − lag) − A(s) by the trapezoid rule, at most kSteps points
  // per window (bounded work per cycle).
  constexpr int kSteps = 20;
  const double ds = w / kSteps;
  auto average = [&](double c) {
    double sum = 0.5 * (curve.evaluate(c - h).z + curve.evaluate(c + h).z);
    for (int k = 1; k < kSteps; ++k) sum += curve.evaluate(c - h + k * ds).z;
    return sum / kSteps;
  };
  return average(s - lag) > average(s) ? secant(s - lag) : centred;
}

double BladeLaw::step_lag_z(const spline::PiecewiseCubic& curve, double s_edge, double x) const {
  double z = 0.0;
  if (x < s_edge && record_at(nominal_, out_.travel - (s_edge - x), z)) return z;
  return curve.evaluate(x).z;
}

double BladeLaw::step_correction(const spline::PiecewiseCubic& curve, double s) const {
  // z_G = z_R + z_S with z_S(s) = ∫ min(0, ∂z_G/∂s + g) ds, the fall beyond the grade g (header
  // of the params). Eq. 7's slope is the centred secant of z_R plus the secant of z_S lag behind:
  //   (ΔG(s) − ΔS(s) + ΔS(s − lag)) / w,  Δ· the rise over the window centred there,
  // so this returns (ΔS(s − lag) − ΔS(s)) / w: 0 wherever the ground nowhere in the two windows
  // falls faster than g. z_S is summed over kStepCell cells of a grid fixed in s and linear
  // within a cell, so the correction is continuous in s.
  const double w = p_.slope_window;
  const double h = 0.5 * w;
  const double lag = p_.slope_step_follow ? std::clamp(p_.slope_step_lag, 0.0, w) : 0.0;
  const double g = p_.slope_step_grade;
  const double lo = s - h - lag;  // the lagged window's rear end
  const double hi = s + h;        // the centred window's front end
  if (!std::isfinite(lo) || !std::isfinite(hi)) return 0.0;
  // The grid is fixed on the ground (along the heading in I), not in the path's s: each path
  // starts at the edge, and a grid moving with it would cut a ledge's face differently each time.
  const double o = step_grid_origin_;
  const double k_lo = std::floor((lo + o) / kStepCell);
  const int n = std::min(kStepCells, static_cast<int>(std::ceil((hi + o) / kStepCell) - k_lo));
  if (n < 1) return 0.0;
  // zs[j]: z_S at the grid point (k_lo + j) δ relative to the first; cell[j] its rise over cell j.
  std::array<double, kStepCells + 1> zs{};
  std::array<double, kStepCells> cell{};
  // Behind the edge the lagged window needs the ground the edge has passed: the path starts at
  // the edge, and its linear extension would lose a ledge as soon as the lip is behind it.
  double z_prev = step_lag_z(curve, s, k_lo * kStepCell - o);
  for (int j = 0; j < n; ++j) {
    const double z = step_lag_z(curve, s, (k_lo + j + 1) * kStepCell - o);
    cell[j] = std::min(0.0, z - z_prev + g * kStepCell);
    zs[j + 1] = zs[j] + cell[j];
    z_prev = z;
  }
  auto z_step = [&](double x) {
    const double u = (x + o) / kStepCell - k_lo;
    const int j = std::clamp(static_cast<int>(std::floor(u)), 0, n - 1);
    return zs[j] + (u - j) * cell[j];
  };
  const double rise_lagged = p_.slope_step_follow ? z_step(hi - lag) - z_step(lo) : 0.0;
  const double rise_centred = z_step(hi) - z_step(s - h);
  return (rise_lagged - rise_centred) / w;
}

const BladeLawOutput& BladeLaw::step(const BladeLawInput& in, double dt) {
  out_.transitioned = false;
  // Nominal path at the edge: s along the path heading (the paper's distance from the start,
  // measured along the heading so sideways drift does not advance s).
  const Eigen::Vector2d dir(std::cos(in.path.heading), std::sin(in.path.heading));
  const bool has_path = in.path.curve != nullptr && !in.path.curve->empty();
  out_.v_e = in.v_IE_I.head<2>().dot(dir);
  if (has_path) {
    out_.s = (in.p_IE_I.head<2>() - in.path.start_I).dot(dir);
    step_grid_origin_ = in.path.start_I.dot(dir);
    const spline::Sample g = in.path.curve->evaluate(out_.s);
    const double z_G_before = out_.z_G;  // the last cycle's, on the path then in use
    out_.z_G = g.z;
    out_.feedforward_active = in.feedforward && in.path.usable;
    double slope = p_.slope_window > 0.0 ? path_slope(*in.path.curve, out_.s) : g.dzds;
    // Path handover: each new path (every second) differs from the last at the secant's ends,
    // a step of up to 0.01 in ∂z_G/∂s that would put a kink into z_d at every handover. The
    // step is carried as an offset that fades linearly over slope_handover_length of travel,
    // so the slope is continuous and, once faded, the new path's own (no lag).
    if (!have_slope_ || in.path.t_fit != last_t_fit_) {
      // A non-finite slope (a broken path the step faulted on) must not live on in the offset.
      handover_offset_ = have_slope_ ? slope_out_ - slope : 0.0;
      if (!std::isfinite(handover_offset_)) handover_offset_ = 0.0;
      // offset < 0: the new path rises more than the last one (up); > 0: it falls more (down).
      if (p_.slope_handover_max_up > 0.0)
        handover_offset_ = std::max(handover_offset_, -p_.slope_handover_max_up);
      if (p_.slope_handover_max_down > 0.0)
        handover_offset_ = std::min(handover_offset_, p_.slope_handover_max_down);
      // Handover rise: a new path that puts the ground at the edge higher than the last one did
      // (a natural start on a ledge's top, docs/control.md "Handover rise") is a rise the slope
      // never showed; what is left of an earlier one carries on.
      const double L = p_.slope_handover_rise_length;
      if (L > 0.0) {
        const double left = rise_ * std::max(0.0, 1.0 - rise_d_ / L);
        const double old_here = z_G_before + slope_out_ * std::abs(out_.v_e) * dt;
        const double dz = have_slope_ && std::isfinite(g.z) && std::isfinite(old_here) ? g.z - old_here : 0.0;
        rise_ = left + (dz > p_.slope_handover_rise_min ? dz : 0.0);
        rise_d_ = 0.0;
      }
      handover_d_ = 0.0;
      last_t_fit_ = in.path.t_fit;
    } else {
      handover_d_ += std::abs(out_.v_e) * dt;
      rise_d_ += std::abs(out_.v_e) * dt;
    }
    const double w = p_.slope_handover_length > 0.0
                         ? std::max(0.0, 1.0 - handover_d_ / p_.slope_handover_length)
                         : 0.0;
    slope_out_ = slope + handover_offset_ * w;
    have_slope_ = true;
    const double L = p_.slope_handover_rise_length;
    slope = slope_out_ + (L > 0.0 && rise_ > 0.0 && rise_d_ < L ? rise_ / L : 0.0);
    out_.dzG_ds = out_.feedforward_active ? slope : 0.0;
  } else {
    have_slope_ = false;
    rise_ = 0.0;
    out_.s = 0.0;
    out_.z_G = 0.0;
    out_.feedforward_active = false;
    out_.dzG_ds = 0.0;
  }
  if (out_.subtask == Subtask::kNone) {
    out_.zdot_d = 0.0;
    out_.zdot_i = 0.0;
    return out_;
  }

  out_.distance = (in.p_IE_I.head<2>() - p0_).norm();
  out_.travel += out_.v_e * dt;
  // The surface the edge leaves: the edge where it cuts; where it runs above the nominal path
  // (the terrain ahead), the terrain stays.
  double z_surface = in.p_IE_I.z();
  if (has_path && in.path.usable && std::isfinite(out_.z_G)) z_surface = std::min(z_surface, out_.z_G);
  if (std::isfinite(z_surface))
    record_surface(z_surface, has_path && in.path.usable ? out_.z_G : kNaN);
  predict_grade(in);
  const double slip_max = std::max(in.slip_left, in.slip_right);
  const double slip_rate_max = std::max(in.slip_rate_left, in.slip_rate_right);
  if (out_.subtask == Subtask::kLoading) {
    const bool loaded = in.c_L_hat >= in.c_Ld;
    const bool slipping = slip_max >= p_.s0;
    const bool far = p_.max_loading_distance > 0.0 && out_.distance >= p_.max_loading_distance;
    if (loaded || slipping || far) {
      out_.subtask = Subtask::kCarrying;
      out_.transitioned = true;
    }
  }
  if (out_.subtask == Subtask::kLoading) {
    out_.alpha_L = eq9_alpha(out_.distance, in.c_L_hat, p_.c_L0_ratio * in.c_Ld,
                             p_.c_L1_ratio * in.c_Ld, p_.ramp_distance);
    out_.zdot_i = out_.alpha_L * p_.dig_slope;  // eq. 8
  } else {
    out_.alpha_L = 0.0;
    // Eq. 10 on the predicted load (header: grade prediction; 0 when the record is short).
    const double c_L_pred = in.c_L_hat + p_.grade_gain * out_.grade_change;
    out_.zdot_i = eq10_carry(c_L_pred, in.c_Ld, slip_max, slip_rate_max, p_);
  }
  out_.zdot_d = std::clamp(out_.v_e * out_.dzG_ds + in.v_track * out_.zdot_i, -p_.zdot_max,
                           p_.zdot_max);  // eq. 7
  out_.z_d += out_.zdot_d * dt;
  return out_;
}

}  // namespace dozer::control
