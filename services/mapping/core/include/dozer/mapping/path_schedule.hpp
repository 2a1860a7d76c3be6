// When dozer-mapping fits the next nominal path (docs/mapping.md "Nominal path", "Path latency"
// in docs/performance.md): right after the lidar frame that makes one due, not on a free-running
// timer, so a frame waits for no timer between its integration and the path that holds it.
//
// A fit is due after an integrated frame stamped at least `period` − kStampTolerance after the
// newest frame of the last fit (frame stamps [s], the lidar's clock): at 20 Hz frames, period 0.1
// fits after every second frame, 1.0 after every twentieth. Without frames (lidar silent, or no
// pose to place them) a fit is due `period` + kFallback after the last one on the caller's clock
// `now` [s], so paths keep coming and say why they are invalid. Pure: the caller owns the clocks.
#pragma once

#include <limits>

namespace dozer::mapping {

class PathSchedule {
 public:
  // A lidar stamp may jitter by a few ms against the nominal frame interval; a frame due 1 ms
  // early must not wait a whole frame more.
  static constexpr double kStampTolerance = 0.01;  // [s]
  // Timer fits while no frame comes, `period` + this after the last fit: later than the frame
  // that is due, so they never race it.
  static constexpr double kFallback = 0.25;  // [s]

  explicit PathSchedule(double period) : period_(period) {}

  // After a frame stamped `stamp` [s] was integrated: is a fit due?
  bool due_after_frame(double stamp) const {
    return !(stamp - fitted_stamp_ < period_ - kStampTolerance);
  }
  // At `now` [s, the caller's clock], no fit for period + kFallback: a timer fit is due.
  bool due_on_timer(double now) const { return !(now - fitted_now_ < period_ + kFallback); }
  // A fit ran at `now` [s] holding frames up to `newest_stamp` [s] (−∞: none yet).
  void fitted(double now, double newest_stamp) {
    fitted_now_ = now;
    if (newest_stamp > fitted_stamp_) fitted_stamp_ = newest_stamp;
  }
  // When the next timer fit is due [s, caller's clock].
  double timer_deadline() const { return fitted_now_ + period_ + kFallback; }
  double period() const { return period_; }

 private:
  double period_;                                                  // [s]
  double fitted_now_ = -std::numeric_limits<double>::infinity();   // [s] last fit, caller's clock
  double fitted_stamp_ = -std::numeric_limits<double>::infinity(); // [s] newest frame in it
};

}  // namespace dozer::mapping
