#include "dozer/sim/plant.hpp"

#include "dozer/geometry/rotation.hpp"
#include "dozer/sim/models.hpp"
#include "dozer/sim/route.hpp"
#include "worksite.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

namespace dozer::sim {
namespace {

constexpr double kG = 9.81;
constexpr double kLeverTolerance = 0.008;  // [rad] the operator's lever: close enough

// Smooth seeded noise: a coarse grid of N(0, sigma²) values (Box–Muller on mt19937_64, which is
// specified exactly by the standard, so the terrain is the same on every platform), bilinear.
class SmoothNoise {
 public:
  SmoothNoise(const TerrainSpec& t, std::uint64_t seed)
      : x0_(t.x_min), y0_(t.y_min), step_(t.roughness_length) {
    nx_ = static_cast<int>(std::ceil((t.x_max - t.x_min) / step_)) + 2;
    ny_ = static_cast<int>(std::ceil((t.y_max - t.y_min) / step_)) + 2;
    v_.resize(static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_));
    std::mt19937_64 rng(seed);
    constexpr double kScale = 1.0 / 18446744073709551616.0;  // 2^-64
    for (double& v : v_) {
      const double u1 = (static_cast<double>(rng()) + 1.0) * kScale;
      const double u2 = static_cast<double>(rng()) * kScale;
      v = t.roughness * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * 3.141592653589793 * u2);
    }
  }
  double operator()(double x, double y) const {
    const double fx = std::clamp((x - x0_) / step_, 0.0, nx_ - 1.001);
    const double fy = std::clamp((y - y0_) / step_, 0.0, ny_ - 1.001);
    const int ix = static_cast<int>(fx);
    const int iy = static_cast<int>(fy);
    const double tx = fx - ix;
    const double ty = fy - iy;
    auto at = [&](int a, int b) {
      return v_[static_cast<std::size_t>(b) * static_cast<std::size_t>(nx_) +
                static_cast<std::size_t>(a)];
    };
    return (at(ix, iy) * (1 - tx) + at(ix + 1, iy) * tx) * (1 - ty) +
           (at(ix, iy + 1) * (1 - tx) + at(ix + 1, iy + 1) * tx) * ty;
  }

 private:
  double x0_, y0_, step_;
  int nx_ = 0, ny_ = 0;
  std::vector<double> v_;
};

Terrain build_terrain(const Scenario& s, std::uint64_t seed) {
  if (s.terrain.window > 0.0) return build_window_terrain(s, seed);
  const TerrainSpec& t = s.terrain;
  const int nx = static_cast<int>(std::lround((t.x_max - t.x_min) / t.cell_size)) + 1;
  const int ny = static_cast<int>(std::lround((t.y_max - t.y_min) / t.cell_size)) + 1;
  Terrain terrain({t.x_min, t.y_min}, t.cell_size, nx, ny, 0.0);
  const SmoothNoise noise(t, seed);
  for (int ix = 0; ix < nx; ++ix) {
    const double x = t.x_min + ix * t.cell_size;
    const double z_smooth = profile_height(t, x);
    const double z_frozen = z_smooth - frozen_depth_at(t, x);
    for (int iy = 0; iy < ny; ++iy) {
      const double y = t.y_min + iy * t.cell_size;
      const double z = z_smooth + (t.roughness > 0.0 ? noise(x, y) : 0.0);
      terrain.set_node({ix, iy}, z, z_frozen);
    }
  }
  terrain.refresh_block_bounds();
  return terrain;
}

}  // namespace

Plant::Plant(const MachineParams& machine, const Scenario& scenario, std::uint64_t seed)
    : machine_(machine),
      scenario_(scenario),
      terrain_((validate(machine), validate(scenario), build_terrain(scenario, seed))),
      initial_terrain_(terrain_) {
  // The integrated planar position is that of the track contact centre; V follows from it.
  yaw_ = scenario.start_yaw;
  x_ = scenario.start_I.x() + std::cos(yaw_) * machine.track.contact_centre_x_V;
  y_ = scenario.start_I.y() + std::sin(yaw_) * machine.track.contact_centre_x_V;
  state_.beta = std::clamp(scenario.driver.initial_beta, machine.linkage.beta_min,
                           machine.linkage.beta_max);
  update_body(0.0, true);
  update_blade(0.0);
  state_.traction_limit = 0.0;
  v_prev_I_.setZero();
  state_.operator_engage = state_.distance >= scenario.driver.engage_distance;
  init_worksite(seed);
}

Plant::~Plant() = default;
Plant::Plant(Plant&&) noexcept = default;
Plant& Plant::operator=(Plant&&) noexcept = default;

bool Plant::finished() const {
  if (state_.t >= scenario_.duration || state_.phase == OperatorPhase::kDone || route_done_) return true;
  if (route_) return state_.distance >= scenario_.pass_length;
  const OperatorScript& d = scenario_.driver;
  return state_.phase == OperatorPhase::kForward && state_.pass_distance >= scenario_.pass_length &&
         state_.pass + 1 >= d.passes && !d.return_after_last;
}

Eigen::Vector2d Plant::pass_start(int k) const {
  const Eigen::Vector2d left(-std::sin(scenario_.start_yaw), std::cos(scenario_.start_yaw));
  return scenario_.start_I.head<2>() + static_cast<double>(k) * scenario_.driver.lateral_offset * left;
}

void Plant::set_valve_command(double u, double t) {
  if (!std::isfinite(u) || !std::isfinite(t)) return;
  command_ = std::clamp(u, -1.0, 1.0);
  last_command_t_ = t;
}

void Plant::set_track_speed_command(double left, double right) {
  script_drives_ = false;
  const double vmax = machine_.track.max_speed;
  track_cmd_ = {std::clamp(left, -vmax, vmax), std::clamp(right, -vmax, vmax)};
}

void Plant::step(double dt) {
  if (!(dt > 0.0)) return;
  if (worksite_) move_window();
  double left = dt;
  while (left > 1e-12) {
    const double h = std::min(kInternalStep, left);
    substep(h);
    left -= h;
  }
}

void Plant::substep(double dt) {
  apply_operator_script();
  update_tracks(dt);
  update_body(dt, false);
  update_blade(dt);
  if (++soil_counter_ >= kSoilEvery) {
    soil_counter_ = 0;
    interact_soil();
  }
  update_hst(dt);
  state_.t += dt;
  state_.operator_engage =
      route_ ? engage_route_ : state_.distance >= scenario_.driver.engage_distance;
}

void Plant::apply_operator_script() {
  const OperatorScript& d = scenario_.driver;
  const double t = state_.t;
  if (!d.open_loop_valve.empty() && t >= d.open_loop_valve.front().t) {
    while (valve_script_index_ + 1 < d.open_loop_valve.size() &&
           d.open_loop_valve[valve_script_index_ + 1].t <= t) {
      ++valve_script_index_;
    }
    set_valve_command(d.open_loop_valve[valve_script_index_].u, t);
  }
  if (!script_drives_) return;
  if (route_ && t >= d.start_delay) return apply_route();
  if (state_.phase == OperatorPhase::kForward && state_.pass_distance >= scenario_.pass_length &&
      (state_.pass + 1 < d.passes || d.return_after_last)) {
    state_.phase = OperatorPhase::kStopping;
  }
  if (state_.phase != OperatorPhase::kForward) {
    run_return_phases();
    return;
  }
  if (t < d.start_delay) {
    track_cmd_ = {0.0, 0.0};
    return;
  }
  double diff = 0.0;
  for (const auto& e : d.steering) {
    if (state_.pass_distance >= e.start_distance &&
        state_.pass_distance < e.start_distance + e.length) {
      diff += e.track_speed_difference;
    }
  }
  track_cmd_ = {d.speed - 0.5 * diff, d.speed + 0.5 * diff};
}

// The operator between passes: stop, leave the pile, lift, back up to the next start (steering
// onto its line), lower the blade, drive on. The operator's hand on the lift lever is a valve
// command given every substep (it overrides the controller's neutral, as the lever does on the
// machine; automatic control is disengaged in these phases).
void Plant::run_return_phases() {
  const OperatorScript& d = scenario_.driver;
  const double t = state_.t;
  const bool still = standing();
  switch (state_.phase) {
    case OperatorPhase::kStopping:
      track_cmd_ = {0.0, 0.0};
      if (still) {
        release_pile();
        state_.phase = OperatorPhase::kLifting;
      }
      break;
    case OperatorPhase::kLifting: {
      track_cmd_ = {0.0, 0.0};
      const double ground = terrain_.surface_height(state_.p_IE_I.x(), state_.p_IE_I.y());
      if (state_.p_IE_I.z() - ground >= d.lift_clearance ||
          state_.beta >= machine_.linkage.beta_max - 1e-3) {
        state_.phase = OperatorPhase::kReversing;
      } else {
        set_valve_command(0.6, t);
      }
      break;
    }
    case OperatorPhase::kReversing: {
      // Lane keeping while backing up: the heading is turned toward the next start's line
      // (lateral error e to the left of the line; backing up with the nose turned left by psi
      // moves the machine right at v·sin psi), the yaw rate toward that heading.
      const int target = state_.pass + 1 < d.passes ? state_.pass + 1 : state_.pass;
      const Eigen::Vector2d u0(std::cos(scenario_.start_yaw), std::sin(scenario_.start_yaw));
      const Eigen::Vector2d left0(-u0.y(), u0.x());
      const Eigen::Vector2d rel = state_.p_IV_I.head<2>() - pass_start(target);
      if (rel.dot(u0) <= 0.0) {
        track_cmd_ = {0.0, 0.0};
        state_.phase = OperatorPhase::kLowering;
        break;
      }
      const double e = rel.dot(left0);
      const double psi = std::remainder(yaw_ - scenario_.start_yaw, 2.0 * 3.141592653589793);
      const double psi_d = std::clamp(0.3 * e, -0.25, 0.25);
      const double diff = std::clamp(0.8 * (psi_d - psi) * machine_.track.gauge, -0.2, 0.2);
      const double v = -d.reverse_speed;
      track_cmd_ = {v - 0.5 * diff, v + 0.5 * diff};
      break;
    }
    case OperatorPhase::kLowering: {
      track_cmd_ = {0.0, 0.0};
      if (std::abs(d.initial_beta - state_.beta) < kLeverTolerance && still) {
        if (state_.pass + 1 < d.passes) {
          ++state_.pass;
          pass_start_distance_ = state_.distance;
          state_.pass_distance = 0.0;
          state_.phase = OperatorPhase::kForward;
        } else {
          state_.phase = OperatorPhase::kDone;
        }
      } else {
        operator_lever(d.initial_beta);
      }
      break;
    }
    case OperatorPhase::kForward:
    case OperatorPhase::kDone:
      track_cmd_ = {0.0, 0.0};
      break;
  }
}

bool Plant::standing() const {
  constexpr double kStill = 1e-3;  // [m/s] ground speed taken as standing
  return std::abs(state_.ground_speed[0]) < kStill && std::abs(state_.ground_speed[1]) < kStill &&
         std::abs(state_.track_speed[0]) < 0.01 && std::abs(state_.track_speed[1]) < 0.01;
}

// The valve's overlap passes no oil below ~0.1 of the spool: the hand gives at least 0.2 until
// the joint is within 0.008 rad (≈ 2.5 cm of edge height) of the target, or at a lift stop.
bool Plant::operator_lever(double beta_target) {
  const double err = beta_target - state_.beta;
  const bool at_stop = (err > 0.0 && state_.beta >= machine_.linkage.beta_max - 1e-3) ||
                       (err < 0.0 && state_.beta <= machine_.linkage.beta_min + 1e-3);
  if (std::abs(err) < kLeverTolerance || at_stop) {
    set_valve_command(0.0, state_.t);
    return false;
  }
  const double u = std::clamp(8.0 * err, -0.5, 0.5);
  set_valve_command(std::copysign(std::max(0.2, std::abs(u)), u), state_.t);
  return true;
}

// The pile stays where it is when the machine backs away: its triangular prism (section area
// V/w, sloping to zero pile_length ahead of the edge) becomes loose soil on the nodes ahead of
// the edge, scaled so that exactly V is deposited, and then slumps to the angle of repose where
// the blade held it up (Terrain::slump_loose: the heap's back and ends).
void Plant::release_pile() {
  const double V = state_.pile_volume;
  if (!(V > 0.0)) return;
  const double h = terrain_.cell_size();
  const double A = terrain_.cell_area();
  const Eigen::Matrix3d R_IE = state_.q_IE.toRotationMatrix();
  Eigen::Vector2d fwd(R_IE(0, 0), R_IE(1, 0));
  if (fwd.norm() < 1e-9) return;
  fwd.normalize();
  const Eigen::Vector2d left(-fwd.y(), fwd.x());
  const Eigen::Vector2d pe = state_.p_IE_I.head<2>();
  const double hw = 0.5 * machine_.blade.width;
  const double len = std::max(state_.pile_length, 2.0 * h);
  const Eigen::Vector2d corners[4] = {pe + hw * left, pe - hw * left, pe + hw * left + len * fwd,
                                      pe - hw * left + len * fwd};
  Eigen::Vector2d lo = corners[0], hi = corners[0];
  for (const auto& c : corners) {
    lo = lo.cwiseMin(c);
    hi = hi.cwiseMax(c);
  }
  const NodeIndex n0 = terrain_.nearest(lo.x() - h, lo.y() - h);
  const NodeIndex n1 = terrain_.nearest(hi.x() + h, hi.y() + h);
  auto weight = [&](NodeIndex nd) {
    const Eigen::Vector2d dd = terrain_.position(nd) - pe;
    const double ell = dd.dot(fwd);
    if (ell <= 0.0 || ell > len || std::abs(dd.dot(left)) > hw) return 0.0;
    return 1.0 - ell / len;
  };
  double sum = 0.0;
  for (int iy = n0.iy; iy <= n1.iy; ++iy)
    for (int ix = n0.ix; ix <= n1.ix; ++ix) sum += weight({ix, iy});
  if (!(sum > 0.0)) return;
  for (int iy = n0.iy; iy <= n1.iy; ++iy) {
    for (int ix = n0.ix; ix <= n1.ix; ++ix) {
      const double w = weight({ix, iy});
      if (w > 0.0) terrain_.deposit_loose({ix, iy}, V * w / (sum * A));
    }
  }
  // Without the blade's face behind it (and its end plates beside it) the prism's back and side
  // faces are vertical: loose soil cannot stand so, it runs down to its angle of repose. The
  // slumped heap spreads by at most its height / tan(repose) on each side; the deposit's peak
  // thickness (weight 1) bounds the height.
  const double tan_repose = std::tan(scenario_.soil.repose_angle);
  const double peak = V / (sum * A);
  const int grow = tan_repose > 0.0 ? static_cast<int>(std::ceil(peak / (tan_repose * h))) + 1 : 0;
  const NodeIndex s0{n0.ix - grow, n0.iy - grow};
  const NodeIndex s1{n1.ix + grow, n1.iy + grow};
  terrain_.slump_loose(s0, s1, tan_repose);
  grow_changed({std::max(0, s0.ix), std::max(0, s0.iy)},
               {std::min(terrain_.nx() - 1, s1.ix), std::min(terrain_.ny() - 1, s1.iy)});
  state_.released_loose_volume += V;
  state_.pile_volume = 0.0;
  state_.pile_height = state_.pile_length = 0.0;
  state_.force_pile = 0.0;
}

void Plant::grow_changed(NodeIndex n0, NodeIndex n1) {
  if (changed_.empty()) {
    changed_ = NodeBox{n0, n1};
  } else {
    changed_.lo = {std::min(changed_.lo.ix, n0.ix), std::min(changed_.lo.iy, n0.iy)};
    changed_.hi = {std::max(changed_.hi.ix, n1.ix), std::max(changed_.hi.iy, n1.iy)};
  }
}

// Longitudinal dynamics of each track carrying half the machine, solved implicitly for the
// ground speed v (the Janosi–Hanamoto force is stiff at small slip):
//   (m/2)·(v − v0)/dt = F_JH(s(v, v_t)) − R_i,   v >= 0.
void Plant::update_tracks(double dt) {
  const TrackParams& tp = machine_.track;
  const SoilParams& soil = scenario_.soil;
  const double m = machine_.body.mass;
  const double W = machine_.weight();
  const Eigen::Matrix3d R_IV = state_.q_IV.toRotationMatrix();
  const double cos_slope = std::max(0.0, R_IV(2, 2));
  const double L = tp.length_on_ground;
  // The soil's hardness where the tracks are scales its cohesion (soil_zones).
  const double cohesion = soil.cohesion * soil_hardness_at(scenario_.soil_zones, x_);
  const double f_max_track =
      traction_limit(tp.width * L, cohesion, 0.5 * W * cos_slope, soil.friction_angle);
  state_.traction_limit = 2.0 * f_max_track;

  state_.force_rolling = soil.rolling_resistance * W * cos_slope;
  state_.force_grade = W * R_IV(2, 0);                           // x_V·z_I: nose up resists
  const double pitch_inertia = -m * machine_.body.cg_height * pitch_acc_;  // nose-up pitch acc.
  state_.external_load = state_.force_cut + state_.force_pile + state_.force_frozen +
                         state_.force_rolling + state_.force_grade;
  // Skid steering: lateral resistance moment M_r = mu_t·W·L/4 (Wong), developed with yaw rate.
  const double yaw_rate = state_.w_IV_V.z();
  state_.turning_moment = soil.lateral_resistance * W * L / 4.0 *
                          std::tanh(yaw_rate / soil.steer_rate_ref);
  const double steer_force = state_.turning_moment / tp.gauge;

  const double a_lag = 1.0 - std::exp(-dt / tp.speed_lag);
  double inertia = 0.0;
  for (int i = 0; i < 2; ++i) {
    const auto k = static_cast<std::size_t>(i);
    double& vt_signed = state_.track_speed[k];
    vt_signed += (track_cmd_[k] - vt_signed) * a_lag;
    // Backing up is solved as the mirror image of driving forward (dir = −1: speeds and forces
    // negated), with the rolling resistance resisting the backward motion.
    const bool back = vt_signed < -1e-6;
    const double dir = back ? -1.0 : 1.0;
    const double vt = dir * vt_signed;
    const double v0 = dir * state_.ground_speed[k];
    const double side = (i == 0) ? -1.0 : 1.0;  // right track is outer in a left turn
    double R = 0.5 * (state_.external_load + pitch_inertia) + side * steer_force;
    if (back) R = -R + state_.force_rolling;
    const double mh = 0.5 * m / dt;
    const double kk = soil.shear_modulus_k;
    // g(v) and dg/dv (> 0): g is increasing in v, so a Newton step kept inside a shrinking
    // bracket converges in a few iterations (robust at the kink of eq. 15 at v = vt).
    auto g = [&](double v, double* dg) {
      const double s_v = slip_ratio(v, vt);
      const double e = std::exp(-std::abs(s_v) * L / kk);
      const double f = (s_v < 0.0 ? -1.0 : 1.0) * f_max_track * (1.0 - e);
      const double df_ds = f_max_track * L / kk * e;
      const double ds_dv = v <= vt ? -1.0 / vt : -vt / (v * v);
      *dg = mh - df_ds * ds_dv;
      return mh * (v - v0) - f + R;
    };
    double v = 0.0;
    double dg = 0.0;
    if (vt > 1e-6 && g(0.0, &dg) < 0.0) {
      double lo = 0.0;
      double hi = std::max(vt, v0) + 0.05;
      while (g(hi, &dg) < 0.0) hi *= 2.0;
      v = std::clamp(v0, lo, hi);
      for (int it = 0; it < 40; ++it) {
        const double gv = g(v, &dg);
        (gv < 0.0 ? lo : hi) = v;
        double next = v - gv / dg;
        if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
        const bool done = std::abs(next - v) < 1e-12 || hi - lo < 1e-12;
        v = next;
        if (done) break;
      }
    }
    const double slip = vt > 1e-6 ? slip_ratio(v, vt) : 0.0;
    const double force =
        vt > 1e-6 ? janosi_hanamoto_force(slip, f_max_track, L, soil.shear_modulus_k)
                  : std::min(R, f_max_track);
    if (back) {
      state_.ground_speed[k] = -v;
      state_.slip[k] = slip;  // eq. 15 on the speeds' magnitudes
      state_.track_force[k] = -force;
      inertia -= mh * (v - v0);
    } else {
      state_.ground_speed[k] = v;
      state_.slip[k] = slip;
      state_.track_force[k] = force;
      inertia += mh * (v - v0);
    }
    state_.wheel_rpm[k] = vt_signed / tp.wheel_radius * 60.0 / (2.0 * 3.141592653589793);
  }
  state_.force_inertia = inertia;
  state_.load_force = std::abs(state_.track_force[0]) + std::abs(state_.track_force[1]);
}

// Planar motion from the track ground speeds; height, pitch and roll settle onto the plane the
// terrain under the two tracks defines (least-squares line per track), through a damped
// second-order "suspension" so the body's angular rates and accelerations are smooth.
void Plant::update_body(double dt, bool initialise) {
  const TrackParams& tp = machine_.track;
  const double v = 0.5 * (state_.ground_speed[0] + state_.ground_speed[1]);
  const double yaw_rate = (state_.ground_speed[1] - state_.ground_speed[0]) / tp.gauge;
  const Eigen::Matrix3d R_prev = geometry::R_from_rpy(roll_, pitch_, yaw_);
  if (!initialise) {
    const Eigen::Vector3d fwd = R_prev.col(0);
    x_ += v * fwd.x() * dt;
    y_ += v * fwd.y() * dt;
    yaw_ += yaw_rate * dt;
    state_.distance += std::abs(v) * dt;
    if (state_.phase == OperatorPhase::kForward) state_.pass_distance = state_.distance - pass_start_distance_;
  }
  // Terrain under the tracks.
  const double c = std::cos(yaw_);
  const double s = std::sin(yaw_);
  const int n = std::min(scenario_.terrain.track_samples > 0 ? scenario_.terrain.track_samples
                                                             : tp.samples_per_track,
                         kMaxTrackSamples);
  double z_track[2];
  double g_track[2];
  std::array<double, kMaxTrackSamples> xs{};
  std::array<double, kMaxTrackSamples> zs{};
  for (int i = 0; i < 2; ++i) {
    const double yl = (i == 0 ? 0.5 : -0.5) * tp.gauge;
    for (int k = 0; k < n; ++k) {
      const double xl = (static_cast<double>(k) / (n - 1) - 0.5) * tp.length_on_ground;
      const double px = x_ + c * xl - s * yl;
      const double py = y_ + s * xl + c * yl;
      xs[static_cast<std::size_t>(k)] = xl;
      zs[static_cast<std::size_t>(k)] = terrain_.surface_height(px, py);
    }
    // Each track rests on the ground it can press on (unilateral soil springs, stiff beyond
    // track_sinkage_max): least squares on ordinary ground, tipping over a ledge's lip.
    const TrackSupport sup = track_support(xs.data(), zs.data(), n, scenario_.soil.track_sinkage,
                                           scenario_.soil.track_sinkage_max);
    g_track[i] = sup.slope;
    z_track[i] = sup.height;  // height at the contact centre
  }
  const double pitch_t = -std::atan(0.5 * (g_track[0] + g_track[1]));  // > 0 nose down
  const double roll_t = std::atan((z_track[0] - z_track[1]) / tp.gauge);
  const double zc_t = 0.5 * (z_track[0] + z_track[1]);
  if (initialise) {
    pitch_ = pitch_t;
    roll_ = roll_t;
    zc_ = zc_t;
    pitch_rate_ = roll_rate_ = zc_rate_ = pitch_acc_ = 0.0;
  } else {
    const double wn = 2.0 * 3.141592653589793 * tp.suspension_frequency;
    const double zeta = tp.suspension_damping;
    auto settle = [&](double& q, double& qd, double target, double qdd_min, double qdd_max) {
      const double qdd = std::clamp(wn * wn * (target - q) - 2.0 * zeta * wn * qd, qdd_min, qdd_max);
      qd += qdd * dt;
      q += qd * dt;
      return qdd;
    };
    // The attitude the tracks rest in can flip within millimetres of travel (the weight passing
    // a ledge's lip or the crest of a ridge of spoil under the tracks), and the spring would
    // pull the body over at tens of rad/s². What turns it then is gravity about that edge: a
    // body of radius of gyration k (L/√12 for contact length L) tipping about an edge with its
    // weight d beyond it gains g·d/(k² + d²), at most g/(2k) = g·√3/L (6.8 rad/s² for
    // L = 2.5 m; roll the same with the gauge B). Nor does the body fall faster than g.
    const double pitch_acc_max = kG * std::sqrt(3.0) / tp.length_on_ground;
    const double roll_acc_max = kG * std::sqrt(3.0) / tp.gauge;
    const double inf = std::numeric_limits<double>::infinity();
    pitch_acc_ = settle(pitch_, pitch_rate_, pitch_t, -pitch_acc_max, pitch_acc_max);
    settle(roll_, roll_rate_, roll_t, -roll_acc_max, roll_acc_max);
    settle(zc_, zc_rate_, zc_t, -kG, inf);
  }
  const Eigen::Matrix3d R_IV = geometry::R_from_rpy(roll_, pitch_, yaw_);
  // The body turns about the contact centre C, which is at (x_c, 0, z_g) in V.
  const Eigen::Vector3d p_IC(x_, y_, zc_);
  const Eigen::Vector3d p_IV =
      p_IC - R_IV * Eigen::Vector3d(tp.contact_centre_x_V, 0.0, tp.ground_z_V);

  const Eigen::Vector3d v_I =
      (initialise || dt <= 0.0) ? Eigen::Vector3d::Zero() : Eigen::Vector3d((p_IV - state_.p_IV_I) / dt);
  const Eigen::Vector3d a_I =
      (initialise || dt <= 0.0 || first_step_) ? Eigen::Vector3d::Zero()
                                               : Eigen::Vector3d((v_I - v_prev_I_) / dt);
  if (!initialise) first_step_ = false;
  v_prev_I_ = v_I;

  state_.p_IV_I = p_IV;
  state_.q_IV = Eigen::Quaterniond(R_IV);
  state_.v_IV_I = v_I;
  state_.yaw = yaw_;
  state_.pitch = pitch_;
  state_.roll = roll_;
  const double sp = std::sin(pitch_), cp = std::cos(pitch_);
  const double sr = std::sin(roll_), cr = std::cos(roll_);
  state_.w_IV_V = Eigen::Vector3d(roll_rate_ - yaw_rate * sp, pitch_rate_ * cr + yaw_rate * cp * sr,
                                  -pitch_rate_ * sr + yaw_rate * cp * cr);
  if (initialise) state_.w_IV_V.setZero();
  state_.a_IV_V = R_IV.transpose() * a_I;
  state_.f_IV_V = R_IV.transpose() * (a_I + Eigen::Vector3d(0.0, 0.0, kG));
}

// Valve → cylinder → joint angle; then the edge pose, stopped at the frozen layer.
void Plant::update_blade(double dt) {
  const ValveParams& vp = machine_.valve;
  const LinkageParams& lk = machine_.linkage;
  state_.valve_timed_out = age(state_.t, last_command_t_) > vp.command_timeout;
  state_.spool_command = state_.valve_timed_out ? 0.0 : command_;
  if (dt > 0.0) state_.spool = ValveModel::step_spool(state_.spool, state_.spool_command, dt, vp);
  const double q = ValveModel::flow(state_.spool, vp);
  double ldot = ValveModel::cylinder_speed(q, vp);
  double beta_rate = ldot / LiftLinkage::cylinder_length_dbeta(state_.beta, lk);
  double beta = state_.beta + beta_rate * dt;
  if (beta < lk.beta_min || beta > lk.beta_max) {
    beta = std::clamp(beta, lk.beta_min, lk.beta_max);
    beta_rate = 0.0;
    ldot = 0.0;
  }

  const Eigen::Matrix3d R_IV = state_.q_IV.toRotationMatrix();
  auto edge_point = [&](double b, double y) {
    const Eigen::Vector2d e = LiftLinkage::edge_V(b, lk);
    return Eigen::Vector3d(state_.p_IV_I + R_IV * Eigen::Vector3d(e.x(), y, e.y()));
  };
  // Deepest intrusion of the edge (centre and both ends) into the frozen layer.
  const double hw = 0.5 * machine_.blade.width;
  auto intrusion = [&](double b) {
    double worst = -std::numeric_limits<double>::infinity();
    for (double y : {-hw, 0.0, hw}) {
      const Eigen::Vector3d p = edge_point(b, y);
      worst = std::max(worst, terrain_.frozen_height(p.x(), p.y()) - p.z());
    }
    return worst;
  };
  double depth_in_frozen = intrusion(beta);
  if (depth_in_frozen > 0.0) {
    // The cylinder stalls: lift the joint until the edge rests on the frozen top (two Newton
    // steps on the edge height; the linkage is smooth).
    for (int it = 0; it < 3 && depth_in_frozen > 1e-6; ++it) {
      const Eigen::Vector2d de = LiftLinkage::edge_V_dbeta(beta, lk);
      const double dz = (R_IV * Eigen::Vector3d(de.x(), 0.0, de.y())).z();
      if (dz <= 1e-6) break;
      beta = std::min(lk.beta_max, beta + depth_in_frozen / dz);
      depth_in_frozen = intrusion(beta);
    }
    state_.frozen_contact = true;
    beta_rate = 0.0;
    ldot = 0.0;
  } else if (state_.frozen_contact && -depth_in_frozen > scenario_.soil.frozen_release) {
    state_.frozen_contact = false;
  }
  state_.beta = beta;
  state_.beta_rate = beta_rate;
  state_.cylinder_speed = ldot;
  state_.cylinder_length = LiftLinkage::cylinder_length(beta, lk);
  state_.p_IE_I = edge_point(beta, 0.0);
  const Eigen::Matrix3d R_VE = Eigen::AngleAxisd(-beta, Eigen::Vector3d::UnitY()).toRotationMatrix();
  state_.q_IE = Eigen::Quaterniond(R_IV * R_VE);
}

// Cutting, pile, spill and leak on the nodes along the edge (only those: the per-step cost is
// the blade's width in cells times a few rows).
void Plant::interact_soil() {
  const SoilParams& soil = scenario_.soil;
  const BladeParams& bp = machine_.blade;
  const double h = terrain_.cell_size();
  const double A = terrain_.cell_area();
  const Eigen::Matrix3d R_IE = state_.q_IE.toRotationMatrix();
  Eigen::Vector2d fwd(R_IE(0, 0), R_IE(1, 0));
  if (fwd.norm() < 1e-9) return;
  fwd.normalize();
  const Eigen::Vector2d left(-fwd.y(), fwd.x());
  const Eigen::Vector3d edge_dir = R_IE.col(1);
  const double lat_slope = edge_dir.z() / std::max(1e-9, edge_dir.head<2>().norm());
  const Eigen::Vector2d pe = state_.p_IE_I.head<2>();
  const double ze = state_.p_IE_I.z();
  const double hw = 0.5 * bp.width;
  const double band = 2.0 * h;
  const double ww = soil.windrow_width;
  const double reach = hw + ww;

  // Depth ahead of the edge, from the surface 1.5 cells ahead across the width.
  constexpr int kDepthSamples = 9;
  double depth_sum = 0.0;
  for (int k = 0; k < kDepthSamples; ++k) {
    const double u = (static_cast<double>(k) / (kDepthSamples - 1) - 0.5) * bp.width;
    const Eigen::Vector2d p = pe + u * left + 1.5 * h * fwd;
    const double z_cut = std::max(ze + u * lat_slope, terrain_.frozen_height(p.x(), p.y()));
    depth_sum += std::max(0.0, terrain_.surface_height(p.x(), p.y()) - z_cut);
  }
  state_.cut_depth = depth_sum / kDepthSamples;

  // Bounding box of the strip behind the edge, windrows included.
  const Eigen::Vector2d corners[4] = {pe + reach * left, pe - reach * left,
                                      pe + reach * left - band * fwd, pe - reach * left - band * fwd};
  Eigen::Vector2d lo = corners[0], hi = corners[0];
  for (const auto& cpt : corners) {
    lo = lo.cwiseMin(cpt);
    hi = hi.cwiseMax(cpt);
  }
  const NodeIndex n0 = terrain_.nearest(lo.x() - h, lo.y() - h);
  const NodeIndex n1 = terrain_.nearest(hi.x() + h, hi.y() + h);
  grow_changed(n0, n1);

  double pile = state_.pile_volume;
  double cut_bank = 0.0;
  int windrow_nodes = 0;
  for (int iy = n0.iy; iy <= n1.iy; ++iy) {
    for (int ix = n0.ix; ix <= n1.ix; ++ix) {
      const NodeIndex nd{ix, iy};
      const Eigen::Vector2d d = terrain_.position(nd) - pe;
      const double ell = d.dot(fwd);
      if (ell > 0.0 || ell < -band) continue;
      const double u = d.dot(left);
      if (std::abs(u) > hw) {
        if (std::abs(u) <= reach) ++windrow_nodes;
        continue;
      }
      const double z_edge = ze + u * lat_slope;
      const double zs = terrain_.surface_at(nd);
      if (zs > z_edge) {
        const double bank = terrain_.cut_to(nd, z_edge, soil.swell);
        cut_bank += bank;
        pile += bank * soil.swell;
      } else if (pile > 0.0) {
        // The pile leaks under the raised edge and fills the ground behind it up to the edge.
        const double dh = std::min(z_edge - zs, pile / A);
        terrain_.deposit_loose(nd, dh);
        pile -= dh * A;
        state_.leaked_loose_volume += dh * A;
      }
    }
  }
  // Spill beyond capacity into windrows beside the blade ends.
  if (pile > bp.capacity && windrow_nodes > 0) {
    const double excess = pile - bp.capacity;
    const double dh = excess / (windrow_nodes * A);
    for (int iy = n0.iy; iy <= n1.iy; ++iy) {
      for (int ix = n0.ix; ix <= n1.ix; ++ix) {
        const NodeIndex nd{ix, iy};
        const Eigen::Vector2d d = terrain_.position(nd) - pe;
        const double ell = d.dot(fwd);
        const double au = std::abs(d.dot(left));
        if (ell > 0.0 || ell < -band || au <= hw || au > reach) continue;
        terrain_.deposit_loose(nd, dh);
      }
    }
    pile -= excess;
    state_.spilled_loose_volume += excess;
  }
  state_.pile_volume = std::max(0.0, pile);
  state_.cut_bank_volume += cut_bank;

  // Pile shape: triangular section of area V/w at the angle of repose.
  const double area = state_.pile_volume / bp.width;
  state_.pile_height = std::sqrt(2.0 * area * std::tan(soil.repose_angle));
  state_.pile_length = state_.pile_height / std::tan(soil.repose_angle);

  // Resistances (positive against forward motion).
  const double d = state_.cut_depth;
  const double rho = soil.bank_density;
  // The soil's hardness at the edge scales the specific cutting resistance, not the weight term.
  state_.soil_hardness = soil_hardness_at(scenario_.soil_zones, pe.x());
  const double k_c = soil.cutting_resistance * state_.soil_hardness;
  state_.force_cut = bp.width * (k_c * d + rho * kG * soil.n_gamma * d * d);
  state_.force_pile = soil.pile_friction * (rho / soil.swell) * state_.pile_volume * kG;
  state_.force_frozen = state_.frozen_contact ? soil.frozen_contact * machine_.weight() : 0.0;
}

void Plant::update_hst(double dt) {
  const HstParams& hst = machine_.hst;
  const double a = dt > 0.0 ? 1.0 - std::exp(-dt / hst.pressure_lag) : 1.0;
  double sum_abs = 0.0;
  for (std::size_t k = 0; k < 2; ++k) {
    const double target = std::clamp(
        eq12_pressure(state_.track_force[k], hst, machine_.track.wheel_radius),
        -hst.relief_pressure, hst.relief_pressure);
    state_.hst_pressure[k] += (target - state_.hst_pressure[k]) * a;
    sum_abs += std::abs(state_.hst_pressure[k]);
  }
  state_.hst_pressure_mean = 0.5 * sum_abs;
}

double Plant::total_bank_volume() const {
  return terrain_.soil_bank_volume(scenario_.soil.swell) +
         state_.pile_volume / scenario_.soil.swell + outside_bank_volume();
}

double Plant::soil_moved_bank() const {
  double v = 0.0;
  const double sw = scenario_.soil.swell;
  for (int iy = 0; iy < terrain_.ny(); ++iy) {
    for (int ix = 0; ix < terrain_.nx(); ++ix) {
      const NodeIndex n{ix, iy};
      auto bank = [&](const Terrain& t) {
        return (t.surface_at(n) - t.frozen_at(n) - t.loose_at(n)) + t.loose_at(n) / sw;
      };
      v += std::max(0.0, bank(initial_terrain_) - bank(terrain_));
    }
  }
  return v * terrain_.cell_area() + outside_moved_volume();
}

std::vector<double> Plant::profile_before(double length, double step) const {
  const Eigen::Vector2d a = scenario_.start_I.head<2>();
  const Eigen::Vector2d u(std::cos(scenario_.start_yaw), std::sin(scenario_.start_yaw));
  return initial_terrain_.profile(a, a + length * u, step);
}

std::vector<double> Plant::profile_after(double length, double step) const {
  const Eigen::Vector2d a = scenario_.start_I.head<2>();
  const Eigen::Vector2d u(std::cos(scenario_.start_yaw), std::sin(scenario_.start_yaw));
  return terrain_.profile(a, a + length * u, step);
}

}  // namespace dozer::sim
