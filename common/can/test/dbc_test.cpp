// Proves that the typed codecs in messages.hpp agree with config/can/dozer.dbc: for every
// message its id, DLC, sender and cycle time; for every signal its start bit, length, byte order,
// signedness, factor, offset, range and unit; and, behaviourally, that a value encoded by the
// codec reads back through the DBC's own description of the bits (and the other way round),
// including clamping at the DBC's [min|max]. The bit arithmetic below is written from the DBC
// definition independently of signal.hpp.
#include "dozer/can/dbc.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <optional>
#include <set>

#include "dozer/can/messages.hpp"
#include "dozer/can/safety.hpp"

namespace dozer::can {
namespace {

const dbc::Database& database() {
  static const dbc::Database db = dbc::parse_file(DOZER_SOURCE_DIR "/config/can/dozer.dbc");
  return db;
}

// --- raw access per the DBC definition (Intel only; the test fails on anything else) --------
uint64_t dbc_get_raw(const dbc::Signal& s, const std::array<uint8_t, 8>& d) {
  uint64_t raw = 0;
  for (int i = 0; i < s.length; ++i) {
    const int bit = s.start_bit + i;
    raw |= static_cast<uint64_t>((d[bit / 8] >> (bit % 8)) & 1) << i;
  }
  return raw;
}
void dbc_set_raw(const dbc::Signal& s, std::array<uint8_t, 8>& d, uint64_t raw) {
  for (int i = 0; i < s.length; ++i) {
    const int bit = s.start_bit + i;
    const auto m = static_cast<uint8_t>(1 << (bit % 8));
    d[bit / 8] = ((raw >> i) & 1) ? static_cast<uint8_t>(d[bit / 8] | m)
                                  : static_cast<uint8_t>(d[bit / 8] & ~m);
  }
}
double dbc_physical(const dbc::Signal& s, uint64_t raw) {
  double r = static_cast<double>(raw);
  if (s.is_signed && (raw >> (s.length - 1)) & 1) r -= std::ldexp(1.0, s.length);
  return r * s.factor + s.offset;
}
uint64_t dbc_raw_for(const dbc::Signal& s, double physical) {
  return static_cast<uint64_t>(std::llround((physical - s.offset) / s.factor));
}

// --- per-signal probes: how to put a value (in DBC units) into the typed struct and back ----
struct Probe {
  std::string signal;
  std::function<void(double, Frame&)> encode_value;                 // DBC units in
  std::function<std::optional<double>(const Frame&)> decode_value;  // DBC units out
  std::vector<double> values;
  bool clamps = true;  // encode clamps values outside [min|max]
};

template <class T, class Set, class Get>
Probe probe(std::string signal, Set set, Get get, std::vector<double> values, bool clamps = true) {
  return Probe{std::move(signal),
               [set](double v, Frame& f) {
                 T m{};
                 set(m, v);
                 encode(m, f);
               },
               [get](const Frame& f) -> std::optional<double> {
                 T m{};
                 if (decode(f, m) != DecodeStatus::kOk) return std::nullopt;
                 return get(m);
               },
               std::move(values), clamps};
}

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kRpm = 2.0 * std::numbers::pi / 60.0;

double fom_value(FigureOfMerit f) {
  return static_cast<double>(static_cast<uint8_t>(f));
}
FigureOfMerit fom_of(double v) {
  return static_cast<FigureOfMerit>(static_cast<uint8_t>(v));
}

std::vector<Probe> all_probes() {
  const std::vector<double> rate{0.0, 12.5, -100.25, 251.9921875, -250.0};
  const std::vector<double> acc{0.0, 9.81, -3.07, 322.55, -320.0};
  const std::vector<double> angle{0.0, 5.5, -12.346, 64.51, -64.0};
  const std::vector<double> fom{0.0, 1.0, 3.0};
  const std::vector<double> latency{0.0, 2.5, 125.0};
  const std::vector<double> unit{0.0, 0.25, -0.7311, 1.0, -1.0};
  std::vector<Probe> p;
  using AR = AngularRate;
  p.push_back(probe<AR>(
      "ARI_PitchRate", [](AR& m, double v) { m.w_y = v * kDeg; },
      [](const AR& m) { return m.w_y / kDeg; }, rate));
  p.push_back(probe<AR>(
      "ARI_RollRate", [](AR& m, double v) { m.w_x = v * kDeg; },
      [](const AR& m) { return m.w_x / kDeg; }, rate));
  p.push_back(probe<AR>(
      "ARI_YawRate", [](AR& m, double v) { m.w_z = v * kDeg; },
      [](const AR& m) { return m.w_z / kDeg; }, rate));
  p.push_back(probe<AR>(
      "ARI_PitchRateFOM", [](AR& m, double v) { m.fom_y = fom_of(v); },
      [](const AR& m) { return fom_value(m.fom_y); }, fom, false));
  p.push_back(probe<AR>(
      "ARI_RollRateFOM", [](AR& m, double v) { m.fom_x = fom_of(v); },
      [](const AR& m) { return fom_value(m.fom_x); }, fom, false));
  p.push_back(probe<AR>(
      "ARI_YawRateFOM", [](AR& m, double v) { m.fom_z = fom_of(v); },
      [](const AR& m) { return fom_value(m.fom_z); }, fom, false));
  p.push_back(probe<AR>(
      "ARI_Latency", [](AR& m, double v) { m.latency_s = v * 1e-3; },
      [](const AR& m) { return m.latency_s.value_or(-1.0) * 1e3; }, latency));
  using AC = Acceleration;
  p.push_back(probe<AC>(
      "ACCS_LateralAcc", [](AC& m, double v) { m.f_y = v; }, [](const AC& m) { return m.f_y; },
      acc));
  p.push_back(probe<AC>(
      "ACCS_LongitudinalAcc", [](AC& m, double v) { m.f_x = v; }, [](const AC& m) { return m.f_x; },
      acc));
  p.push_back(probe<AC>(
      "ACCS_VerticalAcc", [](AC& m, double v) { m.f_z = v; }, [](const AC& m) { return m.f_z; },
      acc));
  p.push_back(probe<AC>(
      "ACCS_LateralFOM", [](AC& m, double v) { m.fom_y = fom_of(v); },
      [](const AC& m) { return fom_value(m.fom_y); }, fom, false));
  p.push_back(probe<AC>(
      "ACCS_LongitudinalFOM", [](AC& m, double v) { m.fom_x = fom_of(v); },
      [](const AC& m) { return fom_value(m.fom_x); }, fom, false));
  p.push_back(probe<AC>(
      "ACCS_VerticalFOM", [](AC& m, double v) { m.fom_z = fom_of(v); },
      [](const AC& m) { return fom_value(m.fom_z); }, fom, false));
  p.push_back(probe<AC>(
      "ACCS_Latency", [](AC& m, double v) { m.latency_s = v * 1e-3; },
      [](const AC& m) { return m.latency_s.value_or(-1.0) * 1e3; }, latency));
  using SS = SlopeSensor;
  p.push_back(probe<SS>(
      "SSI_PitchAngle", [](SS& m, double v) { m.pitch = v * kDeg; },
      [](const SS& m) { return m.pitch / kDeg; }, angle));
  p.push_back(probe<SS>(
      "SSI_RollAngle", [](SS& m, double v) { m.roll = v * kDeg; },
      [](const SS& m) { return m.roll / kDeg; }, angle));
  p.push_back(probe<SS>(
      "SSI_PitchRate", [](SS& m, double v) { m.pitch_rate = v * kDeg; },
      [](const SS& m) { return m.pitch_rate / kDeg; }, angle));
  p.push_back(probe<SS>(
      "SSI_PitchAngleFOM", [](SS& m, double v) { m.fom_pitch = fom_of(v); },
      [](const SS& m) { return fom_value(m.fom_pitch); }, fom, false));
  p.push_back(probe<SS>(
      "SSI_RollAngleFOM", [](SS& m, double v) { m.fom_roll = fom_of(v); },
      [](const SS& m) { return fom_value(m.fom_roll); }, fom, false));
  p.push_back(probe<SS>(
      "SSI_PitchRateFOM", [](SS& m, double v) { m.fom_pitch_rate = fom_of(v); },
      [](const SS& m) { return fom_value(m.fom_pitch_rate); }, fom, false));
  p.push_back(probe<SS>(
      "SSI_Latency", [](SS& m, double v) { m.latency_s = v * 1e-3; },
      [](const SS& m) { return m.latency_s.value_or(-1.0) * 1e3; }, latency));
  using TS = TrackSpeed;
  p.push_back(probe<TS>(
      "TRK_LeftSprocketSpeed", [](TS& m, double v) { m.w_left = v * kRpm; },
      [](const TS& m) { return m.w_left / kRpm; }, acc));
  p.push_back(probe<TS>(
      "TRK_RightSprocketSpeed", [](TS& m, double v) { m.w_right = v * kRpm; },
      [](const TS& m) { return m.w_right / kRpm; }, acc));
  using HP = HstPressure;
  const std::vector<double> bar{0.0, 17.25, 350.0, 642.55};
  p.push_back(probe<HP>(
      "HST_LeftPressureA", [](HP& m, double v) { m.p_left_a = v * 1e5; },
      [](const HP& m) { return m.p_left_a / 1e5; }, bar));
  p.push_back(probe<HP>(
      "HST_LeftPressureB", [](HP& m, double v) { m.p_left_b = v * 1e5; },
      [](const HP& m) { return m.p_left_b / 1e5; }, bar));
  p.push_back(probe<HP>(
      "HST_RightPressureA", [](HP& m, double v) { m.p_right_a = v * 1e5; },
      [](const HP& m) { return m.p_right_a / 1e5; }, bar));
  p.push_back(probe<HP>(
      "HST_RightPressureB", [](HP& m, double v) { m.p_right_b = v * 1e5; },
      [](const HP& m) { return m.p_right_b / 1e5; }, bar));
  using BJ = BladeJoint;
  const std::vector<double> rad{0.0, 0.5, -1.2345, 3.2255, -3.2};
  p.push_back(probe<BJ>(
      "BLD_LiftArmAngle", [](BJ& m, double v) { m.q_lift = v; },
      [](const BJ& m) { return m.q_lift; }, rad));
  p.push_back(probe<BJ>(
      "BLD_LiftArmRate", [](BJ& m, double v) { m.qd_lift = v; },
      [](const BJ& m) { return m.qd_lift; }, rad));
  using OJ = OperatorJoystick;
  const std::vector<double> flag{0.0, 1.0};
  const std::vector<double> counter{0.0, 7.0, 15.0};
  p.push_back(probe<OJ>(
      "JOY_BladeLever", [](OJ& m, double v) { m.blade_lever = v; },
      [](const OJ& m) { return m.blade_lever; }, unit));
  p.push_back(probe<OJ>(
      "JOY_AutoEngage", [](OJ& m, double v) { m.auto_engage = v != 0.0; },
      [](const OJ& m) { return m.auto_engage ? 1.0 : 0.0; }, flag, false));
  p.push_back(probe<OJ>(
      "JOY_LeverNeutral", [](OJ& m, double v) { m.lever_neutral = v != 0.0; },
      [](const OJ& m) { return m.lever_neutral ? 1.0 : 0.0; }, flag, false));
  p.push_back(probe<OJ>(
      "JOY_Counter", [](OJ& m, double v) { m.counter = static_cast<uint8_t>(v); },
      [](const OJ& m) { return double(m.counter); }, counter, false));
  using VC = LiftValveCommand;
  p.push_back(probe<VC>(
      "VLV_SpoolCmd", [](VC& m, double v) { m.spool = v; }, [](const VC& m) { return m.spool; },
      unit));
  p.push_back(probe<VC>(
      "VLV_Enable", [](VC& m, double v) { m.enable = v != 0.0; },
      [](const VC& m) { return m.enable ? 1.0 : 0.0; }, flag, false));
  p.push_back(probe<VC>(
      "VLV_Mode", [](VC& m, double v) { m.mode = static_cast<ControlMode>(v); },
      [](const VC& m) { return double(static_cast<uint8_t>(m.mode)); }, {0, 1, 2, 3, 4}, false));
  p.push_back(probe<VC>(
      "VLV_Counter", [](VC& m, double v) { m.counter = static_cast<uint8_t>(v); },
      [](const VC& m) { return double(m.counter); }, counter, false));
  using VS = LiftValveStatus;
  const std::vector<double> ma{0.0, 812.3, 6425.5};
  p.push_back(probe<VS>(
      "VST_SpoolPosition", [](VS& m, double v) { m.spool_position = v; },
      [](const VS& m) { return m.spool_position; }, unit));
  p.push_back(probe<VS>(
      "VST_CurrentA", [](VS& m, double v) { m.current_a = v * 1e-3; },
      [](const VS& m) { return m.current_a * 1e3; }, ma));
  p.push_back(probe<VS>(
      "VST_CurrentB", [](VS& m, double v) { m.current_b = v * 1e-3; },
      [](const VS& m) { return m.current_b * 1e3; }, ma));
  p.push_back(probe<VS>(
      "VST_State", [](VS& m, double v) { m.state = static_cast<ValveDriverState>(v); },
      [](const VS& m) { return double(static_cast<uint8_t>(m.state)); }, {0, 1, 2, 3, 4}, false));
  p.push_back(probe<VS>(
      "VST_LastCmdCounter",
      [](VS& m, double v) { m.last_command_counter = static_cast<uint8_t>(v); },
      [](const VS& m) { return double(m.last_command_counter); }, counter, false));
  p.push_back(probe<VS>(
      "VST_RejectedCount", [](VS& m, double v) { m.rejected_commands = static_cast<uint8_t>(v); },
      [](const VS& m) { return double(m.rejected_commands); }, {0.0, 1.0, 255.0}, false));
  return p;
}

const dbc::Signal* find_signal(const std::string& name, const dbc::Message** owner) {
  for (const dbc::Message& m : database().messages) {
    if (const dbc::Signal* s = m.signal(name)) {
      *owner = &m;
      return s;
    }
  }
  return nullptr;
}

TEST(Dbc, ParsesNodesAndAddresses) {
  const dbc::Database& db = database();
  EXPECT_EQ(db.version, "dozer 1.0");
  const std::vector<std::string> nodes{"DOZER_CONTROL", "IMU",      "BLADE_SENSOR", "TRACK_SENSORS",
                                       "HST_SENSOR",    "JOYSTICK", "VALVE_DRIVER"};
  EXPECT_EQ(db.nodes, nodes);
  // Every message's source address is its sender's NmStationAddress.
  for (const dbc::Message& m : db.messages) {
    const std::string sa = db.node_attributes.at(m.sender).at("NmStationAddress");
    EXPECT_EQ(std::stoi(sa), source_address_of(m.can_id())) << m.name;
  }
}

TEST(Dbc, EveryMessageMatchesTheCodecSpec) {
  const dbc::Database& db = database();
  ASSERT_EQ(db.messages.size(), spec::kAll.size());
  for (const MessageSpec* ms : spec::kAll) {
    SCOPED_TRACE(std::string(ms->name));
    const dbc::Message* m = db.message(ms->name);
    ASSERT_NE(m, nullptr);
    EXPECT_TRUE(m->extended());
    EXPECT_EQ(m->can_id(), ms->id);
    EXPECT_EQ(m->dlc, ms->dlc);
    EXPECT_EQ(m->sender, ms->sender);
    EXPECT_EQ(std::stoi(m->attributes.at("GenMsgCycleTime")), ms->period_ms);
    EXPECT_EQ(m->attributes.at("VFrameFormat"), "3");  // J1939PG
    ASSERT_EQ(m->signals.size(), ms->signals.size());
    for (std::size_t i = 0; i < ms->signals.size(); ++i) {
      const SignalSpec& cs = ms->signals[i];
      const dbc::Signal& ds = m->signals[i];
      SCOPED_TRACE(ds.name);
      EXPECT_EQ(ds.name, cs.name);
      EXPECT_EQ(ds.start_bit, cs.start_bit);
      EXPECT_EQ(ds.length, cs.length);
      EXPECT_TRUE(ds.little_endian);
      EXPECT_FALSE(ds.is_signed);
      EXPECT_DOUBLE_EQ(ds.factor, cs.factor);
      EXPECT_DOUBLE_EQ(ds.offset, cs.offset);
      EXPECT_DOUBLE_EQ(ds.min, cs.min);
      EXPECT_DOUBLE_EQ(ds.max, cs.max);
      EXPECT_EQ(ds.unit, cs.unit);
      EXPECT_LE(ds.start_bit + ds.length, 8 * m->dlc);
      if (cs.kind == SignalKind::kMeasured) {
        // The DBC max is the top of the J1939 valid raw range (or tighter).
        const double top =
            (static_cast<double>(max_valid_raw(cs.kind, cs.length))) * ds.factor + ds.offset;
        EXPECT_LE(ds.max, top + 1e-9);
      }
    }
  }
}

TEST(Dbc, SignalsDoNotOverlap) {
  for (const dbc::Message& m : database().messages) {
    uint64_t used = 0;
    for (const dbc::Signal& s : m.signals) {
      for (int b = s.start_bit; b < s.start_bit + s.length; ++b) {
        EXPECT_FALSE((used >> b) & 1u) << m.name << "." << s.name << " bit " << b;
        used |= uint64_t{1} << b;
      }
    }
  }
}

TEST(Dbc, EverySignalHasAProbe) {
  std::set<std::string> probed;
  for (const Probe& p : all_probes()) probed.insert(p.signal);
  for (const dbc::Message& m : database().messages) {
    for (const dbc::Signal& s : m.signals) {
      if (s.name.ends_with("_Checksum")) continue;  // checked in ChecksumSignalsCarryTheCrc
      EXPECT_TRUE(probed.count(s.name)) << s.name;
    }
  }
}

TEST(Dbc, CodecEncodeReadsBackThroughTheDbc) {
  for (const Probe& p : all_probes()) {
    SCOPED_TRACE(p.signal);
    const dbc::Message* m = nullptr;
    const dbc::Signal* s = find_signal(p.signal, &m);
    ASSERT_NE(s, nullptr);
    const double tol = s->factor / 2.0 + 1e-9;
    for (const double v : p.values) {
      Frame f;
      p.encode_value(v, f);
      EXPECT_EQ(f.id, m->can_id());
      EXPECT_EQ(f.dlc, m->dlc);
      EXPECT_NEAR(dbc_physical(*s, dbc_get_raw(*s, f.data)), v, tol) << "value " << v;
    }
    if (p.clamps) {
      Frame f;
      p.encode_value(s->max + 1000.0 * s->factor, f);
      EXPECT_NEAR(dbc_physical(*s, dbc_get_raw(*s, f.data)), s->max, tol);
      p.encode_value(s->min - 1000.0 * s->factor, f);
      EXPECT_NEAR(dbc_physical(*s, dbc_get_raw(*s, f.data)), s->min, tol);
    }
  }
}

TEST(Dbc, DbcBuiltFramesDecodeThroughTheCodec) {
  for (const Probe& p : all_probes()) {
    SCOPED_TRACE(p.signal);
    const dbc::Message* m = nullptr;
    const dbc::Signal* s = find_signal(p.signal, &m);
    ASSERT_NE(s, nullptr);
    for (const double v : p.values) {
      Frame f;
      p.encode_value(0.0, f);  // a valid frame of this message; then overwrite one signal
      dbc_set_raw(*s, f.data, dbc_raw_for(*s, v));
      const std::optional<double> back = p.decode_value(f);
      ASSERT_TRUE(back.has_value()) << "value " << v;
      EXPECT_NEAR(*back, v, s->factor / 2.0 + 1e-9) << "value " << v;
    }
  }
}

TEST(Dbc, ChecksumSignalsCarryTheCrc) {
  for (const char* name : {"JOY_Checksum", "VLV_Checksum"}) {
    const dbc::Message* m = nullptr;
    const dbc::Signal* s = find_signal(name, &m);
    ASSERT_NE(s, nullptr);
    const dbc::Signal* c = m->signal(std::string(name).replace(4, 8, "Counter"));
    ASSERT_NE(c, nullptr) << name;
    Frame f;
    if (m->name == "OPERATOR_JOYSTICK") {
      encode(OperatorJoystick{0.5, true, false, 11}, f);
    } else {
      encode(LiftValveCommand{-0.5, true, ControlMode::kAutoCarrying, 11}, f);
    }
    EXPECT_EQ(dbc_get_raw(*c, f.data), 11u);
    EXPECT_EQ(c->start_bit, 8 * kCounterByte);
    EXPECT_EQ(s->start_bit, 8 * kChecksumByte);
    EXPECT_EQ(dbc_get_raw(*s, f.data), safety_checksum(f));
  }
}

TEST(Dbc, ParserRejectsMalformedInput) {
  EXPECT_THROW(dbc::parse("BO_ 12 X: 8 N\n SG_ A : 0|16@2+ (1,0) [0|1] \"\" N\n"),
               std::runtime_error);
  EXPECT_THROW(dbc::parse("BO_ 12 X: 8 N\n SG_ A : 0|16@1+ (1,zero) [0|1] \"\" N\n"),
               std::runtime_error);
  EXPECT_THROW(dbc::parse("FOO_ bar;\n"), std::runtime_error);
  const dbc::Database db = dbc::parse(
      "BO_ 2147483905 X: 2 N\n SG_ S : 8|8@0- (0.5,1) [-10|10] \"m\" A,B\n"
      "VAL_ 2147483905 S 0 \"zero\" 1 \"one\" ;\n");
  ASSERT_EQ(db.messages.size(), 1u);
  EXPECT_EQ(db.messages[0].can_id(), 0x101u);
  const dbc::Signal& s = db.messages[0].signals[0];
  EXPECT_FALSE(s.little_endian);
  EXPECT_TRUE(s.is_signed);
  EXPECT_DOUBLE_EQ(s.factor, 0.5);
  EXPECT_EQ(s.receivers, (std::vector<std::string>{"A", "B"}));
  EXPECT_EQ(s.value_names.at(1), "one");
}

}  // namespace
}  // namespace dozer::can
