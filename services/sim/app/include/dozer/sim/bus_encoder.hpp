// dozer::sim bus encoder — what the machine's CAN nodes and GNSS receiver put on the wire for
// one step's sensor samples: J1939 frames of config/can/dozer.dbc (Frame::stamp_ns = the
// sample's time on the epoch clock) and NMEA 0183 sentences (GGA, HDT and, with a position,
// GST per epoch; each ends in CR LF). dozer-sim sends them over the CAN tunnel and the NMEA
// port; an in-process loop hands them to the controller's intake. Signals, scalings and the
// meaning of each field: docs/protocols.md.
//
//   BusEncoder bus({.epoch_ns = runner.options().epoch_ns});
//   BusTraffic traffic;
//   traffic.clear();
//   bus.encode(samples, traffic);   // samples: one step's sensors::SensorOutputs
//   for (const can::Frame& f : traffic.frames) ...;
//   for (const NmeaSentence& s : traffic.sentences) ... s.view() ...;
//
// Real-time: encode() does not allocate once the traffic's vectors have grown to a step's worth.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "dozer/can/frame.hpp"
#include "dozer/can/safety.hpp"
#include "dozer/nmea/nmea.hpp"
#include "dozer/sim/sensors/suite.hpp"

namespace dozer::sim {

// Interface stamp of plant time t [s]: epoch_ns + t·1e9 rounded [ns since the Unix epoch].
std::int64_t stamp_ns(std::int64_t epoch_ns, double t);

struct BusEncoderOptions {
  std::int64_t epoch_ns = 0;           // [ns] Unix time of plant t = 0
  double hst_charge_pressure = 2.5e6;  // [Pa] low-side (charge) pressure of the HST loops
  double geoid_separation = 18.0;      // [m] GGA geoid separation (altitude = h − separation)
};

// One NMEA sentence with its CR LF, in a fixed buffer (no allocation per sentence).
struct NmeaSentence {
  std::array<char, nmea::kMaxSentenceLength + 8> text{};
  std::size_t size = 0;
  std::string_view view() const { return {text.data(), size}; }
};

// Wire traffic in the order the machine sends it: all CAN frames (per sample kind in the order
// IMU ARI + ACCS, lift joint, track speed, HST pressure, operator joystick, SSI (the IMU's
// tilt, every other IMU sample: 10 ms); samples oldest first), then the NMEA sentences of the
// GNSS epochs.
struct BusTraffic {
  std::vector<can::Frame> frames;
  std::vector<NmeaSentence> sentences;
  void clear() {
    frames.clear();
    sentences.clear();
  }
};

// What the lift valve driver reports (LIFT_VALVE_STATUS) at one instant.
struct ValveDriverReport {
  double t = 0.0;                         // [s] plant time
  double spool = 0.0;                     // [-1, 1] spool position, > 0 raises
  bool timed_out = false;                 // neutral: no command for the plant's command_timeout
  bool rejecting = false;                 // neutral: the last command frame was rejected
  std::uint8_t last_command_counter = 0;  // rolling counter of the last accepted command
  can::SafetyRxCounters checker;          // the driver's SafetyRxChecker verdicts so far
};

class BusEncoder {
 public:
  explicit BusEncoder(const BusEncoderOptions& options) : options_(options) {}

  // Appends the frames and sentences of one step's samples to `traffic` (which it does not
  // clear). The joystick's rolling counter advances with each OPERATOR_JOYSTICK frame.
  void encode(const sensors::SensorOutputs& samples, BusTraffic& traffic);

  // The LIFT_VALVE_STATUS frame of the valve driver's report, stamped at r.t. Solenoid
  // currents are an estimate: 0.2 A threshold + 0.6 A at full stroke (24 V proportional coils),
  // A the raise coil.
  can::Frame valve_status(const ValveDriverReport& r) const;

  const BusEncoderOptions& options() const { return options_; }

 private:
  void encode_can(const sensors::SensorOutputs& samples, std::vector<can::Frame>& frames);
  void encode_nmea(const std::vector<sensors::GnssSample>& epochs,
                   std::vector<NmeaSentence>& sentences) const;

  BusEncoderOptions options_;
  std::uint8_t joystick_counter_ = 0;  // 4-bit rolling counter of OPERATOR_JOYSTICK
  static constexpr double kSsiPeriod = 0.01;  // [s] SSI every other 5 ms IMU sample
  double next_ssi_t_ = -1e300;                // [s] plant time of the next SSI frame
};

}  // namespace dozer::sim
