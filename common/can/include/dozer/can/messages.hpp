// Typed codecs for every frame in config/can/dozer.dbc (the DBC is the reference; a unit test
// parses it and proves these tables and codecs agree with it signal by signal).
//
// Structs carry SI values (rad, rad/s, m/s², Pa, A, s); the wire carries the DBC's units
// (deg/s, m/s2, deg, rpm, bar, mA, ms). All vectors are expressed in frame V (vehicle body at the
// IMU: x forward, y left, z up, DESIGN §4); the IMU is mounted, or configured, so that its axes
// are V's. Rotations are right-handed about V's axes: positive roll (about +x) raises the left
// side, positive pitch (about +y, left) lowers the nose, positive yaw (about +z) turns left.
// Whether SAE J1939-71 defines the same signs for ARI/ACCS/SSI is not verified here; a real
// sensor is configured (or its frames remapped) to this convention. See docs/protocols.md.
//
// encode(msg, frame): sets id, extended, dlc and data (unused bits 1, as J1939 requires); values
// are clamped to the DBC range, NaN encodes as "not available". It leaves frame.stamp_ns alone.
// decode(frame, msg): checks PGN + source address (priority is ignored, as J1939 receivers do)
// and DLC, rejects "not available"/error raw values and values outside the DBC range; `msg` is
// written only on kOk. Safety frames (OperatorJoystick, LiftValveCommand) must pass a
// SafetyRxChecker (safety.hpp) before they are decoded.
//
// Real-time contract: encode and decode never allocate, lock, throw or format.
#pragma once

#include <array>
#include <cstdint>
#include <numbers>
#include <optional>

#include "dozer/can/frame.hpp"
#include "dozer/can/signal.hpp"

namespace dozer::can {

// --- node source addresses (project assignments, see docs/protocols.md) -------------------
namespace address {
inline constexpr uint8_t kDozerControl = 0x27;
inline constexpr uint8_t kImu = 0x80;
inline constexpr uint8_t kBladeSensor = 0x81;
inline constexpr uint8_t kTrackSensors = 0x82;
inline constexpr uint8_t kHstSensor = 0x83;
inline constexpr uint8_t kJoystick = 0x84;
inline constexpr uint8_t kValveDriver = 0x85;
}  // namespace address

namespace pgn {
inline constexpr uint32_t kAngularRate = 0xF02A;   // ARI, SAE J1939-71, PGN 61482
inline constexpr uint32_t kAcceleration = 0xF02D;  // ACCS, SAE J1939-71, PGN 61485
inline constexpr uint32_t kSlopeSensor = 0xF013;   // SSI, SAE J1939-71, PGN 61459
inline constexpr uint32_t kTrackSpeed = 0xFF10;    // proprietary B
inline constexpr uint32_t kHstPressure = 0xFF11;
inline constexpr uint32_t kBladeJoint = 0xFF12;
inline constexpr uint32_t kOperatorJoystick = 0xFF20;
inline constexpr uint32_t kLiftValveCommand = 0xFF30;
inline constexpr uint32_t kLiftValveStatus = 0xFF31;
}  // namespace pgn

enum class DecodeStatus : uint8_t {
  kOk,
  kWrongId,         ///< PGN or source address is not this message's
  kWrongLength,     ///< not an extended data frame of the DBC's DLC
  kNotAvailable,    ///< a required signal is "not available" (0xFF.., J1939)
  kErrorIndicator,  ///< a required signal is an error indicator/reserved raw value, or FOM=error
  kOutOfRange,      ///< a valid raw value whose physical value lies outside the DBC [min|max]
};
const char* to_string(DecodeStatus s);

/// J1939 figure of merit carried by ARI/ACCS/SSI (2 bits). kError rejects the frame.
enum class FigureOfMerit : uint8_t {
  kFullyFunctional = 0,
  kDegraded = 1,
  kError = 2,
  kNotAvailable = 3
};

// --- typed messages --------------------------------------------------------------------------

/// ARI: body angular velocity w_IV_V measured by the gyros [rad/s].
struct AngularRate {
  double w_x = 0.0;  ///< roll rate about x_V [rad/s]
  double w_y = 0.0;  ///< pitch rate about y_V (left) [rad/s]
  double w_z = 0.0;  ///< yaw rate about z_V (up) [rad/s]
  FigureOfMerit fom_x = FigureOfMerit::kFullyFunctional;
  FigureOfMerit fom_y = FigureOfMerit::kFullyFunctional;
  FigureOfMerit fom_z = FigureOfMerit::kFullyFunctional;
  std::optional<double> latency_s;  ///< sample-to-transmit latency [s], empty when not sent
};

/// ACCS: specific force f_V measured by the accelerometers [m/s²] (at rest and level, f_z ≈ +g).
struct Acceleration {
  double f_x = 0.0;  ///< longitudinal [m/s²]
  double f_y = 0.0;  ///< lateral [m/s²]
  double f_z = 0.0;  ///< vertical [m/s²]
  FigureOfMerit fom_x = FigureOfMerit::kFullyFunctional;
  FigureOfMerit fom_y = FigureOfMerit::kFullyFunctional;
  FigureOfMerit fom_z = FigureOfMerit::kFullyFunctional;
  std::optional<double> latency_s;  ///< [s]
};

/// SSI: the sensor's own tilt estimate of V against the local level (ZYX Euler roll, pitch).
struct SlopeSensor {
  double roll = 0.0;        ///< about x_V [rad]
  double pitch = 0.0;       ///< about y_V [rad]; positive = nose down (right-handed about y left)
  double pitch_rate = 0.0;  ///< [rad/s]
  FigureOfMerit fom_pitch = FigureOfMerit::kFullyFunctional;
  FigureOfMerit fom_roll = FigureOfMerit::kFullyFunctional;
  FigureOfMerit fom_pitch_rate = FigureOfMerit::kFullyFunctional;
  std::optional<double> latency_s;  ///< [s]
};

/// Track drive-sprocket (track wheel) angular velocities, positive = driving forward [rad/s].
struct TrackSpeed {
  double w_left = 0.0;   ///< [rad/s]
  double w_right = 0.0;  ///< [rad/s]
};

/// HST drive-circuit pressures [Pa]. Port A is the high-pressure side when driving forward,
/// so the pressure across a travel motor (eq. 12's Δp_m) is p_a − p_b.
struct HstPressure {
  double p_left_a = 0.0;   ///< [Pa]
  double p_left_b = 0.0;   ///< [Pa]
  double p_right_a = 0.0;  ///< [Pa]
  double p_right_b = 0.0;  ///< [Pa]
};

/// Lift-arm joint of the blade linkage: angle and rate as defined by the lift-linkage model in
/// config/machine/ (positive raises the blade).
struct BladeJoint {
  double q_lift = 0.0;   ///< [rad]
  double qd_lift = 0.0;  ///< [rad/s]
};

/// Operator joystick (safety frame: rolling counter + CRC).
struct OperatorJoystick {
  double blade_lever = 0.0;   ///< −1 (full lower) .. 1 (full raise), 0 in detent [1]
  bool auto_engage = false;   ///< auto-blade engage button pressed
  bool lever_neutral = true;  ///< the lever's neutral (detent) switch is closed
  uint8_t counter = 0;        ///< rolling counter 0..15, incremented by the sender per frame
};

/// Operating mode dozer-control reports with each valve command (DESIGN §7).
enum class ControlMode : uint8_t {
  kOff = 0,
  kStandby = 1,
  kAutoLoading = 2,
  kAutoCarrying = 3,
  kFault = 4
};

/// Lift valve command from dozer-control (safety frame). The driver holds neutral unless
/// enable is set, and falls to neutral when commands stop or fail the checker.
struct LiftValveCommand {
  double spool = 0.0;  ///< −1 (full lower) .. 1 (full raise), normalized spool command [1]
  bool enable = false;
  ControlMode mode = ControlMode::kOff;
  uint8_t counter = 0;  ///< rolling counter 0..15
};

enum class ValveDriverState : uint8_t {
  kNeutralDisabled = 0,  ///< commands received, enable not set
  kActive = 1,           ///< following commands
  kNeutralTimeout = 2,   ///< no valid command within the timeout
  kNeutralRejected = 3,  ///< recent commands failed counter/CRC checks
  kFault = 4,            ///< driver fault (coil open/short)
};

/// Lift valve driver feedback.
struct LiftValveStatus {
  double spool_position = 0.0;  ///< measured spool position −1..1 [1]
  double current_a = 0.0;       ///< raise-solenoid current [A]
  double current_b = 0.0;       ///< lower-solenoid current [A]
  ValveDriverState state = ValveDriverState::kNeutralDisabled;
  uint8_t last_command_counter = 0;  ///< counter of the last accepted command 0..15
  uint8_t rejected_commands = 0;     ///< count of rejected command frames, wraps at 256
};

// --- message specs, mirrored by config/can/dozer.dbc ----------------------------------------
namespace spec {
using K = SignalKind;
inline constexpr std::array<SignalSpec, 7> kAngularRateSignals{{
    {"ARI_PitchRate", 0, 16, 1.0 / 128.0, -250.0, -250.0, 251.9921875, K::kMeasured, "deg/s",
     false},
    {"ARI_RollRate", 16, 16, 1.0 / 128.0, -250.0, -250.0, 251.9921875, K::kMeasured, "deg/s",
     false},
    {"ARI_YawRate", 32, 16, 1.0 / 128.0, -250.0, -250.0, 251.9921875, K::kMeasured, "deg/s", false},
    {"ARI_PitchRateFOM", 48, 2, 1.0, 0.0, 0.0, 3.0, K::kRaw, "", true},
    {"ARI_RollRateFOM", 50, 2, 1.0, 0.0, 0.0, 3.0, K::kRaw, "", true},
    {"ARI_YawRateFOM", 52, 2, 1.0, 0.0, 0.0, 3.0, K::kRaw, "", true},
    {"ARI_Latency", 56, 8, 0.5, 0.0, 0.0, 125.0, K::kMeasured, "ms", true},
}};
inline constexpr std::array<SignalSpec, 7> kAccelerationSignals{{
    {"ACCS_LateralAcc", 0, 16, 0.01, -320.0, -320.0, 322.55, K::kMeasured, "m/s2", false},
    {"ACCS_LongitudinalAcc", 16, 16, 0.01, -320.0, -320.0, 322.55, K::kMeasured, "m/s2", false},
    {"ACCS_VerticalAcc", 32, 16, 0.01, -320.0, -320.0, 322.55, K::kMeasured, "m/s2", false},
    {"ACCS_LateralFOM", 48, 2, 1.0, 0.0, 0.0, 3.0, K::kRaw, "", true},
    {"ACCS_LongitudinalFOM", 50, 2, 1.0, 0.0, 0.0, 3.0, K::kRaw, "", true},
    {"ACCS_VerticalFOM", 52, 2, 1.0, 0.0, 0.0, 3.0, K::kRaw, "", true},
    {"ACCS_Latency", 56, 8, 0.5, 0.0, 0.0, 125.0, K::kMeasured, "ms", true},
}};
inline constexpr std::array<SignalSpec, 7> kSlopeSensorSignals{{
    {"SSI_PitchAngle", 0, 16, 0.002, -64.0, -64.0, 64.51, K::kMeasured, "deg", false},
    {"SSI_RollAngle", 16, 16, 0.002, -64.0, -64.0, 64.51, K::kMeasured, "deg", false},
    {"SSI_PitchRate", 32, 16, 0.002, -64.0, -64.0, 64.51, K::kMeasured, "deg/s", false},
    {"SSI_PitchAngleFOM", 48, 2, 1.0, 0.0, 0.0, 3.0, K::kRaw, "", true},
    {"SSI_RollAngleFOM", 50, 2, 1.0, 0.0, 0.0, 3.0, K::kRaw, "", true},
    {"SSI_PitchRateFOM", 52, 2, 1.0, 0.0, 0.0, 3.0, K::kRaw, "", true},
    {"SSI_Latency", 56, 8, 0.5, 0.0, 0.0, 125.0, K::kMeasured, "ms", true},
}};
inline constexpr std::array<SignalSpec, 2> kTrackSpeedSignals{{
    {"TRK_LeftSprocketSpeed", 0, 16, 0.01, -320.0, -320.0, 322.55, K::kMeasured, "rpm", false},
    {"TRK_RightSprocketSpeed", 16, 16, 0.01, -320.0, -320.0, 322.55, K::kMeasured, "rpm", false},
}};
inline constexpr std::array<SignalSpec, 4> kHstPressureSignals{{
    {"HST_LeftPressureA", 0, 16, 0.01, 0.0, 0.0, 642.55, K::kMeasured, "bar", false},
    {"HST_LeftPressureB", 16, 16, 0.01, 0.0, 0.0, 642.55, K::kMeasured, "bar", false},
    {"HST_RightPressureA", 32, 16, 0.01, 0.0, 0.0, 642.55, K::kMeasured, "bar", false},
    {"HST_RightPressureB", 48, 16, 0.01, 0.0, 0.0, 642.55, K::kMeasured, "bar", false},
}};
inline constexpr std::array<SignalSpec, 2> kBladeJointSignals{{
    {"BLD_LiftArmAngle", 0, 16, 0.0001, -3.2, -3.2, 3.2255, K::kMeasured, "rad", false},
    {"BLD_LiftArmRate", 16, 16, 0.0001, -3.2, -3.2, 3.2255, K::kMeasured, "rad/s", false},
}};
inline constexpr std::array<SignalSpec, 5> kOperatorJoystickSignals{{
    {"JOY_BladeLever", 0, 16, 0.0001, -1.0, -1.0, 1.0, K::kMeasured, "", false},
    {"JOY_AutoEngage", 16, 2, 1.0, 0.0, 0.0, 1.0, K::kDiscrete, "", false},
    {"JOY_LeverNeutral", 18, 2, 1.0, 0.0, 0.0, 1.0, K::kDiscrete, "", false},
    {"JOY_Counter", 48, 4, 1.0, 0.0, 0.0, 15.0, K::kRaw, "", false},
    {"JOY_Checksum", 56, 8, 1.0, 0.0, 0.0, 255.0, K::kRaw, "", false},
}};
inline constexpr std::array<SignalSpec, 5> kLiftValveCommandSignals{{
    {"VLV_SpoolCmd", 0, 16, 0.0001, -1.0, -1.0, 1.0, K::kMeasured, "", false},
    {"VLV_Enable", 16, 2, 1.0, 0.0, 0.0, 1.0, K::kDiscrete, "", false},
    {"VLV_Mode", 20, 4, 1.0, 0.0, 0.0, 4.0, K::kEnum, "", false},
    {"VLV_Counter", 48, 4, 1.0, 0.0, 0.0, 15.0, K::kRaw, "", false},
    {"VLV_Checksum", 56, 8, 1.0, 0.0, 0.0, 255.0, K::kRaw, "", false},
}};
inline constexpr std::array<SignalSpec, 6> kLiftValveStatusSignals{{
    {"VST_SpoolPosition", 0, 16, 0.0001, -1.0, -1.0, 1.0, K::kMeasured, "", false},
    {"VST_CurrentA", 16, 16, 0.1, 0.0, 0.0, 6425.5, K::kMeasured, "mA", false},
    {"VST_CurrentB", 32, 16, 0.1, 0.0, 0.0, 6425.5, K::kMeasured, "mA", false},
    {"VST_State", 48, 4, 1.0, 0.0, 0.0, 4.0, K::kEnum, "", false},
    {"VST_LastCmdCounter", 52, 4, 1.0, 0.0, 0.0, 15.0, K::kRaw, "", false},
    {"VST_RejectedCount", 56, 8, 1.0, 0.0, 0.0, 255.0, K::kRaw, "", false},
}};

inline constexpr MessageSpec kAngularRate{
    "ARI", j1939_id(3, pgn::kAngularRate, address::kImu), 8, 5, "IMU", kAngularRateSignals};
inline constexpr MessageSpec kAcceleration{
    "ACCS", j1939_id(3, pgn::kAcceleration, address::kImu), 8, 5, "IMU", kAccelerationSignals};
inline constexpr MessageSpec kSlopeSensor{
    "SSI", j1939_id(3, pgn::kSlopeSensor, address::kImu), 8, 10, "IMU", kSlopeSensorSignals};
inline constexpr MessageSpec kTrackSpeed{"TRACK_SPEED",
                                         j1939_id(3, pgn::kTrackSpeed, address::kTrackSensors),
                                         8,
                                         10,
                                         "TRACK_SENSORS",
                                         kTrackSpeedSignals};
inline constexpr MessageSpec kHstPressure{
    "HST_PRESSURE",     j1939_id(3, pgn::kHstPressure, address::kHstSensor), 8, 10, "HST_SENSOR",
    kHstPressureSignals};
inline constexpr MessageSpec kBladeJoint{
    "BLADE_JOINT",     j1939_id(3, pgn::kBladeJoint, address::kBladeSensor), 8, 10, "BLADE_SENSOR",
    kBladeJointSignals};
inline constexpr MessageSpec kOperatorJoystick{
    "OPERATOR_JOYSTICK",
    j1939_id(2, pgn::kOperatorJoystick, address::kJoystick),
    8,
    20,
    "JOYSTICK",
    kOperatorJoystickSignals};
inline constexpr MessageSpec kLiftValveCommand{
    "LIFT_VALVE_CMD",
    j1939_id(2, pgn::kLiftValveCommand, address::kDozerControl),
    8,
    5,
    "DOZER_CONTROL",
    kLiftValveCommandSignals};
inline constexpr MessageSpec kLiftValveStatus{
    "LIFT_VALVE_STATUS",
    j1939_id(4, pgn::kLiftValveStatus, address::kValveDriver),
    8,
    10,
    "VALVE_DRIVER",
    kLiftValveStatusSignals};

inline constexpr std::array<const MessageSpec*, 9> kAll{
    &kAngularRate, &kAcceleration,     &kSlopeSensor,      &kTrackSpeed,     &kHstPressure,
    &kBladeJoint,  &kOperatorJoystick, &kLiftValveCommand, &kLiftValveStatus};
}  // namespace spec

/// The spec of the message a received frame carries (by PGN + source address), or nullptr.
const MessageSpec* find_message(const Frame& frame);

void encode(const AngularRate& m, Frame& f);
void encode(const Acceleration& m, Frame& f);
void encode(const SlopeSensor& m, Frame& f);
void encode(const TrackSpeed& m, Frame& f);
void encode(const HstPressure& m, Frame& f);
void encode(const BladeJoint& m, Frame& f);
void encode(const OperatorJoystick& m, Frame& f);  ///< also writes the checksum
void encode(const LiftValveCommand& m, Frame& f);  ///< also writes the checksum
void encode(const LiftValveStatus& m, Frame& f);

DecodeStatus decode(const Frame& f, AngularRate& m);
DecodeStatus decode(const Frame& f, Acceleration& m);
DecodeStatus decode(const Frame& f, SlopeSensor& m);
DecodeStatus decode(const Frame& f, TrackSpeed& m);
DecodeStatus decode(const Frame& f, HstPressure& m);
DecodeStatus decode(const Frame& f, BladeJoint& m);
DecodeStatus decode(const Frame& f, OperatorJoystick& m);  ///< does not verify counter/CRC
DecodeStatus decode(const Frame& f, LiftValveCommand& m);  ///< does not verify counter/CRC
DecodeStatus decode(const Frame& f, LiftValveStatus& m);

/// Convenience: decode into a fresh value, empty unless kOk.
template <class T>
std::optional<T> decode_as(const Frame& f) {
  T m{};
  if (decode(f, m) != DecodeStatus::kOk) return std::nullopt;
  return m;
}

}  // namespace dozer::can
