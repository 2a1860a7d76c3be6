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
//     and when no fresh frame is there (no joystick node: no override).
//   - GGA: position WGS84 → I through the worksite frame (altitude MSL + geoid separation,
//     the configured one when the sentence leaves it empty); no position or no altitude is a
//     fix of quality kNone (the EKF skips it). GST's σ (east, north, up) goes with the next
//     GGA — the receiver sends GGA, HDT, GST per epoch, so a GGA carries the previous epoch's
//     GST, as on the wire. HDT: true heading → yaw in I; σ 0 = the EKF's configured default.
//   - A frame the DBC codec refuses, an unknown id and a malformed sentence are counted and
//     change nothing.
//
// Time: a cycle's t [s] is the controller's clock (CLOCK_MONOTONIC in the service, plant time
// in the simulator). Frame stamps are int64 ns on the stamp clock (CLOCK_REALTIME / Unix in
// both); begin_cycle() gives the stamp clock's `now_ns` and the offset that maps a stamp onto
// the controller's clock: t_frame = (stamp_ns + stamp_to_t_ns) · 1e-9.
//
// Real-time contract: after construction nothing here allocates, locks, logs or throws. The
// constructor throws std::invalid_argument for an origin outside WGS84 (geometry::WorksiteFrame).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string_view>

#include "dozer/can/frame.hpp"
#include "dozer/can/safety.hpp"
#include "dozer/control/control_step.hpp"
#include "dozer/geometry/worksite_frame.hpp"
#include "dozer/nmea/nmea.hpp"

namespace dozer::control_intake {

struct IntakeConfig {
  geometry::GeodeticOrigin origin;  // WGS84 origin of I
  double geoid_separation = 18.0;  // [m] used when a GGA leaves it empty
  double joystick_timeout = 0.1;   // [s] SafetyRxChecker timeout of OPERATOR_JOYSTICK
};

// Input counters, monotonic since start.
struct IntakeCounters {
  std::uint64_t can_frames = 0, can_unknown = 0, can_decode_rejected = 0;
  std::array<std::uint64_t, 6> can_by_status{};  // indexed by can::DecodeStatus
  std::uint64_t imu_overflow = 0;                // IMU samples beyond ControlInputs::kMaxImu
  std::uint64_t joy_accepted = 0, joy_corrupt = 0, joy_stale = 0, joy_repeated = 0, joy_skipped = 0,
                joy_wrong = 0;
  std::uint64_t nmea_accepted = 0, nmea_rejected = 0;
  std::uint64_t gga = 0, gst = 0, hdt = 0;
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
  // Ends the cycle's intake: a joystick without a fresh accepted frame reads neutral.
  void end_cycle();

  // The controller's inputs from CAN and NMEA (op, path and loop_overrun are the caller's).
  control::ControlInputs& inputs() { return in_; }
  const control::ControlInputs& inputs() const { return in_; }
  const IntakeCounters& counters() const { return counters_; }

 private:
  geometry::WorksiteFrame frame_;
  double geoid_separation_;
  can::SafetyRxChecker joystick_;
  nmea::LineSplitter splitter_;
  nmea::Parser parser_;
  control::ControlInputs in_;
  Eigen::Vector3d gyro_ = Eigen::Vector3d::Zero();
  bool have_gyro_ = false;
  Eigen::Vector3d gst_sigma_ = Eigen::Vector3d::Zero();
  std::int64_t now_ns_ = 0;
  std::int64_t stamp_to_t_ns_ = 0;
  IntakeCounters counters_;
};

}  // namespace dozer::control_intake
