// The simulated operator's route over a worksite (scenario key `route:`, RouteSpec): the route
// as a polyline in I, and an operator who steers along it by pure pursuit and says, from how far
// along the route the machine is, whether AUTO is engaged and where the blade should be.
// Frame I, metres, radians. Pure: no I/O, no clock; allocates only in the constructor.
#pragma once

#include "dozer/sim/scenario.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <vector>

namespace dozer::sim {

class RouteFollower {
 public:
  // The lawnmower of `spec` from start_I along start_yaw (docs/simulator.md §8 "Route"), sampled
  // every `step` [m]. `initial_beta` [rad]: the blade's working height, held before each engage.
  RouteFollower(const RouteSpec& spec,
                const Eigen::Vector2d& start_I,
                double start_yaw,
                double initial_beta,
                double step = 0.25);

  struct Command {
    double track_speed_difference = 0.0;  // v_R − v_L [m/s]
    bool engage = false;                  // AUTO requested (work section of a pass)
    double beta_target = 0.0;             // [rad] where the operator holds the blade when not
                                          // engaged
    bool done = false;                    // the route's end is reached
  };
  // Operator at the track contact centre p_I [m] with heading yaw [rad], driving at `speed`
  // [m/s] on tracks `gauge` [m] apart. Advances the progress (never backwards, searched over the
  // next few metres of the route).
  Command update(const Eigen::Vector2d& p_I, double yaw, double speed, double gauge);

  double length() const { return s_.back(); }  // [m] along the route
  double progress() const { return s_[index_]; }  // [m] along the route so far
  const std::vector<Eigen::Vector2d>& points() const { return points_; }  // in I [m]
  // Whether AUTO is requested at route distance s [m] (the work sections).
  bool work_at(double s) const;
  // Blade target at route distance s [m] outside the work sections [rad].
  double beta_at(double s) const;

 private:
  void add_straight(const Eigen::Vector2d& a, const Eigen::Vector2d& b);
  void add_arc(const Eigen::Vector2d& centre, double radius, double polar0, double turn);
  void push(const Eigen::Vector2d& p);

  RouteSpec spec_;
  double step_;
  double initial_beta_;
  std::vector<Eigen::Vector2d> points_;
  std::vector<double> s_;            // [m] route distance of each point
  std::vector<double> pass_start_;   // [m] route distance where each pass's straight begins
  std::size_t index_ = 0;
};

}  // namespace dozer::sim
