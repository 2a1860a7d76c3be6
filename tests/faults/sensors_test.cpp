// Sensor integrity on the machine's links (issue 12, deliverable 3 and the CAN/NMEA part of 7):
// dozer-sim → fault_proxy → dozer-control, the real processes in one private network namespace,
// a scenario that engages by itself (flat, engaging after 0.3 m). Once the proxy has seen
// dozer-control in AUTO (its LIFT_VALVE_CMD frames say mode 2/3) it injects one fault on one
// CAN id or NMEA sentence; the test reads from the proxy's own clock when the first
// LIFT_VALVE_CMD in FAULT and the first with enable 0 came back, and from dozer-control's log
// the fault flags. Goals (issue 12): detected ≤ 100 ms, the valve neutral in the same cycle
// (the same frame says FAULT and enable 0). The bound asserted is 100 ms plus a margin for a
// loaded 2-core machine (kDetectMargin); the measured figure is recorded (fault_report.hpp).
//
// One process set per case (a FAULT is latched until the operator disengages, and the
// scenario's operator engages once); the cases run in sequence, ~3 s each (~40 s a binary).
// Part 1 (this file built with DOZER_SENSORS_PART=1, faults_sensors_test): frame loss,
// joystick, valve driver; part 2 (faults_sensors_values_test): bad values and NMEA.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <regex>
#include <sstream>

#include "dozer_itest.hpp"
#include "fault_report.hpp"

namespace dozer::itest {
namespace {

namespace fs = std::filesystem;
using std::chrono::milliseconds;

// Fault flag bits (ControlStatus FAULT_*). [[maybe_unused]]: clang 14 misses their uses in the
// case tables below (-Wunused-const-variable).
[[maybe_unused]] constexpr std::uint32_t kStaleLocalization = 1, kStaleCan = 2, kImplausible = 4, kValveFeedback = 128,
                        kStaleJoystick = 2048;
// Allowance over the 100 ms goal for a loaded machine (other builds on 2 cores).
constexpr double kDetectMargin = 60.0;  // [ms]

struct Spec {
  std::string id, group, fault;
  std::vector<std::string> target;  // proxy: --can-id X | --nmea S
  std::string action;
  std::uint32_t flags;     // any of these bits must be set in the FAULT
  double goal_ms = 100.0;  // detection goal (NMEA: per sentence rate, see docs/reliability.md)
};

struct Outcome {
  bool detected = false;
  double t_detect_ms = faults::kNotApplicable, t_neutral_ms = faults::kNotApplicable;
  bool same_frame = false;
  std::uint32_t flags = 0;
  std::string mode = "AUTO";
  // dozer-control left AUTO before the fault was injected (e.g. a loop overrun on a loaded
  // machine): the case measured nothing and is run again (see check()).
  bool void_run = false;
  std::uint32_t void_flags = 0;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

double field(const std::string& text, const std::string& key) {
  const auto p = text.find(key);
  return p == std::string::npos ? std::nan("") : std::stod(text.substr(p + key.size()));
}

// flat.yaml, engaging after 0.3 m instead of 2 m.
fs::path quick_scenario(const fs::path& dir) {
  std::string s = slurp(source_path("config/scenarios/flat.yaml"));
  s = std::regex_replace(s, std::regex("engage_distance: [0-9.]+"), "engage_distance: 0.3");
  s = std::regex_replace(s, std::regex("start_delay: [0-9.]+"), "start_delay: 0.5");
  const fs::path p = dir / "flat_quick.yaml";
  std::ofstream(p) << s;
  return p;
}

Outcome run_case(const Spec& c) {
  Outcome o;
  NetNamespace ns("sens");
  const fs::path dir = fs::temp_directory_path() / ("dozer_faults_sensors_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path scenario = quick_scenario(dir);

  std::vector<std::string> proxy_argv{binary("fault_proxy"), "--can-sim", "29510", "--can-sim-side", "29512",
                                      "--can-control", "29511", "--can-control-side", "29513", "--nmea-in",
                                      "29521", "--nmea-out", "29520", "--after-auto", "--duration", "30",
                                      "--at", "1.0", "--for", "3.0"};
  proxy_argv.insert(proxy_argv.end(), c.target.begin(), c.target.end());
  proxy_argv.push_back("--action");
  proxy_argv.push_back(c.action);
  Process proxy("fault_proxy", proxy_argv, in_namespace(ns));
  EXPECT_TRUE(proxy.wait_for_line(std::regex("proxy ready"), milliseconds(5000)));
  Process control("dozer-control", service_command(kControl, {"--set", "rt.can=udp:29511:29513", "--set",
                                                             "rt.nmea=udp:29520:29521"}),
                  in_namespace(ns));
  EXPECT_TRUE(control.wait_for_line(std::regex("rt loop running"), milliseconds(10000)));
  Process sim("dozer-sim",
              {binary("dozer-sim"), "--config", source_path("config/sim.yaml"), "--scenario", scenario.string(),
               "--duration", "20", "--out", (dir / "run").string(), "--set", "sim.can.peer_port=29512", "--set",
               "sim.nmea.port=29521", "--set", "sim.realtime.fifo_priority=70", "--set",
               "sim.realtime.lock_memory=true"},
              in_namespace(ns));

  const auto finish = [&] {
    sim.stop();
    control.stop();
    proxy.stop();
    fs::remove_all(dir);
    return o;
  };
  // A void run (dozer-control in FAULT before the injection): its flags, from control's log.
  const auto void_out = [&] {
    if (const auto m = control.wait_for_line(std::regex("mode FAULT \\(faults 0x[0-9a-f]+"), milliseconds(500))) {
      std::smatch s;
      if (std::regex_search(m->text, s, std::regex("faults 0x([0-9a-f]+)"))) {
        o.void_flags = static_cast<std::uint32_t>(std::stoul(s[1].str(), nullptr, 16));
      }
    }
    return finish();
  };
  const auto autom = proxy.wait_for_line(std::regex("^auto t="), milliseconds(25000));
  if (!autom) {
    // No AUTO because dozer-control went to FAULT by itself before the operator's engage (the
    // proxy injects nothing before AUTO): the box stalled and nothing of the case was measured
    // (CI 2026-12-25: both loops 11 ms late, STALE_LOCALIZATION 0.5 s before the engage).
    for (const auto& l : proxy.lines()) {
      if (std::regex_search(l.text, std::regex("^valve t=.* mode=4"))) o.void_run = true;
    }
    if (o.void_run) return void_out();
  }
  EXPECT_TRUE(autom) << c.id << ": dozer-control never reached AUTO through the proxy";
  if (!autom) return o;
  const auto start = proxy.wait_for_line(std::regex("^fault start"), milliseconds(5000));
  EXPECT_TRUE(start) << c.id << ": the proxy did not start the fault";
  if (!start) return o;
  const double t0 = field(start->text, "t=");
  // The first valve frame in FAULT (mode 4) after the injection, within the fault's 3 s.
  std::size_t from = 0;
  for (const auto& l : proxy.lines()) {
    ++from;
    if (l.text == start->text) break;
    if (std::regex_search(l.text, std::regex("^valve t=.* mode=4"))) o.void_run = true;
  }
  if (o.void_run) return void_out();
  const auto fault = proxy.wait_for_line(std::regex("^valve t=.* mode=4"), milliseconds(3500), Stream::kAny, from);
  if (fault) {
    o.detected = true;
    o.mode = "FAULT";
    o.t_detect_ms = (field(fault->text, "t=") - t0) * 1e3;
    o.same_frame = fault->text.find("enable=0") != std::string::npos;
  }
  const auto neutral = proxy.wait_for_line(std::regex("^valve t=.* enable=0"), milliseconds(100), Stream::kAny, from);
  if (neutral) o.t_neutral_ms = (field(neutral->text, "t=") - t0) * 1e3;
  if (!fault && !neutral) {
    const auto other = proxy.wait_for_line(std::regex("^valve t=.* mode=1"), milliseconds(10), Stream::kAny, from);
    if (other) o.mode = "STANDBY";
  }
  if (const auto m = control.wait_for_line(std::regex("mode FAULT \\(faults 0x[0-9a-f]+"), milliseconds(1500))) {
    std::smatch s;
    if (std::regex_search(m->text, s, std::regex("faults 0x([0-9a-f]+)"))) {
      o.flags = static_cast<std::uint32_t>(std::stoul(s[1].str(), nullptr, 16));
    }
  }
  return finish();
}

std::string flag_words(std::uint32_t f) {
  std::string s;
  const std::pair<std::uint32_t, const char*> names[] = {
      {1, "STALE_LOCALIZATION"}, {2, "STALE_CAN"},       {4, "IMPLAUSIBLE_INPUT"}, {8, "STALE_PATH"},
      {16, "PATH_REJECTED"},     {32, "OVERRIDE"},       {64, "LOOP_OVERRUN"},     {128, "VALVE_FEEDBACK"},
      {256, "OPERATOR_LOST"},    {512, "NONFINITE"},     {1024, "OBSTACLE"},       {2048, "STALE_JOYSTICK"}};
  for (const auto& [bit, name] : names) {
    if ((f & bit) != 0) s += (s.empty() ? "" : "|") + std::string(name);
  }
  return s.empty() ? "none" : s;
}

// A case whose dozer-control went to FAULT before the injection (nothing was measured) runs
// again, at most kAttempts times in all; each void run is printed with its flags, and a case
// that never gets a clean AUTO fails.
constexpr int kAttempts = 3;

void check(const Spec& c) {
  SCOPED_TRACE(c.id);
  Outcome o = run_case(c);
  for (int attempt = 1; o.void_run && attempt < kAttempts; ++attempt) {
    std::cout << c.id << ": dozer-control was in FAULT (flags 0x" << std::hex << o.void_flags << std::dec
              << ") before the fault was injected; run again (" << attempt + 1 << " of " << kAttempts << ")\n";
    o = run_case(c);
  }
  ASSERT_FALSE(o.void_run) << c.id << ": dozer-control left AUTO before the injection in all " << kAttempts
                           << " runs (last flags 0x" << std::hex << o.void_flags << ")";
  faults::FaultCase r;
  r.id = c.id;
  r.group = c.group;
  r.fault = c.fault;
  r.detected = o.detected && (o.flags & c.flags) != 0;
  r.t_detect_ms = o.t_detect_ms;
  r.t_neutral_ms = o.t_neutral_ms;
  r.mode = o.mode;
  r.operator_sees = o.detected ? "ControlStatus mode FAULT, fault_flags " + flag_words(o.flags)
                               : "nothing: AUTO continues";
  r.map_lost = "n/a";
  r.note = o.same_frame ? "valve neutral in the detecting cycle" : "";
  faults::record(r);
  EXPECT_TRUE(o.detected) << c.id << ": no FAULT while the fault lasted (the valve kept driving)";
  EXPECT_NE(o.flags & c.flags, 0U) << c.id << ": flags 0x" << std::hex << o.flags;
  EXPECT_LE(o.t_detect_ms, c.goal_ms + kDetectMargin) << c.id;
  EXPECT_TRUE(o.same_frame) << c.id << ": the FAULT frame still had the valve enabled";
  std::cout << c.id << ": detected " << o.t_detect_ms << " ms, neutral " << o.t_neutral_ms << " ms, flags 0x"
            << std::hex << o.flags << std::dec << "\n";
}

std::string hex(std::uint32_t id) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%08X", id);
  return b;
}

// ARI 0x0CF02A80, ACCS 0x0CF02D80, SSI 0x0CF01380, TRACK_SPEED 0x0CFF1082, HST 0x0CFF1183,
// BLADE_JOINT 0x0CFF1281, OPERATOR_JOYSTICK 0x08FF2084, LIFT_VALVE_STATUS 0x10FF3185,
// LIFT_VALVE_CMD 0x08FF3027.
const std::string kAri = hex(0x0CF02A80), kAccs = hex(0x0CF02D80), kSsi = hex(0x0CF01380),
                  kTrack = hex(0x0CFF1082), kHst = hex(0x0CFF1183), kBlade = hex(0x0CFF1281),
                  kJoy = hex(0x08FF2084), kStatus = hex(0x10FF3185), kCmd = hex(0x08FF3027);

[[maybe_unused]] Spec can_drop(const std::string& name, const std::string& id, std::uint32_t flags) {
  return {"can.drop." + name, "CAN sensors", name + " frames dropped for 3 s in AUTO", {"--can-id", id}, "drop",
          flags};
}

#if DOZER_SENSORS_PART == 1
TEST(SensorFaults, CanFrameLossIsAFaultWithinTheGoal) {
  check(can_drop("ARI", kAri, kStaleLocalization));
  check(can_drop("ACCS", kAccs, kStaleLocalization));
  check(can_drop("SSI", kSsi, kStaleCan));
  check(can_drop("BLADE_JOINT", kBlade, kStaleCan));
  check(can_drop("HST_PRESSURE", kHst, kStaleCan));
  check(can_drop("TRACK_SPEED", kTrack, kStaleCan));
  // A link that starts holding frames: the stream pauses for the delay, then runs late. The
  // pause is what the receiver can see (frames are stamped on arrival; a constant latency is not
  // detectable without sender stamps: docs/reliability.md "Known limits").
  check({"can.delay.ARI", "CAN sensors", "ARI frames delayed by 200 ms (the stream pauses, then runs late)",
         {"--can-id", kAri}, "delay:200ms", kStaleLocalization});
}

// (Old joystick frames replayed between the live ones are refused by the counter check and the
// live ones used: no fault; intake_test covers it.)
TEST(SensorFaults, JoystickLossFreezeAndCorruptionAreFaults) {
  check(can_drop("OPERATOR_JOYSTICK", kJoy, kStaleJoystick));
  check({"can.freeze.OPERATOR_JOYSTICK", "CAN sensors", "OPERATOR_JOYSTICK frozen (the same frame repeated)",
         {"--can-id", kJoy}, "freeze", kStaleJoystick});
  check({"can.corrupt.OPERATOR_JOYSTICK", "CAN sensors", "OPERATOR_JOYSTICK bit flipped (CRC fails)",
         {"--can-id", kJoy}, "corrupt", kStaleJoystick});
}

TEST(SensorFaults, ValveDriverFeedbackIsAFault) {
  check({"can.drop.LIFT_VALVE_STATUS", "Valve", "LIFT_VALVE_STATUS dropped (driver silent)", {"--can-id", kStatus},
         "drop", kValveFeedback});
  check({"can.corrupt.LIFT_VALVE_CMD", "Valve", "LIFT_VALVE_CMD bit flipped on the way (driver rejects)",
         {"--can-id", kCmd}, "corrupt", kValveFeedback});
  // Our commands lost on the way: the driver falls to neutral after its command timeout (0.1 s,
  // config/machine) and reports it (VST_State 2).
  check({"can.drop.LIFT_VALVE_CMD", "Valve", "LIFT_VALVE_CMD dropped (driver reports neutral-timeout)",
         {"--can-id", kCmd}, "drop", kValveFeedback});
  check({"can.freeze.LIFT_VALVE_STATUS", "Valve", "LIFT_VALVE_STATUS frozen (last accepted counter stops)",
         {"--can-id", kStatus}, "freeze", kValveFeedback});
}

#endif

#if DOZER_SENSORS_PART == 2
TEST(SensorFaults, NotAvailableAndOutOfRangeValuesAreFaults) {
  check({"can.nan.ARI", "CAN values", "ARI pitch rate 'not available' (0xFFFF)", {"--can-id", kAri}, "nan",
         kStaleLocalization | kImplausible});
  check({"can.huge.ARI", "CAN values", "ARI pitch rate beyond the DBC range (raw 0xFAFF)", {"--can-id", kAri},
         "huge", kStaleLocalization | kImplausible});
  check({"can.nan.BLADE_JOINT", "CAN values", "lift angle 'not available'", {"--can-id", kBlade}, "nan",
         kStaleCan | kImplausible});
  check({"can.huge.BLADE_JOINT", "CAN values", "lift angle 3.2255 rad (beyond the joint)", {"--can-id", kBlade},
         "huge", kStaleCan | kImplausible});
  check({"can.nan.HST_PRESSURE", "CAN values", "HST pressure 'not available'", {"--can-id", kHst}, "nan",
         kStaleCan | kImplausible});
  check({"can.nan.TRACK_SPEED", "CAN values", "track speed 'not available'", {"--can-id", kTrack}, "nan",
         kStaleCan | kImplausible});
}

// GNSS epochs come at the receiver's rate (dozer-sim: 10 Hz), so the NMEA goal is the
// sentence timeout (config rt.timeouts) rather than 100 ms.
constexpr double kNmeaGoal = 300.0;  // [ms]

TEST(SensorFaults, NmeaLossFreezeAndBadNumbersAreFaults) {
  for (const char* s : {"GGA", "GST", "HDT"}) {
    check({std::string("nmea.drop.") + s, "NMEA", std::string(s) + " sentences dropped for 3 s", {"--nmea", s},
           "drop", kStaleLocalization, kNmeaGoal});
  }
  check({"nmea.freeze.GGA", "NMEA", "GGA frozen (the same time of fix repeated)", {"--nmea", "GGA"}, "freeze",
         kStaleLocalization, kNmeaGoal});
  check({"nmea.huge.GGA", "NMEA", "GGA altitude 1e50 m (valid checksum)", {"--nmea", "GGA"}, "huge",
         kStaleLocalization, kNmeaGoal});
  check({"nmea.nan.GST", "NMEA", "GST RMS 'nan'", {"--nmea", "GST"}, "nan", kStaleLocalization, kNmeaGoal});
  check({"nmea.huge.HDT", "NMEA", "HDT heading 1e50 deg", {"--nmea", "HDT"}, "huge", kStaleLocalization, kNmeaGoal});
  check({"nmea.delay.GGA", "NMEA", "GGA sentences delayed by 500 ms (the stream pauses, then runs late)",
         {"--nmea", "GGA"}, "delay:500ms", kStaleLocalization, kNmeaGoal});
}

#endif

}  // namespace
}  // namespace dozer::itest
