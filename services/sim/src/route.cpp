// The operator's lawnmower route and its pure-pursuit steering (docs/simulator.md §8 "Route").
#include "dozer/sim/route.hpp"

#include <algorithm>
#include <cmath>

namespace dozer::sim {
namespace {
constexpr double kPi = 3.141592653589793;
double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }
}  // namespace

RouteFollower::RouteFollower(const RouteSpec& spec,
                             const Eigen::Vector2d& start_I,
                             double start_yaw,
                             double initial_beta,
                             double step)
    : spec_(spec), step_(step), initial_beta_(initial_beta) {
  const Eigen::Vector2d u(std::cos(start_yaw), std::sin(start_yaw));
  const Eigen::Vector2d n(-u.y(), u.x());  // left of the first pass
  const double r = spec.turn_radius;
  push(start_I);
  Eigen::Vector2d a = start_I;  // where the pass's straight begins
  for (int k = 0; k < spec.passes; ++k) {
    const bool forward = k % 2 == 0;
    const Eigen::Vector2d d = forward ? u : Eigen::Vector2d(-u);
    // The pass line's far end; the machine stops work_end short of it and leaves its pile there.
    const Eigen::Vector2d far =
        start_I + k * spec.spacing * n + (forward ? Eigen::Vector2d(spec.length * u) : Eigen::Vector2d::Zero());
    const Eigen::Vector2d stop = far - spec.work_end * d;
    const double straight_s = s_.back();
    add_straight(a, stop);
    work_.push_back({straight_s + spec.work_start, s_.back()});
    close_leg(false, true);
    if (k + 1 == spec.passes) break;
    // Back up from the pile, then to the next pass line, `spacing` along n: a quarter turn
    // towards n, a straight, a quarter turn onto the reversed heading. Turning left when d = u,
    // right when d = −u. Backed up by at least the turn's radius, neither the blade nor the
    // tracks reach the pile in the turn (Route.TheTurnKeepsClearOfThePileItLeft).
    const Eigen::Vector2d back = stop - spec.back_up * d;
    add_straight(stop, back);
    close_leg(true, false);
    const double heading = std::atan2(d.y(), d.x());
    const double side = forward ? 1.0 : -1.0;  // +1 left turn
    const Eigen::Vector2d c1 = back + r * n;
    add_arc(c1, r, heading - side * 0.5 * kPi, side * 0.5 * kPi);
    const Eigen::Vector2d q1 = back + r * d + r * n;
    const Eigen::Vector2d q2 = q1 + (spec.spacing - 2.0 * r) * n;
    add_straight(q1, q2);
    const Eigen::Vector2d c2 = q2 - r * d;
    add_arc(c2, r, heading, side * 0.5 * kPi);
    a = back + spec.spacing * n;
  }
}

void RouteFollower::close_leg(bool reverse, bool pass) {
  Leg leg;
  leg.first = legs_.empty() ? 0 : legs_.back().last;
  leg.last = points_.size() - 1;
  leg.reverse = reverse;
  leg.pass = pass;
  legs_.push_back(leg);
}

void RouteFollower::push(const Eigen::Vector2d& p) {
  if (points_.empty()) {
    points_.push_back(p);
    s_.push_back(0.0);
    return;
  }
  const double ds = (p - points_.back()).norm();
  if (ds < 1e-9) return;
  points_.push_back(p);
  s_.push_back(s_.back() + ds);
}

void RouteFollower::add_straight(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const double len = (b - a).norm();
  const int n = std::max(1, static_cast<int>(std::ceil(len / step_)));
  for (int i = 0; i <= n; ++i) push(a + (b - a) * (static_cast<double>(i) / n));
}

// Arc about `centre` from polar angle polar0 through `turn` [rad] (> 0 counter-clockwise: a
// left turn).
void RouteFollower::add_arc(const Eigen::Vector2d& centre, double radius, double polar0, double turn) {
  const int n = std::max(2, static_cast<int>(std::ceil(std::abs(turn) * radius / step_)));
  for (int i = 0; i <= n; ++i) {
    const double a = polar0 + turn * (static_cast<double>(i) / n);
    push(centre + radius * Eigen::Vector2d(std::cos(a), std::sin(a)));
  }
}

bool RouteFollower::work_at(double s) const {
  for (const Work& w : work_) {
    if (s >= w.begin && s < w.end) return true;
  }
  return false;
}

double RouteFollower::beta_at(double s) const {
  // Before the first engage and over lower_distance before each engage: the working height.
  if (s < work_.front().begin) return initial_beta_;
  for (const Work& w : work_) {
    if (s >= w.begin - spec_.lower_distance && s < w.begin) return initial_beta_;
  }
  return spec_.raise_beta;
}

void RouteFollower::next_leg() {
  if (done_) return;
  if (leg_ + 1 < legs_.size()) {
    ++leg_;
    index_ = legs_[leg_].first;
  } else {
    done_ = true;
  }
}

RouteFollower::Command RouteFollower::update(const Eigen::Vector2d& p_I,
                                             double yaw,
                                             double speed,
                                             double reverse_speed,
                                             double gauge) {
  Command c;
  c.beta_target = spec_.raise_beta;
  if (done_) {
    c.done = true;
    return c;
  }
  const Leg& leg = legs_[leg_];
  // Progress: the nearest point of this leg over the next few metres (never backwards).
  const std::size_t window = static_cast<std::size_t>(std::ceil(4.0 / step_)) + 1;
  std::size_t best = index_;
  double best_d = (points_[index_] - p_I).squaredNorm();
  for (std::size_t i = index_ + 1; i <= std::min(leg.last, index_ + window); ++i) {
    const double d = (points_[i] - p_I).squaredNorm();
    if (d < best_d) {
      best_d = d;
      best = i;
    }
  }
  index_ = best;
  const double s = s_[index_];
  c.reverse = leg.reverse;
  c.engage = work_at(s);
  c.beta_target = beta_at(s);
  if (index_ == leg.last) {  // the leg is over: the next one drives the other way
    c.hold = true;
    c.leave_pile = leg.pass;
    c.engage = false;
    return c;
  }
  // Pure pursuit: the point lookahead ahead on the leg; curvature κ = 2 sin α / L about the
  // direction of travel (the heading, or its reverse when backing up), yaw rate v·κ = (v_R − v_L)/B.
  std::size_t j = index_;
  while (j < leg.last && s_[j] - s < spec_.lookahead) ++j;
  const Eigen::Vector2d to = points_[j] - p_I;
  const double L = std::max(to.norm(), 1e-3);
  const double travel = leg.reverse ? yaw + kPi : yaw;
  const double alpha = wrap(std::atan2(to.y(), to.x()) - travel);
  const double kappa = 2.0 * std::sin(alpha) / L;
  const double v = leg.reverse ? reverse_speed : speed;
  c.track_speed_difference = std::clamp(v * kappa * gauge, -spec_.max_track_difference,
                                        spec_.max_track_difference);
  return c;
}

}  // namespace dozer::sim
