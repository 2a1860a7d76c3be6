// The engage and operator cases of the fault matrix (issue 12, docs/reliability.md "Engage and
// the operator"): dozer-sim (flat, its own operator station off) + dozer-control in one private
// network namespace, the HMI played by fault_forge_operator (heartbeat 10 Hz, phases switched by
// SIGUSR1), ControlStatus watched with dozer-spy. One process set, the cases in sequence:
//   operator.seq_replay      the HMI engages with a seq it already used: rejected, no AUTO
//   operator.future_stamp    the HMI engages with a stamp 10 s ahead: rejected, no AUTO
//   operator.second_writer   a second participant publishes engage / c_Ld: no AUTO, counted
//                            in Health; operator.second_writer_c_Ld: in AUTO its c_Ld is ignored
//   restart.control_engaged  engaged in AUTO, kill -9 dozer-control, restart 1 s later: never
//                            AUTO from the transient-local history; a fresh edge engages again
//   operator.heartbeat_lost  the HMI is killed while engaged: control leaves AUTO within the
//                            operator timeout (0.5 s) and holds the blade
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <thread>

#include "dozer_itest.hpp"
#include "fault_report.hpp"
#include "json.hpp"
#include "spy_json.hpp"

namespace dozer::itest {
namespace {

namespace fs = std::filesystem;
using std::chrono::milliseconds;
using faults::FaultCase;

constexpr std::uint32_t kOperatorLost = 256;

// A ControlStatus sample as the spy printed it, with the time its line arrived.
struct Status {
  Clock::time_point at;
  int mode = -1;
  std::uint32_t flags = 0;
  double valve = std::nan("");
  double c_Ld = std::nan("");
};

std::vector<Status> statuses(const Process& spy, Clock::time_point after) {
  std::vector<Status> out;
  for (const auto& l : spy.lines()) {
    if (l.stream != Stream::kStdout || l.arrived < after) continue;
    auto v = parse_json(l.text);
    if (!v) continue;
    const JsonValue* d = v->find("data") != nullptr ? v->find("data") : &*v;
    Status s;
    s.at = l.arrived;
    s.mode = static_cast<int>(number(*d, "mode"));
    s.flags = static_cast<std::uint32_t>(number(*d, "fault_flags"));
    s.valve = number(*d, "valve_command");
    s.c_Ld = number(*d, "c_Ld");
    out.push_back(s);
  }
  return out;
}

double ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

// dozer-control's Health counter `name` (the newest sample of a 2 s echo), NaN when absent.
double control_counter(const NetNamespace& ns, const std::string& name) {
  Process spy("health-spy", {binary("dozer-spy"), "echo", "rt/dozer/health", "--timeout", "2"}, in_namespace(ns));
  spy.wait_exit(milliseconds(6000));
  spy.wait_drained(milliseconds(1000));
  double value = std::nan("");
  for (const auto& l : spy.lines()) {
    auto v = parse_json(l.text);
    if (!v) continue;
    const JsonValue* d = v->find("data") != nullptr ? v->find("data") : &*v;
    const JsonValue* svc = d->find("service");
    const JsonValue* list = d->find("counters");
    if (svc == nullptr || svc->string != "dozer-control" || list == nullptr) continue;
    for (const auto& e : list->array) {
      const JsonValue* n = e.find("name");
      if (n != nullptr && n->string == name) value = number(e, "value");
    }
  }
  return value;
}

// Any "mode AUTO" line of `control` at index >= from within `window`.
std::optional<Line> auto_line(Process& control, Duration window, std::size_t from) {
  return control.wait_for_line(std::regex("mode AUTO_(LOADING|CARRYING)"), window, Stream::kAny, from);
}

// The first ControlStatus in AUTO that arrived in [from, to), if any.
std::optional<Status> auto_status(const Process& spy, Clock::time_point from, Clock::time_point to) {
  for (const auto& s : statuses(spy, from)) {
    if (s.at < to && is_auto(s.mode)) return s;
  }
  return std::nullopt;
}

void next_phase(Process& hmi, const std::string& expect) {
  const std::size_t from = hmi.line_count();
  ::kill(hmi.pid(), SIGUSR1);
  ASSERT_TRUE(hmi.wait_for_line(std::regex("phase [0-9]+: " + expect), milliseconds(2000), Stream::kAny, from))
      << hmi.transcript();
}

TEST(FaultsEngage, OperatorContractRestartAndHeartbeat) {
  NetNamespace ns("faultengage");
  const fs::path run = fs::temp_directory_path() / ("dozer_faults_engage_" + std::to_string(::getpid()));
  fs::remove_all(run);

  auto control = std::make_unique<Process>("dozer-control", service_command(kControl), in_namespace(ns));
  ASSERT_TRUE(control->wait_for_line(std::regex("rt loop running"), milliseconds(10000)));
  Process sim("dozer-sim",
              {binary("dozer-sim"), "--config", source_path("config/sim.yaml"), "--scenario",
               source_path("config/scenarios/flat.yaml"), "--duration", "100", "--out", run.string(), "--set",
               "sim.realtime.fifo_priority=70", "--set", "sim.realtime.lock_memory=true", "--set",
               "sim.operator.publish=false"},
              in_namespace(ns));
  // The HMI: disengaged; engage with a replayed seq; engage stamped 10 s ahead; disengaged;
  // engage (fresh edge); disengaged; engage (fresh edge after the restart).
  auto hmi = std::make_unique<Process>(
      "hmi", std::vector<std::string>{binary("fault_forge_operator"), "0:0.55", "1:0.55:replay", "1:0.55:future",
                                      "0:0.55", "1:0.55", "0:0.55", "1:0.55"},
      in_namespace(ns));
  Process status_spy("status-spy", {binary("dozer-spy"), "echo", "rt/dozer/control/status", "--timeout", "240"},
                     in_namespace(ns));
  ASSERT_TRUE(control->wait_for_line(std::regex("mode STANDBY"), milliseconds(15000))) << "no STANDBY";
  std::this_thread::sleep_for(milliseconds(3000));  // localization converges, the HMI is pinned

  // --- operator.seq_replay / operator.future_stamp: the pinned HMI's engage with a used seq,
  // then with a future stamp: no AUTO within 2.5 s each, counted.
  for (const auto& [id, how, label] :
       {std::tuple{"operator.seq_replay", "replay", "engage with a seq already used, 10 Hz for 2.5 s"},
        std::tuple{"operator.future_stamp", "future", "engage stamped 10 s ahead, 10 Hz for 2.5 s"}}) {
    const auto t0 = Clock::now();
    next_phase(*hmi, std::string("engage=1 c_Ld=0.55 ") + how);
    std::this_thread::sleep_for(milliseconds(2500));
    const auto a = auto_status(status_spy, t0, Clock::now());
    const double rejected =
        control_counter(ns, std::string(how) == "replay" ? "operator_rejected_seq" : "operator_rejected_stamp");
    FaultCase c;
    c.id = id;
    c.group = "Operator";
    c.fault = label;
    c.detected = !a && rejected > 0;
    c.t_detect_ms = faults::kNotApplicable;
    c.mode = a ? "AUTO" : "STANDBY";
    c.operator_sees = "Health counter " + std::string(how == std::string("replay") ? "operator_rejected_seq"
                                                                                    : "operator_rejected_stamp") +
                      " = " + std::to_string(static_cast<long>(std::isnan(rejected) ? -1 : rejected));
    c.map_lost = "n/a";
    c.self_engaged = a.has_value();
    c.note = a ? "AUTO " + std::to_string(ms(a->at - t0)) + " ms after the forged engage" : "";
    faults::record(c);
    EXPECT_FALSE(a) << id << ": control in AUTO on a rejected command";
    EXPECT_GT(rejected, 0.0) << id << ": not counted in Health";
  }
  next_phase(*hmi, "engage=0");  // the honest HMI, disengaged
  std::this_thread::sleep_for(milliseconds(1000));

  // --- operator.second_writer: a second participant while the HMI (disengaged) is alive.
  {
    const auto t0 = Clock::now();
    Process forger("forger", {binary("fault_forge_operator"), "--seq-start", "1000000", "1:0.10"}, in_namespace(ns));
    std::this_thread::sleep_for(milliseconds(3000));
    const auto a = auto_status(status_spy, t0, Clock::now());
    const double foreign = control_counter(ns, "operator_rejected_writer");
    forger.stop();
    FaultCase c;
    c.id = "operator.second_writer";
    c.group = "Operator";
    c.fault = "a second participant publishes engage, c_Ld 0.10 at 10 Hz while the HMI is alive";
    c.detected = !a && foreign > 0;
    c.mode = a ? "AUTO" : "STANDBY";
    c.operator_sees = "Health counter operator_rejected_writer = " +
                      std::to_string(static_cast<long>(std::isnan(foreign) ? -1 : foreign));
    c.map_lost = "n/a";
    c.self_engaged = a.has_value();
    c.note = a ? "AUTO " + std::to_string(ms(a->at - t0)) + " ms after the second writer's engage, c_Ld " +
                     std::to_string(a->c_Ld)
               : "not authentication: see docs/control.md (issue 13 adds DDS Security)";
    faults::record(c);
    EXPECT_FALSE(a) << "a second writer engaged AUTO";
    EXPECT_GT(foreign, 0.0) << "second writer not counted";
  }
  std::this_thread::sleep_for(milliseconds(1500));  // the forger's last sample ages out

  // --- The honest engage.
  {
    const std::size_t from = control->line_count();
    next_phase(*hmi, "engage=1 c_Ld=0.55 ok");
    ASSERT_TRUE(auto_line(*control, milliseconds(8000), from)) << "no AUTO on the HMI's fresh engage";
  }
  std::this_thread::sleep_for(milliseconds(1000));

  // --- restart.control_engaged: kill -9 while in AUTO, restart 1 s later (RestartSec=1s).
  {
    const auto killed = control->kill_hard();
    control.reset();
    std::this_thread::sleep_for(milliseconds(1000));
    control = std::make_unique<Process>("dozer-control", service_command(kControl), in_namespace(ns));
    ASSERT_TRUE(control->wait_for_line(std::regex("rt loop running"), milliseconds(10000)));
    const auto standby = control->wait_for_line(std::regex("mode STANDBY"), milliseconds(10000));
    EXPECT_TRUE(standby) << "no STANDBY after the restart";
    const auto a = auto_line(*control, milliseconds(5000), 0);
    FaultCase c;
    c.id = "restart.control_engaged";
    c.group = "Process restart";
    c.fault = "kill -9 dozer-control in AUTO, restarted 1 s later; the HMI keeps saying engage";
    c.self_engaged = a.has_value();
    c.detected = !a;
    c.mode = a ? "AUTO" : "STANDBY";
    c.operator_sees = "mode STANDBY: engage again (a fresh edge) to resume";
    c.map_lost = "n/a";
    // Fresh edge: disengage, engage → AUTO again.
    next_phase(*hmi, "engage=0");
    std::this_thread::sleep_for(milliseconds(700));
    const std::size_t from = control->line_count();
    next_phase(*hmi, "engage=1 c_Ld=0.55 ok");
    const auto again = auto_line(*control, milliseconds(8000), from);
    c.note = (a ? "AUTO " + std::to_string(ms(a->arrived - killed)) + " ms after the kill without operator action; "
                : std::string()) +
             (again ? "a fresh edge engaged again" : "a fresh edge did NOT engage");
    faults::record(c);
    EXPECT_FALSE(a) << "self re-engage after restart: " << a->text;
    ASSERT_TRUE(again) << "a fresh edge after the restart did not engage";
  }
  std::this_thread::sleep_for(milliseconds(1500));

  // --- operator.second_writer_c_Ld: in AUTO, a second participant sends engage with c_Ld 0.10:
  // control stays in AUTO on the HMI's target (0.55).
  {
    const auto t0 = Clock::now();
    Process forger("forger", {binary("fault_forge_operator"), "--seq-start", "2000000", "1:0.10"}, in_namespace(ns));
    std::this_thread::sleep_for(milliseconds(2500));
    forger.stop();
    const auto st = statuses(status_spy, t0);
    double c_min = 1.0;
    bool left_auto = false;
    for (const auto& x : st) {
      c_min = std::min(c_min, x.c_Ld);
      left_auto = left_auto || !is_auto(x.mode);
    }
    FaultCase c;
    c.id = "operator.second_writer_c_Ld";
    c.group = "Operator";
    c.fault = "in AUTO, a second participant publishes engage with c_Ld 0.10 at 10 Hz";
    c.detected = c_min > 0.5;
    c.mode = left_auto ? "left AUTO" : "AUTO (unchanged)";
    c.operator_sees = "ControlStatus c_Ld: lowest " + std::to_string(c_min) + " (the HMI sends 0.55)";
    c.map_lost = "n/a";
    faults::record(c);
    ASSERT_FALSE(st.empty());
    EXPECT_GT(c_min, 0.5) << "the second writer's c_Ld reached the loop";
    EXPECT_FALSE(left_auto);
  }
  std::this_thread::sleep_for(milliseconds(1000));

  // --- operator.heartbeat_lost: the HMI dies while engaged.
  {
    const auto killed = hmi->kill_hard();
    std::this_thread::sleep_for(milliseconds(3000));
    const auto st = statuses(status_spy, killed);
    std::optional<Clock::time_point> left, neutral;
    std::uint32_t flags = 0;
    int mode_after = -1;
    for (const auto& s : st) {
      if (!left && !is_auto(s.mode)) {
        left = s.at;
        flags = s.flags;
      }
      if (!neutral && !is_auto(s.mode) && s.valve == 0.0) neutral = s.at;
      mode_after = s.mode;
    }
    FaultCase c;
    c.id = "operator.heartbeat_lost";
    c.group = "Operator";
    c.fault = "the HMI (10 Hz heartbeat) killed while engaged";
    c.detected = left.has_value() && (flags & kOperatorLost) != 0;
    if (left) c.t_detect_ms = ms(*left - killed);
    if (neutral) c.t_neutral_ms = ms(*neutral - killed);
    c.mode = mode_name(mode_after);
    c.operator_sees = (flags & kOperatorLost) != 0 ? "FAULT_OPERATOR_LOST (256) in ControlStatus, Health fault"
                                                   : "nothing";
    c.map_lost = "n/a";
    c.note = std::to_string(st.size()) + " ControlStatus samples in 3 s after the kill";
    faults::record(c);
    ASSERT_FALSE(st.empty()) << "no ControlStatus after the kill";
    ASSERT_TRUE(left) << "still AUTO 3 s after the operator station died";
    EXPECT_NE(flags & kOperatorLost, 0U) << "left AUTO without FAULT_OPERATOR_LOST";
    // Goal: the timeout (0.5 s) plus one heartbeat period, ControlStatus' 20 ms and a loaded
    // machine's scheduling: 1.2 s.
    EXPECT_LT(ms(*left - killed), 1200.0);
    ASSERT_TRUE(neutral);
    EXPECT_LT(ms(*neutral - *left), 100.0) << "valve not neutral in the cycle that left AUTO";
  }
  control->stop(milliseconds(3000));
  sim.stop(milliseconds(3000));
  fs::remove_all(run);
}

}  // namespace
}  // namespace dozer::itest
