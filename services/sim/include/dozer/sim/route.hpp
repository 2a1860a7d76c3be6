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
    bool reverse = false;                 // this leg is driven backwards
    bool engage = false;                  // AUTO requested (work section of a pass)
    double beta_target = 0.0;             // [rad] where the operator holds the blade when not
                                          // engaged
    // The leg is over and the next one drives the other way: stand still, and once standing
    // (after leaving the pile and lifting the blade where leave_pile says so) call next_leg().
    bool hold = false;
    bool leave_pile = false;              // the held leg is a pass: its pile stays here
    bool done = false;                    // the route's end is reached
  };
  // Operator at the track contact centre p_I [m] with heading yaw [rad], driving at `speed`
  // forwards and `reverse_speed` backwards (both > 0) [m/s] on tracks `gauge` [m] apart.
  // Advances the progress along the current leg (never backwards, searched over the next few
  // metres of that leg only, so a leg driven back over the one before is never mistaken for it).
  Command update(const Eigen::Vector2d& p_I, double yaw, double speed, double reverse_speed,
                 double gauge);
  // After a hold: go on with the next leg (the last one's: the route is done).
  void next_leg();

  double length() const { return s_.back(); }  // [m] along the route
  double progress() const { return s_[index_]; }  // [m] along the route so far
  const std::vector<Eigen::Vector2d>& points() const { return points_; }  // in I [m]
  // Whether AUTO is requested at route distance s [m] (the work sections).
  bool work_at(double s) const;
  // Blade target at route distance s [m] outside the work sections [rad].
  double beta_at(double s) const;
  // Route distance [m] where pass k's work section begins and ends (its stop at the pile).
  double work_begin(int k) const { return work_[static_cast<std::size_t>(k)].begin; }
  double work_end(int k) const { return work_[static_cast<std::size_t>(k)].end; }
  // Legs between changes of direction: a pass (with the turn before it, forwards) and the
  // back-up after it.
  std::size_t legs() const { return legs_.size(); }
  bool leg_reverse(std::size_t i) const { return legs_[i].reverse; }

 private:
  struct Leg {
    std::size_t first = 0, last = 0;  // indices into points_
    bool reverse = false;
    bool pass = false;                // ends at a pass's work end (pile left, blade lifted)
  };
  struct Work {
    double begin = 0.0, end = 0.0;    // [m] route distance
  };
  void add_straight(const Eigen::Vector2d& a, const Eigen::Vector2d& b);
  void add_arc(const Eigen::Vector2d& centre, double radius, double polar0, double turn);
  void push(const Eigen::Vector2d& p);
  void close_leg(bool reverse, bool pass);

  RouteSpec spec_;
  double step_;
  double initial_beta_;
  std::vector<Eigen::Vector2d> points_;
  std::vector<double> s_;            // [m] route distance of each point
  std::vector<Work> work_;           // per pass
  std::vector<Leg> legs_;
  std::size_t leg_ = 0;              // the current leg
  std::size_t index_ = 0;
  bool done_ = false;
};

}  // namespace dozer::sim
