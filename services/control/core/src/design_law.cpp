#include "dozer/control/design_law.hpp"

#include <algorithm>
#include <cmath>

namespace dozer::control {

DesignLaw::DesignLaw(const DesignLawParams& p, const BladeLawParams& blade) : p_(p), blade_(blade) {
  p_.edge_points = std::clamp(p_.edge_points, 2, 33);
}

// The floor over the edge points, its rate, and the measured clearance.
void DesignLaw::edge_floor(const DesignLawInput& in) {
  const Eigen::Vector3d y_I = in.R_IV.col(1);  // the edge's direction in I (roll, pitch, yaw)
  const int n = p_.edge_points;
  const Eigen::Vector2d v_xy = in.v_IE_I.head<2>();
  double floor = -std::numeric_limits<double>::infinity();
  double zdot = 0.0, clearance = std::numeric_limits<double>::infinity();
  for (int k = 0; k < n; ++k) {
    const double o = p_.blade_width * (static_cast<double>(k) / (n - 1) - 0.5);  // [m] from the centre
    const Eigen::Vector3d p = in.p_IE_I + o * y_I;
    const design::DesignSample s = in.grid->at(p.x(), p.y());
    if (!s.valid) continue;
    const double f = s.z + p_.clearance_target - o * y_I.z();
    if (f > floor) {
      floor = f;
      zdot = s.dz_dx * v_xy.x() + s.dz_dy * v_xy.y();
    }
    clearance = std::min(clearance, p.z() - s.z);
  }
  const design::DesignSample c = in.grid->at(in.p_IE_I.x(), in.p_IE_I.y());
  if (c.valid) out_.z_design = c.z;
  if (std::isfinite(floor)) {
    out_.z_floor = floor;
    out_.zdot_floor = zdot;
    out_.clearance = clearance;
  }
}

// The terrain (the nominal path) at the edge and finish_lookahead ahead is within `limit` of the
// design there (above or below).
bool DesignLaw::terrain_near_grade(const DesignLawInput& in, double limit) const {
  if (!in.path.usable || in.path.curve == nullptr || in.path.curve->empty()) return false;
  const Eigen::Vector2d dir(std::cos(in.path.heading), std::sin(in.path.heading));
  const double s0 = (in.p_IE_I.head<2>() - in.path.start_I).dot(dir);
  for (const double d : {0.0, p_.finish_lookahead}) {
    const Eigen::Vector2d p = in.p_IE_I.head<2>() + d * dir;
    const design::DesignSample s = in.grid->at(p.x(), p.y());
    if (!s.valid) return false;
    const double z_G = in.path.curve->evaluate(s0 + d).z;
    if (!(std::abs(z_G - s.z) <= limit)) return false;
  }
  return true;
}

const DesignLawOutput& DesignLaw::step(const DesignLawInput& in, double dt) {
  out_.present = in.grid != nullptr && !in.grid->empty() && p_.enabled;
  out_.stale = out_.present && age(in.t, in.t_confirmed) > p_.max_age;
  out_.state = DesignState::kNone;
  out_.z_floor = out_.z_design = out_.clearance = DesignLawOutput::kNaN;
  out_.zdot_floor = 0.0;
  out_.z_d = in.z_d;
  out_.zdot_d = in.zdot_d;
  if (out_.present) edge_floor(in);
  const bool at_design = out_.present && std::isfinite(out_.z_floor);
  if (!in.auto_active || !at_design) {
    finishing_ = false;
    out_.lift = 0.0;
    return out_;
  }
  // Finishing: entered near grade, left once material shows above the exit height.
  if (!finishing_ && terrain_near_grade(in, p_.finish_tolerance)) {
    finishing_ = true;
    out_.lift = std::clamp(in.z_d - out_.z_floor, 0.0, p_.finish_max_lift);  // no jump down
  } else if (finishing_ && !terrain_near_grade(in, p_.finish_exit)) {
    finishing_ = false;
  }
  if (finishing_) {
    // ḣ = v_t ż_CARRY (eq. 10–11): lifts on overload or slip, settles on grade when underloaded.
    const double zdot_i = eq10_carry(in.c_L_hat, in.c_Ld, in.slip_max, in.slip_rate_max, blade_);
    const double h = out_.lift + in.v_track * zdot_i * dt;
    const double h_clamped = std::clamp(h, 0.0, p_.finish_max_lift);
    const double hdot = dt > 0.0 ? (h_clamped - out_.lift) / dt : 0.0;
    out_.lift = h_clamped;
    out_.z_d = out_.z_floor + out_.lift;
    out_.zdot_d = std::clamp(out_.zdot_floor + hdot, -blade_.zdot_max, blade_.zdot_max);
    out_.state = DesignState::kFinishing;
    return out_;
  }
  out_.lift = 0.0;
  if (in.z_d < out_.z_floor) {
    out_.z_d = out_.z_floor;
    out_.zdot_d = std::max(in.zdot_d, out_.zdot_floor);
    out_.state = DesignState::kClamped;
  } else {
    out_.state = DesignState::kGuarding;
  }
  return out_;
}

}  // namespace dozer::control
