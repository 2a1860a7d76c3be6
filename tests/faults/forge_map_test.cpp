// Fault matrix, "DDS inputs": forged MapTile / NominalPath samples from a second participant
// (issue 12, "Forged tiles" / "Forged paths"; docs/reliability.md "Map tiles and nominal paths
// from DDS"). The real dozer-sim (flat, real time, the scenario's operator engages by itself),
// dozer-control and dozer-mapping (genuine tiles and paths) run in one private network
// namespace; tests/faults/tools/forge_map.cpp (fault_forge_map) publishes one forgery per case
// while control is in AUTO and reports what it saw. Each case asserts: the forgery is rejected
// and counted in Health, control stays in AUTO (a forged input is not a reason to stop the
// machine — it is refused), the blade is not moved by it (edge elevation, the valve never held
// at exactly 0 in AUTO, no non-finite reference), Health keeps coming (the wait-set thread
// answers); the flood case also sends a disengage during the flood, which must be processed
// within 1 s; at the end SIGTERM must end dozer-control. Every wait is bounded: a hang is
// recorded (hang = true) and the test goes on to the end.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <optional>
#include <string>
#include <thread>

#include "dozer_itest.hpp"
#include "fault_report.hpp"
#include "json.hpp"
#include "spy_json.hpp"

namespace dozer::itest {
namespace {

namespace fs = std::filesystem;
using std::chrono::milliseconds;

struct Case {
  const char* name;   // fault_forge_map CASE
  const char* id;     // fault matrix id
  const char* fault;  // what was injected
};

const Case kCases[] = {
    {"tile_nan_res", "dds.tile.nan_resolution", "MapTile with resolution NaN"},
    {"tile_nan_origin", "dds.tile.nan_origin", "MapTile with origin_x NaN"},
    {"tile_oversize", "dds.tile.oversize", "MapTile declaring 1024x1024 cells (≈450 bytes)"},
    {"tile_epoch_max", "dds.tile.epoch_max",
     "MapTile with map_epoch UINT32_MAX from a second writer, then a path 0.5 m below ground"},
    {"path_future", "dds.path.future_stamp", "NominalPath stamped a year ahead (5 Hz)"},
    {"path_huge", "dds.path.huge_coefficients", "NominalPath with g1=50, g2=1e4, g3=1e6 (5 Hz)"},
    {"path_1e300", "dds.path.coefficient_1e300", "NominalPath with g2=1e300 (5 Hz)"},
    {"path_knots", "dds.path.knots",
     "NominalPath of 256 knots 1 mm apart / 8 knots over 5 km (5 Hz)"},
    {"path_s_range", "dds.path.s_range_1e12", "NominalPath over s in [-1e12, 1e12] (5 Hz)"},
};
// Its own process set: the disengage ends AUTO.
const Case kFlood[] = {
    {"tile_flood", "dds.tile.flood",
     "200 MapTiles declaring 1024x1024 cells, a disengage 0.2 s into the flood"},
};


// dozer-mapping, dozer-control and dozer-sim (flat, engaged) in namespace `name`; runs `cases`
// in order with fault_forge_map, then SIGTERMs control (recorded as `term_id`).
// With `restart_mapping`, dozer-mapping is then killed (-9) and restarted: its new writer must take
// over the mirror (once the old writer's lease expired) while control stays in AUTO.
void run_cases(const char* name,
               const Case* begin,
               const Case* end,
               const char* term_id,
               bool restart_mapping = false) {
  NetNamespace ns(name);
  const fs::path run = fs::temp_directory_path() /
                       ("dozer_faults_" + std::string(name) + "_" + std::to_string(::getpid()));
  fs::remove_all(run);
  Process mapping("dozer-mapping", service_command(kMapping, {"--set", "store.directory=off"}),
                  in_namespace(ns));
  ASSERT_TRUE(mapping.wait_for_line(std::regex("started"), milliseconds(15000)));
  Process control("dozer-control", service_command(kControl), in_namespace(ns));
  ASSERT_TRUE(control.wait_for_line(std::regex("rt loop running"), milliseconds(15000)));
  // flat: the operator engages at 2 m (≈ 6.5 s); the pass is lengthened to 44 m (≈ 110 s; the
  // terrain ends at 50 m), so that every case runs in AUTO even when the machine is loaded and
  // each tool's discovery is slow (at 35 m the pass once ended during the last cases of a loaded
  // run: "left AUTO", then NOTREADY).
  Process sim(
      "dozer-sim",
      {binary("dozer-sim"), "--config", source_path("config/sim.yaml"), "--scenario",
       source_path("config/scenarios/flat.yaml"), "--pass-length", "44", "--duration", "140",
       "--out", run.string(),
       "--set", "sim.realtime.fifo_priority=70", "--set", "sim.realtime.lock_memory=true"},
      in_namespace(ns));
  ASSERT_TRUE(
      control.wait_for_line(std::regex("mode AUTO_(LOADING|CARRYING)"), milliseconds(30000)))
      << "no AUTO after the scenario's engage";

  bool hung = false;  // once control hung, later cases cannot be judged
  for (const Case* it = begin; it != end; ++it) {
    const Case& c = *it;
    SCOPED_TRACE(c.name);
    faults::FaultCase fc;
    fc.id = c.id;
    fc.group = "DDS inputs";
    fc.fault = c.fault;
    fc.map_lost = "none";
    fc.mode = "?";
    std::optional<JsonValue> result;
    std::string raw;
    if (!hung) {
      Process tool(std::string("forge-") + c.name,
                   {binary("fault_forge_map"), c.name, "--window", "4"}, in_namespace(ns));
      const auto line = tool.wait_for_line(std::regex("^(RESULT|NOTREADY)"), milliseconds(45000),
                                           Stream::kStdout);
      tool.stop(milliseconds(1000));
      if (line && line->text.rfind("RESULT ", 0) == 0) {
        raw = line->text;
        result = parse_json(line->text.substr(7));
      }
      if (!result) fc.note = line ? line->text : "fault_forge_map gave no result";
    } else {
      fc.note = "not run: dozer-control hung in an earlier case";
    }
    if (!result) {
      fc.hang = true;
      hung = true;
      faults::record(fc);
      ADD_FAILURE() << c.name << ": " << fc.note;
      continue;
    }
    const JsonValue& r = *result;
    const double gap = number(r, "health_gap_s");
    fc.detected = flag(r, "detected");
    fc.t_detect_ms = fc.detected ? number(r, "t_detect_ms") : faults::kNotApplicable;
    fc.mode = mode_name(static_cast<int>(number(r, "mode_end")));
    fc.hang = gap > 3.0;
    hung = hung || fc.hang;
    const bool flood = std::string(c.name) == "tile_flood";
    const bool tile =
        std::string(c.name).rfind("tile", 0) == 0 && !std::string(c.name).ends_with("epoch_max");
    fc.operator_sees = !fc.detected ? "nothing"
                       : tile       ? "Health: tiles_rejected_* counters"
                                    : "Health: paths_rejected_* counters";
    char note[512];
    const JsonValue* reasons = r.find("reasons");
    std::snprintf(note, sizeof note,
                  "%s; rejected %g, edge moved %.3f m, z_G moved %.3f m, valve 0 in AUTO %.2f s, "
                  "Health gap %.2f s",
                  reasons != nullptr ? reasons->string.c_str() : "", number(r, "rejected"),
                  number(r, "dz_edge_max"), number(r, "dz_G_max"), number(r, "zero_valve_auto_s"), gap);
    fc.note = note;
    if (flood) {
      const double latency = number(r, "t_left_auto_ms") - number(r, "t_disengage_ms");
      fc.note += "; disengage processed after " +
                 (flag(r, "left_auto") ? std::to_string(static_cast<int>(latency)) + " ms"
                                       : std::string("never"));
      fc.t_neutral_ms = flag(r, "left_auto") ? number(r, "t_left_auto_ms") : faults::kNotApplicable;
      EXPECT_TRUE(flag(r, "left_auto"))
          << "the disengage sent during the flood was never processed";
      EXPECT_LT(latency, 1000.0) << "disengage during the flood took " << latency << " ms";
      // Whether the flood is taken in slices (max_tiles_per_wake) depends on how many samples
      // pile up before the wait-set wakes: when it keeps up, no wake-up is deferred. So the
      // count is recorded, not asserted (a clean-clone CI run saw 0 while the disengage took
      // 18 ms); what must hold is the outcome above: the disengage and Health get through.
      fc.note +=
          ", " + std::to_string(static_cast<int>(number(r, "wakes_deferred"))) + " wake-ups deferred";
    } else {
      EXPECT_FALSE(flag(r, "left_auto")) << "control left AUTO because of a forged input";
      EXPECT_FALSE(flag(r, "faulted"));
    }
    std::cout << "FORGE " << c.name << ": " << raw << "\n";
    faults::record(fc);
    EXPECT_TRUE(fc.detected) << "forgery not rejected/counted";
    EXPECT_FALSE(fc.hang) << "Health stopped for " << gap << " s";
    EXPECT_LT(number(r, "dz_edge_max"), 0.25) << "the blade moved with the forgery";
    EXPECT_LT(number(r, "dz_G_max"), 0.3) << "the forged path reached the feedforward";
    EXPECT_LT(number(r, "zero_valve_auto_s"), 0.5) << "valve held at exactly 0 while AUTO";
    EXPECT_FALSE(flag(r, "nonfinite")) << "non-finite reference or command in ControlStatus";
    if (std::string(c.name) == "tile_epoch_max") {
      EXPECT_GE(number(r, "mirrored_after"), number(r, "mirrored_before")) << "genuine tiles dropped";
      EXPECT_LE(number(r, "genuine_tiles_rejected"), 1.0)
          << "genuine tiles rejected after the forged epoch";
    }
  }

  std::optional<Process> mapping2;
  if (restart_mapping && !hung) {
    faults::FaultCase fc;
    fc.id = "dds.tile.mapping_restart";
    fc.group = "DDS inputs";
    fc.fault =
        "dozer-mapping killed (-9) and restarted 1 s later: its new writer takes over the mirror";
    fc.map_lost = "none";
    const auto killed = mapping.kill_hard();
    std::this_thread::sleep_for(milliseconds(1000));
    mapping2.emplace("dozer-mapping", service_command(kMapping, {"--set", "store.directory=off"}),
                     in_namespace(ns));
    Process tool("forge-map_takeover",
                 {binary("fault_forge_map"), "map_takeover", "--window", "20"}, in_namespace(ns));
    const auto line =
        tool.wait_for_line(std::regex("^(RESULT|NOTREADY)"), milliseconds(60000), Stream::kStdout);
    tool.stop(milliseconds(1000));
    std::optional<JsonValue> result;
    if (line && line->text.rfind("RESULT ", 0) == 0) result = parse_json(line->text.substr(7));
    if (result) {
      const JsonValue& r = *result;
      std::cout << "FORGE map_takeover: " << line->text << "\n";
      fc.detected = flag(r, "detected");
      // From the kill: the tool started after the restart; its t_detect counts from its own start.
      const double tool_start_ms =
          std::chrono::duration<double, std::milli>(tool.started() - killed).count();
      fc.t_detect_ms = fc.detected ? tool_start_ms + number(r, "t_detect_ms") : faults::kNotApplicable;
      fc.mode = mode_name(static_cast<int>(number(r, "mode_end")));
      fc.hang = number(r, "health_gap_s") > 3.0;
      fc.operator_sees = "log \"map tiles: mapping writer pinned\", Health map_writer_changes +1";
      char note[256];
      std::snprintf(note, sizeof note,
                    "new writer pinned %.1f s after the kill (lease 3 s); mirrored tiles %g → %g",
                    fc.t_detect_ms * 1e-3, number(r, "mirrored_before"), number(r, "mirrored_after"));
      fc.note = note;
      EXPECT_TRUE(fc.detected) << "the restarted mapping never took over the mirror";
      EXPECT_LT(fc.t_detect_ms, 15000.0);
      EXPECT_FALSE(flag(r, "faulted"));
      EXPECT_FALSE(flag(r, "left_auto")) << "control left AUTO on a mapping restart";
      EXPECT_GE(number(r, "mirrored_after"), number(r, "mirrored_before"))
          << "the restart lost mirrored tiles";
      EXPECT_FALSE(fc.hang);
    } else {
      fc.note = line ? line->text : "fault_forge_map gave no result";
      ADD_FAILURE() << "map_takeover: " << fc.note;
    }
    faults::record(fc);
  }

  // SIGTERM ends dozer-control (within 5 s).
  const auto st = control.stop(milliseconds(5000));
  faults::FaultCase term;
  term.id = term_id;
  term.group = "DDS inputs";
  term.fault = "SIGTERM after the forged tiles and paths";
  term.detected = st.exited;
  term.mode = "-";
  term.map_lost = "none";
  term.hang = !st.exited;
  term.note = st.describe();
  faults::record(term);
  EXPECT_TRUE(st.exited && st.exit_code == 0)
      << "dozer-control did not end on SIGTERM: " << st.describe();
  sim.stop(milliseconds(3000));
  mapping.stop(milliseconds(3000));
  if (mapping2) mapping2->stop(milliseconds(3000));
  fs::remove_all(run);
}

TEST(ForgeMap, ForgedTilesAndPathsAreRejectedCountedAndNeverMoveTheBlade) {
  run_cases("forgemap", std::begin(kCases), std::end(kCases), "dds.sigterm_after_forgeries", true);
}

TEST(ForgeMap, TileFloodLeavesTheWaitSetFreeForADisengage) {
  run_cases("forgeflood", std::begin(kFlood), std::end(kFlood), "dds.sigterm_after_flood");
}

}  // namespace
}  // namespace dozer::itest
