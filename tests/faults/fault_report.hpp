// One row of the fault matrix (issue 12, docs/reliability.md): what a fault-injection test saw.
// Each test in tests/faults records its cases with record(); the record lands as one JSON file
// per case in <build>/faults/<id>.json and as one "FAULTCASE {...}" line on stdout, and
// `faults_table` turns the files into the table of docs/reliability.md (`make reliability`).
// Times are wall-clock milliseconds measured by the test from the moment it injected the fault.
#pragma once

#include <cmath>
#include <string>

namespace dozer::faults {

inline const double kNotApplicable = std::nan("");  // not constexpr: std::nan is not, in clang

struct FaultCase {
  std::string id;             // stable, sortable: "<group>.<what>", e.g. "can.drop.ARI"
  std::string group;          // table section: "CAN sensors", "NMEA", "DDS inputs", ...
  std::string fault;          // what was injected, e.g. "ARI frames dropped for 3 s"
  bool detected = false;      // the system noticed (a fault, a rejection counter, a mode change)
  // The fault changed nothing the system does (fully absorbed, e.g. lost packets that DDS repaired
  // before any input went stale): nothing to detect, so not counted as undetected. The test must
  // show the absence of an effect, not assume it.
  bool no_effect = false;
  double t_detect_ms = kNotApplicable;   // injection → detection (first evidence the test saw)
  double t_neutral_ms = kNotApplicable;  // injection → valve neutral (LIFT_VALVE_CMD enable 0 or
                                         // spool 0 while not AUTO); NaN: the valve never moved
  std::string mode;           // mode after the fault, as ControlStatus says ("FAULT", "STANDBY")
  std::string operator_sees;  // what the operator is told: fault flags, Health fault text
  std::string map_lost;       // map data lost: "none", "≤ 1 s", "n/a"
  bool self_engaged = false;  // AUTO without a fresh operator engage edge
  bool hang = false;          // a thread stopped answering (Health stopped, commands ignored)
  std::string note;           // anything else worth a line
};

// Writes the case (see above). The directory is $DOZER_FAULT_REPORT_DIR, else
// DOZER_BINARY_DIR/faults. Never throws (a report that cannot be written is printed only).
void record(const FaultCase& c);

// The JSON text of a case (one line), as record() writes it.
std::string to_json(const FaultCase& c);

}  // namespace dozer::faults
