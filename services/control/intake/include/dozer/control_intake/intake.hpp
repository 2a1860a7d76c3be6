// dozer::control_intake — the one place where the machine's bytes become the controller's
// inputs (issue 11 item 1): CAN frames of config/can/dozer.dbc and NMEA 0183 sentences in,
// control::ControlInputs out. dozer-control's real-time loop (control_rt::RtLoop) feeds it
// what its transports receive; the in-process closed loop (dozer::closedloop) feeds it the
// frames and sentences the simulator's bus encoder produces. No sockets, threads or clocks.
//
// Rules it applies (docs/protocols.md):
//   - ARI (angular rate) is held and paired with the next ACCS (acceleration) into one IMU
//     sample at the ACCS stamp; at most ControlInputs::kMaxImu per cycle (the rest counted).
//   - TRACK_SPEED [rad/s], HST_PRESSURE (Δp = p_A − p_B per side) [Pa], BLADE_JOINT [rad,
//     rad/s] keep their newest value with its stamp.
//   - OPERATOR_JOYSTICK passes the SafetyRxChecker (rolling counter + CRC, timeout
//     joystick_timeout) before it is decoded; the lever reads 0 when the frame says neutral,
//     and when no fresh frame is there.
//   - GGA: position WGS84 → I through the worksite frame (altitude MSL + geoid separation,
//     the configured one when the sentence leaves it empty); no position or no altitude is a
//     fix of quality kNone (the EKF skips it). GST's σ (east, north, up) goes with the next
//     GGA — the receiver sends GGA, HDT, GST per epoch, so a GGA carries the previous epoch's
//     GST, as on the wire. HDT: true heading → yaw in I; σ 0 = the EKF's configured default.
//   - A frame the DBC codec refuses (J1939 "not available"/error, out of the DBC range, wrong
//     length), an unknown id and a malformed sentence are counted and change nothing.
//
// Sensor integrity (issue 12; docs/protocols.md "Freshness"): every signal the loop uses has
// its own age — the time since its last *accepted* sample — ARI, ACCS, SSI, BLADE_JOINT,
// HST_PRESSURE, TRACK_SPEED, OPERATOR_JOYSTICK (accepted by the safety checker),
// LIFT_VALVE_STATUS, GGA, GST, HDT. end_cycle() sets ControlInputs::sensor_faults from them:
//   ARI, ACCS, GGA, HDT, GST (GST only while the GGA has a position) older than its timeout →
//   FAULT_STALE_LOCALIZATION; SSI, BLADE_JOINT, HST_PRESSURE, TRACK_SPEED → FAULT_STALE_CAN;
//   OPERATOR_JOYSTICK → FAULT_STALE_JOYSTICK; the valve driver (below) → FAULT_VALVE_FEEDBACK.
// Freshness has a lower bound: a sample stamped more than kMaxFutureS after the cycle time is
// refused (counted in `future`), and an age below −kMaxFutureS (time went backwards) is stale.
// A sentence whose UTC time of fix repeats the last accepted one (frozen) or steps back
// (except across midnight) is refused and counted. Refused samples do not refresh an age, so
// a sensor that only sends refused values turns stale within its timeout.
//
// Valve driver (LIFT_VALVE_STATUS, 10 ms): while dozer-control sends LIFT_VALVE_CMD
// (note_valve_command() per frame sent), the status must keep coming (timeout valve_status),
// must not say neutral-timeout, neutral-rejected or fault once the commands have been going
// for that timeout, and its last-accepted counter must be one we sent within
// valve_counter_window — three statuses in a row outside it (the driver stopped taking our
// commands, or its status froze) are a fault.
//
// Time: a cycle's t [s] is the controller's clock (CLOCK_MONOTONIC in the service, plant time
// in the simulator). Frame stamps are int64 ns on the stamp clock (CLOCK_REALTIME / Unix in
// both); begin_cycle() gives the stamp clock's `now_ns` and the offset that maps a stamp onto
// the controller's clock: t_frame = (stamp_ns + stamp_to_t_ns) · 1e-9.
//
// Real-time contract: after construction nothing here allocates, locks, logs or throws. The
// constructor throws std::invalid_argument for an origin outside WGS84 (geometry::WorksiteFrame)
// and for a timeout that is not finite and > 0 (validate()).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

#include "dozer/can/frame.hpp"
#include "dozer/can/safety.hpp"
#include "dozer/control/control_step.hpp"
#include "dozer/geometry/worksite_frame.hpp"
#include "dozer/nmea/nmea.hpp"

namespace dozer::control_intake {

// The signals whose age the intake keeps (index into SignalAges::age).
enum class Signal : std::uint8_t {
  kAri, kAccs, kSsi, kBladeJoint, kHstPressure, kTrackSpeed, kJoystick, kValveStatus, kGga, kGst, kHdt,
  kCount
};
inline constexpr std::size_t kSignalCount = static_cast<std::size_t>(Signal::kCount);
// "ari", "accs", ... as in config (rt.timeouts) and Health (age_<name>_ms).
const char* name(Signal s);

// [s] a signal whose last accepted sample is older than this is stale (a fault). Each must be
// finite and > 0 (validate()). Defaults: a few periods of the sender (docs/control.md).
struct SensorTimeouts {
  double ari = 0.05, accs = 0.05;  // 5 ms frames
  double ssi = 0.08, blade_joint = 0.08, hst_pressure = 0.08, track_speed = 0.08;  // 10 ms
  double valve_status = 0.08;                     // 10 ms
  double gga = 0.25, gst = 0.25, hdt = 0.25;      // 10 Hz epochs
  double valve_counter_window = 0.04;  // [s] the status's counter must be one sent this recently
  // The timeout of a signal (the joystick's is IntakeConfig::joystick_timeout).
  double of(Signal s, double joystick) const;
};

struct IntakeConfig {
  geometry::GeodeticOrigin origin;  // WGS84 origin of I
  double geoid_separation = 18.0;  // [m] used when a GGA leaves it empty
  double joystick_timeout = 0.08;  // [s] SafetyRxChecker timeout of OPERATOR_JOYSTICK (20 ms frames)
  SensorTimeouts timeouts;
  // [m] a GGA position farther than this from the origin of I on any axis (east, north, up) is
  // refused as off the worksite: a receiver or a geodetic origin that is wrong (a typo in the
  // machine file's origin puts every fix kilometres away), not a place the machine can be.
  // dozer-mapping refuses such states too (mapping.pose.max_position).
  double max_fix_distance = 20000.0;
};
// Throws std::invalid_argument naming the key and value of the first timeout that is not
// finite and > 0.
void validate(const IntakeConfig& c);

// [s] samples stamped later than this after the cycle time are refused (clock steps, forgery).
inline constexpr double kMaxFutureS = 0.01;

// Input counters, monotonic since start.
struct IntakeCounters {
  std::uint64_t can_frames = 0, can_unknown = 0, can_decode_rejected = 0;
  std::array<std::uint64_t, 6> can_by_status{};  // indexed by can::DecodeStatus
  std::array<std::uint64_t, kSignalCount> rejected{};  // per signal: refused samples (any reason)
  std::uint64_t future = 0;                      // samples stamped in the future (refused)
  std::uint64_t imu_overflow = 0;                // IMU samples beyond ControlInputs::kMaxImu
  std::uint64_t joy_accepted = 0, joy_corrupt = 0, joy_stale = 0, joy_repeated = 0, joy_skipped = 0,
                joy_wrong = 0;
  std::uint64_t nmea_accepted = 0, nmea_rejected = 0;
  std::uint64_t gga = 0, gst = 0, hdt = 0;
  std::uint64_t nmea_time_repeated = 0, nmea_time_back = 0;  // GGA/GST time of fix frozen / back
  std::uint64_t gga_off_site = 0;  // GGA positions beyond IntakeConfig::max_fix_distance (refused)
  double gga_off_site_last_m = 0.0;  // [m] the last one's largest |east|, |north|, |up| in I
  std::uint64_t valve_status = 0, valve_bad_state = 0, valve_counter_lag = 0;
  std::array<std::uint64_t, kSignalCount> stale{};  // per signal: cycles it was stale (checked)
};

// The ages of the last cycle [s] (kNoSample: none yet, or time went backwards).
struct SignalAges {
  std::array<double, kSignalCount> age{};
  double operator[](Signal s) const { return age[static_cast<std::size_t>(s)]; }
};

class ControlIntake {
 public:
  explicit ControlIntake(const IntakeConfig& config);

  // Starts a cycle at t [s]: clears the per-cycle parts of the inputs (IMU samples, the
  // new-fix flags); the held values stay.
  void begin_cycle(double t, std::int64_t now_ns, std::int64_t stamp_to_t_ns);
  // One received CAN frame (any id; f.stamp_ns on the stamp clock).
  void on_can_frame(const can::Frame& f);
  // Bytes from the GNSS receiver: whole sentences, or any cut of a stream (a sentence cut
  // between calls waits for its CR/LF); `end_of_datagram` also ends a last unterminated line.
  void on_nmea(std::string_view bytes, bool end_of_datagram);
  // One sentence without its line end.
  void on_sentence(std::string_view line);
  // Ends the cycle's intake: ages, ControlInputs::sensor_faults; a joystick without a fresh
  // accepted frame reads neutral.
  void end_cycle();
  // dozer-control sent a LIFT_VALVE_CMD with `counter` at the cycle time (the node calls it).
  void note_valve_command(std::uint8_t counter);

  // The controller's inputs from CAN and NMEA (op, path and loop_overrun are the caller's).
  control::ControlInputs& inputs() { return in_; }
  const control::ControlInputs& inputs() const { return in_; }
  const IntakeCounters& counters() const { return counters_; }
  const SignalAges& ages() const { return ages_; }

 private:
  // t [s] of a frame stamp on the controller's clock; nullopt (counted) when in the future.
  std::optional<double> frame_time(const can::Frame& f, Signal s);
  void reject(Signal s) { ++counters_.rejected[static_cast<std::size_t>(s)]; }
  void accept(Signal s, double t) { last_[static_cast<std::size_t>(s)] = t; }
  // False (counted) when a sentence's time of fix repeats or steps back from `last`.
  bool time_advances(double tod, std::optional<double>& last);
  std::uint32_t valve_faults();

  geometry::WorksiteFrame frame_;
  double geoid_separation_;
  double max_fix_distance_;
  double joystick_timeout_;
  SensorTimeouts timeouts_;
  can::SafetyRxChecker joystick_;
  nmea::LineSplitter splitter_;
  nmea::Parser parser_;
  control::ControlInputs in_;
  Eigen::Vector3d gyro_ = Eigen::Vector3d::Zero();
  bool have_gyro_ = false;
  Eigen::Vector3d gst_sigma_ = Eigen::Vector3d::Zero();
  std::int64_t now_ns_ = 0;
  std::int64_t stamp_to_t_ns_ = 0;
  std::array<double, kSignalCount> last_{};  // [s] newest accepted sample per signal
  SignalAges ages_;
  std::optional<double> gga_tod_, gst_tod_;  // [s] UTC time of the last accepted GGA / GST
  bool gga_position_ = false;                // the last GGA had a position
  // Valve driver feedback.
  std::array<double, 16> sent_at_{};  // [s] when each command counter was last sent
  double sending_since_ = 0.0;        // [s] first command after a pause
  double last_sent_ = 0.0;            // [s] newest command
  bool sending_ = false;
  int status_lag_ = 0;                // consecutive statuses with an old counter
  bool status_bad_ = false;           // the last status said timeout / rejected / fault
  double status_bad_t_ = 0.0;         // [s] its stamp
  IntakeCounters counters_;
};

}  // namespace dozer::control_intake
