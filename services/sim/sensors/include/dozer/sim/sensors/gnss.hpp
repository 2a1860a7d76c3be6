// Simulated dual-antenna RTK-GNSS receiver at 10 Hz: what a receiver puts into GGA (position of
// the main antenna a, fix quality), HDT (true heading) and GST (reported standard deviations).
//
// Position: p_IA_I = p_IV_I + R_IV p_VA_V (p_VA_V: the machine description's mounts.gnss),
// plus an error e_I (east, north, up) that depends on the fix quality, converted to WGS84
// latitude/longitude/ellipsoidal height by dozer::geometry::WorksiteFrame around the machine
// description's origin (I is the ENU tangent plane there, DESIGN §4). Heading: the true heading
// of R_IV · baseline_V (mounts.gnss.baseline_V).
//   fixed (4): e = white noise, sigma_fixed_h / sigma_fixed_v (≈ 1–2 cm);
//   float (5): e = Gauss-Markov wander (sigma_float_*, tau_float) + fixed-level white noise;
//              the wander starts from zero when float begins, so the solution drifts away;
//   lost  (0): no position, no heading.
// Fix quality follows scripted episodes or a Markov chain (mean dwell time per state, next
// state drawn with the given probabilities). GST sigmas are the standard deviations the model
// actually uses, so a consumer weighting by them is consistent. Each epoch is delivered
// `latency` seconds after its measurement time.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

#include <Eigen/Geometry>

#include "dozer/geometry/worksite_frame.hpp"
#include "dozer/sim/machine.hpp"
#include "dozer/sim/sensors/noise.hpp"

namespace dozer::sim::sensors {

// GGA fix quality indicator values the simulator produces.
enum class FixQuality : std::uint8_t { kLost = 0, kFixed = 4, kFloat = 5 };

// From t_begin [s] on the receiver reports `quality` (until the next episode).
struct FixEpisode {
  double t_begin = 0.0;
  FixQuality quality = FixQuality::kFixed;
};

struct FixMarkovParams {
  double mean_fixed = 120.0;  // [s] mean dwell time in fixed
  double mean_float = 15.0;   // [s] mean dwell time in float
  double mean_lost = 3.0;     // [s] mean dwell time in lost
  double p_fixed_to_lost = 0.2;  // when leaving fixed: probability of lost (else float)
  double p_float_to_lost = 0.1;  // when leaving float: probability of lost (else fixed)
  double p_lost_to_fixed = 0.0;  // when leaving lost: probability of fixed (else float)
};

struct GnssParams {
  double rate_hz = 10.0;
  double latency = 0.05;                                 // [s] measurement → delivery
  // Fix quality: scripted when `episodes` is non-empty, else Markov from `initial`.
  std::vector<FixEpisode> episodes;
  bool markov = false;  // with no episodes: Markov chain (true) or always `initial` (false)
  FixQuality initial = FixQuality::kFixed;
  FixMarkovParams markov_params;
  double sigma_fixed_h = 0.015;  // [m] per-axis horizontal white noise in fixed
  double sigma_fixed_v = 0.025;  // [m] vertical white noise in fixed
  double sigma_float_h = 0.30;   // [m] stationary std of the horizontal float wander
  double sigma_float_v = 0.45;   // [m] stationary std of the vertical float wander
  double tau_float = 30.0;       // [s] correlation time of the float wander
  double sigma_heading_fixed = 0.0017;  // [rad] dual-antenna heading noise in fixed (0.1°)
  double sigma_heading_float = 0.0087;  // [rad] in float (0.5°)
  std::vector<Outage> outages;   // no output at all (receiver or link down)
};

struct GnssSample {
  double t = 0.0;            // [s] measurement time (GGA UTC time)
  double t_delivered = 0.0;  // [s] when the receiver outputs it (t + latency)
  FixQuality quality = FixQuality::kLost;
  bool has_position = false;
  double lat_deg = 0.0;      // [deg] WGS84 latitude of antenna a
  double lon_deg = 0.0;      // [deg]
  double h = 0.0;            // [m] ellipsoidal height (GGA altitude + geoid separation)
  Eigen::Vector3d p_IA_I = Eigen::Vector3d::Zero();  // [m] reported position in I (same fix)
  bool has_heading = false;
  double heading = 0.0;      // [rad] true heading of x_V, clockwise from north, in [0, 2π)
  double sigma_east = 0.0;   // [m] GST: std of the east error
  double sigma_north = 0.0;  // [m]
  double sigma_up = 0.0;     // [m]
  double sigma_heading = 0.0;  // [rad]
  int satellites = 0;        // satellites in use (for GGA)
  double hdop = 0.0;         // horizontal dilution of precision (for GGA)
  double age_of_corrections = 0.0;  // [s] (for GGA)
};

class Gnss {
 public:
  // The antenna mount and the origin of I are the machine's (machine.mounts.gnss, machine.origin).
  Gnss(const GnssParams& params, const MachineParams& machine, Rng rng);
  ~Gnss();
  Gnss(Gnss&&) noexcept;
  Gnss& operator=(Gnss&&) noexcept;

  // Call every simulation step with the true pose X_IV at time t [s]; takes the 10 Hz
  // measurements that fell due. Then collect delivered epochs with pop_delivered().
  void step(double t, const Eigen::Isometry3d& X_IV);
  // The oldest epoch whose delivery time is <= t, if any.
  std::optional<GnssSample> pop_delivered(double t);

  // Fix quality the model is in at its last measurement.
  FixQuality quality() const { return quality_; }
  // The quality scripted for time t (episodes only; the initial quality before the first).
  static FixQuality scripted_quality(const std::vector<FixEpisode>& episodes, FixQuality initial, double t);

  // WGS84 ↔ I at the machine's origin.
  const geometry::WorksiteFrame& frame() const { return frame_; }

 private:
  void advance_quality(double t);
  GnssSample measure(double t, const Eigen::Isometry3d& X_IV);

  GnssParams params_;
  machine::GnssMount mount_;
  Rng rng_;
  RateClock clock_;
  geometry::WorksiteFrame frame_;
  FixQuality quality_;
  double quality_until_ = 0.0;  // [s] Markov: end of the current dwell
  bool started_ = false;
  double last_t_ = 0.0;
  GaussMarkov wander_e_, wander_n_, wander_u_;
  std::deque<GnssSample> pending_;
};

}  // namespace dozer::sim::sensors
