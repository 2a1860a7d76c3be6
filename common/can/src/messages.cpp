#include "dozer/can/messages.hpp"

#include <cmath>

#include "dozer/can/safety.hpp"

namespace dozer::can {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kRpmToRadPerS = 2.0 * std::numbers::pi / 60.0;
constexpr double kBarToPa = 1e5;
constexpr double kMaToA = 1e-3;
constexpr double kMsToS = 1e-3;

constexpr std::size_t kMaxSignals = 8;

/// Physical values of one message in DBC units, in the spec's signal order.
struct Values {
  std::array<double, kMaxSignals> v{};
  std::array<RawStatus, kMaxSignals> status{};
  std::array<uint64_t, kMaxSignals> raw{};
};

void pack(const MessageSpec& m, const std::array<double, kMaxSignals>& physical, Frame& f) {
  f.id = m.id;
  f.extended = true;
  f.rtr = false;
  f.dlc = m.dlc;
  f.data.fill(0xFF);
  for (std::size_t i = 0; i < m.signals.size(); ++i) {
    const SignalSpec& s = m.signals[i];
    put_bits(f.data, s.start_bit, s.length, to_raw(s, physical[i]));
  }
}

bool matches(const MessageSpec& m, const Frame& f) {
  return f.extended && pgn_of(f.id) == pgn_of(m.id) &&
         source_address_of(f.id) == source_address_of(m.id);
}

/// Unpacks and judges every signal; returns the first reason to reject the frame.
DecodeStatus unpack(const MessageSpec& m, const Frame& f, Values& out) {
  if (!matches(m, f)) return DecodeStatus::kWrongId;
  if (f.rtr || f.dlc != m.dlc) return DecodeStatus::kWrongLength;
  DecodeStatus result = DecodeStatus::kOk;
  for (std::size_t i = 0; i < m.signals.size(); ++i) {
    const SignalSpec& s = m.signals[i];
    const uint64_t raw = get_bits(f.data, s.start_bit, s.length);
    out.raw[i] = raw;
    out.status[i] = classify_raw(s, raw);
    out.v[i] = to_physical(s, raw);
    if (s.optional || result != DecodeStatus::kOk) continue;
    if (out.status[i] == RawStatus::kNotAvailable) {
      result = DecodeStatus::kNotAvailable;
    } else if (out.status[i] == RawStatus::kError) {
      result = DecodeStatus::kErrorIndicator;
    } else if (out.v[i] < s.min - 1e-9 || out.v[i] > s.max + 1e-9) {
      result = DecodeStatus::kOutOfRange;
    }
  }
  return result;
}

double optional_or_nan(const std::optional<double>& x, double scale) {
  return x ? *x / scale : std::nan("");
}

std::optional<double> optional_latency(const Values& v, std::size_t i) {
  if (v.status[i] != RawStatus::kValid) return std::nullopt;
  return v.v[i] * kMsToS;
}

FigureOfMerit fom(uint64_t raw) {
  return static_cast<FigureOfMerit>(raw & 0x3u);
}
uint8_t fom_raw(FigureOfMerit f) {
  return static_cast<uint8_t>(f);
}

/// Three-axis IMU frames share a layout: 3 × 16 bit, 3 × 2 bit FOM, 8 bit latency.
template <class T>
DecodeStatus decode_triple(const MessageSpec& m,
                           const Frame& f,
                           double scale,
                           T& out,
                           double T::*a0,
                           double T::*a1,
                           double T::*a2,
                           FigureOfMerit T::*f0,
                           FigureOfMerit T::*f1,
                           FigureOfMerit T::*f2) {
  Values v;
  const DecodeStatus st = unpack(m, f, v);
  if (st != DecodeStatus::kOk) return st;
  for (std::size_t i = 3; i < 6; ++i) {
    if (fom(v.raw[i]) == FigureOfMerit::kError) return DecodeStatus::kErrorIndicator;
  }
  out.*a0 = v.v[0] * scale;
  out.*a1 = v.v[1] * scale;
  out.*a2 = v.v[2] * scale;
  out.*f0 = fom(v.raw[3]);
  out.*f1 = fom(v.raw[4]);
  out.*f2 = fom(v.raw[5]);
  out.latency_s = optional_latency(v, 6);
  return DecodeStatus::kOk;
}

}  // namespace

const char* to_string(DecodeStatus s) {
  switch (s) {
    case DecodeStatus::kOk:
      return "ok";
    case DecodeStatus::kWrongId:
      return "wrong id";
    case DecodeStatus::kWrongLength:
      return "wrong length";
    case DecodeStatus::kNotAvailable:
      return "not available";
    case DecodeStatus::kErrorIndicator:
      return "error indicator";
    case DecodeStatus::kOutOfRange:
      return "out of range";
  }
  return "?";
}

const MessageSpec* find_message(const Frame& frame) {
  for (const MessageSpec* m : spec::kAll) {
    if (matches(*m, frame)) return m;
  }
  return nullptr;
}

// ARI: signal order pitch, roll, yaw (J1939 byte order) ↔ struct w_y, w_x, w_z.
void encode(const AngularRate& m, Frame& f) {
  pack(spec::kAngularRate,
       {m.w_y / kDegToRad, m.w_x / kDegToRad, m.w_z / kDegToRad, double(fom_raw(m.fom_y)),
        double(fom_raw(m.fom_x)), double(fom_raw(m.fom_z)), optional_or_nan(m.latency_s, kMsToS)},
       f);
}
DecodeStatus decode(const Frame& f, AngularRate& m) {
  return decode_triple(spec::kAngularRate, f, kDegToRad, m, &AngularRate::w_y, &AngularRate::w_x,
                       &AngularRate::w_z, &AngularRate::fom_y, &AngularRate::fom_x,
                       &AngularRate::fom_z);
}

// ACCS: lateral, longitudinal, vertical ↔ f_y, f_x, f_z.
void encode(const Acceleration& m, Frame& f) {
  pack(spec::kAcceleration,
       {m.f_y, m.f_x, m.f_z, double(fom_raw(m.fom_y)), double(fom_raw(m.fom_x)),
        double(fom_raw(m.fom_z)), optional_or_nan(m.latency_s, kMsToS)},
       f);
}
DecodeStatus decode(const Frame& f, Acceleration& m) {
  return decode_triple(spec::kAcceleration, f, 1.0, m, &Acceleration::f_y, &Acceleration::f_x,
                       &Acceleration::f_z, &Acceleration::fom_y, &Acceleration::fom_x,
                       &Acceleration::fom_z);
}

// SSI: pitch angle, roll angle, pitch rate.
void encode(const SlopeSensor& m, Frame& f) {
  pack(spec::kSlopeSensor,
       {m.pitch / kDegToRad, m.roll / kDegToRad, m.pitch_rate / kDegToRad,
        double(fom_raw(m.fom_pitch)), double(fom_raw(m.fom_roll)),
        double(fom_raw(m.fom_pitch_rate)), optional_or_nan(m.latency_s, kMsToS)},
       f);
}
DecodeStatus decode(const Frame& f, SlopeSensor& m) {
  return decode_triple(spec::kSlopeSensor, f, kDegToRad, m, &SlopeSensor::pitch, &SlopeSensor::roll,
                       &SlopeSensor::pitch_rate, &SlopeSensor::fom_pitch, &SlopeSensor::fom_roll,
                       &SlopeSensor::fom_pitch_rate);
}

void encode(const TrackSpeed& m, Frame& f) {
  pack(spec::kTrackSpeed, {m.w_left / kRpmToRadPerS, m.w_right / kRpmToRadPerS}, f);
}
DecodeStatus decode(const Frame& f, TrackSpeed& m) {
  Values v;
  const DecodeStatus st = unpack(spec::kTrackSpeed, f, v);
  if (st != DecodeStatus::kOk) return st;
  m.w_left = v.v[0] * kRpmToRadPerS;
  m.w_right = v.v[1] * kRpmToRadPerS;
  return st;
}

void encode(const HstPressure& m, Frame& f) {
  pack(spec::kHstPressure,
       {m.p_left_a / kBarToPa, m.p_left_b / kBarToPa, m.p_right_a / kBarToPa,
        m.p_right_b / kBarToPa},
       f);
}
DecodeStatus decode(const Frame& f, HstPressure& m) {
  Values v;
  const DecodeStatus st = unpack(spec::kHstPressure, f, v);
  if (st != DecodeStatus::kOk) return st;
  m.p_left_a = v.v[0] * kBarToPa;
  m.p_left_b = v.v[1] * kBarToPa;
  m.p_right_a = v.v[2] * kBarToPa;
  m.p_right_b = v.v[3] * kBarToPa;
  return st;
}

void encode(const BladeJoint& m, Frame& f) {
  pack(spec::kBladeJoint, {m.q_lift, m.qd_lift}, f);
}
DecodeStatus decode(const Frame& f, BladeJoint& m) {
  Values v;
  const DecodeStatus st = unpack(spec::kBladeJoint, f, v);
  if (st != DecodeStatus::kOk) return st;
  m.q_lift = v.v[0];
  m.qd_lift = v.v[1];
  return st;
}

void encode(const OperatorJoystick& m, Frame& f) {
  pack(spec::kOperatorJoystick,
       {m.blade_lever, m.auto_engage ? 1.0 : 0.0, m.lever_neutral ? 1.0 : 0.0,
        double(m.counter & 0x0Fu), 0.0},
       f);
  seal_safety_frame(f, m.counter);
}
DecodeStatus decode(const Frame& f, OperatorJoystick& m) {
  Values v;
  const DecodeStatus st = unpack(spec::kOperatorJoystick, f, v);
  if (st != DecodeStatus::kOk) return st;
  m.blade_lever = v.v[0];
  m.auto_engage = v.raw[1] == 1;
  m.lever_neutral = v.raw[2] == 1;
  m.counter = static_cast<uint8_t>(v.raw[3]);
  return st;
}

void encode(const LiftValveCommand& m, Frame& f) {
  pack(spec::kLiftValveCommand,
       {m.spool, m.enable ? 1.0 : 0.0, double(static_cast<uint8_t>(m.mode)),
        double(m.counter & 0x0Fu), 0.0},
       f);
  seal_safety_frame(f, m.counter);
}
DecodeStatus decode(const Frame& f, LiftValveCommand& m) {
  Values v;
  const DecodeStatus st = unpack(spec::kLiftValveCommand, f, v);
  if (st != DecodeStatus::kOk) return st;
  m.spool = v.v[0];
  m.enable = v.raw[1] == 1;
  m.mode = static_cast<ControlMode>(v.raw[2]);
  m.counter = static_cast<uint8_t>(v.raw[3]);
  return st;
}

void encode(const LiftValveStatus& m, Frame& f) {
  pack(spec::kLiftValveStatus,
       {m.spool_position, m.current_a / kMaToA, m.current_b / kMaToA,
        double(static_cast<uint8_t>(m.state)), double(m.last_command_counter & 0x0Fu),
        double(m.rejected_commands)},
       f);
}
DecodeStatus decode(const Frame& f, LiftValveStatus& m) {
  Values v;
  const DecodeStatus st = unpack(spec::kLiftValveStatus, f, v);
  if (st != DecodeStatus::kOk) return st;
  m.spool_position = v.v[0];
  m.current_a = v.v[1] * kMaToA;
  m.current_b = v.v[2] * kMaToA;
  m.state = static_cast<ValveDriverState>(v.raw[3]);
  m.last_command_counter = static_cast<uint8_t>(v.raw[4]);
  m.rejected_commands = static_cast<uint8_t>(v.raw[5]);
  return st;
}

}  // namespace dozer::can
