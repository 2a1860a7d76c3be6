// The design surface through the real processes (issue 16, integration; docs/design.md): a
// LandXML 1.2 TIN this test writes itself (a level pad at z = −0.06 m in I, the pad of
// config/scenarios/design_pad_gentle.yaml as a TIN instead of a plane) goes to dozer-mapping as
// config/mapping.yaml `design.file`, in one private network namespace with dozer-control and
// dozer-sim driving design_pad_gentle in real time. Asserted: dozer-mapping loads and publishes
// it (rt/dozer/design/surface: 4 vertices, 2 faces, its source), dozer-control accepts it (its
// log and Health: received, none rejected, one change) and follows it in AUTO (ControlStatus:
// design_state not NONE, z_design the pad's −0.06 m, the edge's clearance not below −2 cm), and
// the cut/fill layer follows the map tiles (every rt/dozer/map/cutfill tile is a map tile of the
// same key and revision over the design). A malformed file stops dozer-mapping at start with
// the file, the line and the element in its message.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>

#include "dozer_itest.hpp"
#include "json.hpp"
#include "spy_json.hpp"

namespace dozer::itest {
namespace {

namespace fs = std::filesystem;
using std::chrono::milliseconds;

constexpr double kPadZ = -0.06;  // [m] in I
// The pad's extent in I [m]: x from -10 to 40, y from -6 to 6 (the scenario's terrain).
constexpr double kX0 = -10.0, kX1 = 40.0, kY0 = -6.0, kY1 = 6.0;

// LandXML 1.2, local coordinates (config/mapping.yaml `design.coordinates: local`, origin 0):
// point order northing easting elevation, so N = y and E = x of I.
std::string pad_landxml(const std::string& faces) {
  char pts[512];
  std::snprintf(pts, sizeof pts,
                "<P id=\"1\">%.1f %.1f %.3f</P><P id=\"2\">%.1f %.1f %.3f</P>"
                "<P id=\"3\">%.1f %.1f %.3f</P><P id=\"4\">%.1f %.1f %.3f</P>",
                kY0, kX0, kPadZ, kY0, kX1, kPadZ, kY1, kX1, kPadZ, kY1, kX0, kPadZ);
  return std::string("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
                     "<LandXML xmlns=\"http://www.landxml.org/schema/LandXML-1.2\" version=\"1.2\">\n"
                     "  <Units><Metric linearUnit=\"meter\"/></Units>\n"
                     "  <Surfaces>\n"
                     "    <Surface name=\"itest pad\">\n"
                     "      <Definition surfType=\"TIN\">\n"
                     "        <Pnts>") +
         pts + "</Pnts>\n        <Faces>" + faces +
         "</Faces>\n      </Definition>\n    </Surface>\n  </Surfaces>\n</LandXML>\n";
}

fs::path write_file(const fs::path& dir, const std::string& name, const std::string& text) {
  fs::create_directories(dir);
  const fs::path p = dir / name;
  std::ofstream(p) << text;
  return p;
}

// `design=<flow map>`: the one --set that gives dozer-mapping a design, as tests/demo/run-demo.sh
// does for a design scenario.
std::vector<std::string> design_set(const fs::path& file) {
  return {"--set", "design={\"file\":\"" + file.string() + "\"}"};
}

std::vector<JsonValue> run_echo(const NetNamespace& ns, const std::string& label, std::vector<std::string> argv,
                                int limit_s) {
  Process spy(label, std::move(argv), in_namespace(ns));
  const auto end = spy.wait_exit(milliseconds(limit_s * 1000));
  EXPECT_TRUE(end.has_value()) << label << " did not end";
  spy.wait_drained(milliseconds(1000));
  std::vector<JsonValue> out;
  for (auto& s : spy_samples(spy)) out.push_back(std::move(s.data));
  return out;
}

// (tile_ix, tile_iy) → the newest revision a spy saw.
std::map<std::pair<int, int>, double> newest_revisions(const std::vector<JsonValue>& tiles) {
  std::map<std::pair<int, int>, double> out;
  for (const auto& t : tiles) {
    const std::pair<int, int> key{static_cast<int>(number(t, "tile_ix")), static_cast<int>(number(t, "tile_iy"))};
    const double r = number(t, "revision");
    auto [it, fresh] = out.emplace(key, r);
    if (!fresh) it->second = std::max(it->second, r);
  }
  return out;
}

TEST(DesignOverDds, LandXmlFromDozerMappingReachesControlWhichFollowsItAndCutFillTwinsTheTiles) {
  NetNamespace ns("design");
  const fs::path dir = fs::temp_directory_path() / ("dozer_itest_design_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const fs::path xml = write_file(dir, "pad.xml", pad_landxml("<F>1 2 3</F><F>1 3 4</F>"));

  std::vector<std::string> mapping_args = design_set(xml);
  mapping_args.insert(mapping_args.end(), {"--set", "store.directory=off"});
  Process mapping("dozer-mapping", service_command(kMapping, mapping_args), in_namespace(ns));
  const auto loaded = mapping.wait_for_line(
      std::regex("design: 'itest pad' from .*pad\\.xml \\(4 vertices, 2 faces\\)"), milliseconds(10000));
  ASSERT_TRUE(loaded) << mapping.transcript();
  ASSERT_TRUE(mapping.wait_for_line(std::regex("started"), milliseconds(10000)));
  Process control("dozer-control", service_command(kControl), in_namespace(ns));
  ASSERT_TRUE(control.wait_for_line(std::regex("rt loop running"), milliseconds(10000)));
  ASSERT_TRUE(control.wait_for_line(std::regex("design surface 'itest pad' from .*pad\\.xml \\(4 vertices, 2 faces\\)"),
                                    milliseconds(10000)))
      << "dozer-control did not take the design dozer-mapping published\n"
      << control.transcript();

  // The published design: transient-local, so a late spy gets it.
  const auto designs = run_echo(ns, "design-spy", spy_echo("rt/dozer/design/surface", 8, 1, 16), 12);
  ASSERT_EQ(designs.size(), 1U);
  const JsonValue& d = designs.front();
  ASSERT_NE(d.find("vertices"), nullptr);
  EXPECT_EQ(d.find("vertices")->array.size(), 4U);
  EXPECT_EQ(d.find("faces")->array.size(), 2U);
  ASSERT_NE(d.find("source"), nullptr);
  EXPECT_NE(d.find("source")->string.find("pad.xml"), std::string::npos) << d.find("source")->string;

  // design_pad_gentle: 0.45 m/s after 1 s, the operator engages at 2 m (≈ 5.5 s); the test
  // stops the sim before the first pass ends (≈ 45 s). Plant thread SCHED_FIFO as in the other
  // real-time tests (integration_control_sim_test).
  Process sim("dozer-sim",
              {binary("dozer-sim"), "--config", source_path("config/sim.yaml"), "--scenario",
               source_path("config/scenarios/design_pad_gentle.yaml"), "--duration", "60", "--out",
               (dir / "sim").string(), "--set", "sim.realtime.fifo_priority=70", "--set",
               "sim.realtime.lock_memory=true"},
              in_namespace(ns));
  ASSERT_TRUE(control.wait_for_line(std::regex("mode STANDBY"), milliseconds(15000)))
      << "dozer-control did not localize on the sim's sensors";
  ASSERT_TRUE(sim.wait_for_line(std::regex("operator: engage at t="), milliseconds(20000)));
  ASSERT_TRUE(control.wait_for_line(std::regex("mode AUTO_(LOADING|CARRYING)"), milliseconds(5000)))
      << "no AUTO after the operator engaged";

  // In AUTO over the pad: 250 ControlStatus samples (5 s at 50 Hz) and dozer-control's Health.
  Process status_spy("status-spy", spy_echo("rt/dozer/control/status", 10, 250, 16), in_namespace(ns));
  Process health_spy("health-spy", spy_echo("rt/dozer/health", 5, 0, 16), in_namespace(ns));
  ASSERT_TRUE(status_spy.wait_exit(milliseconds(15000)).has_value());
  ASSERT_TRUE(health_spy.wait_exit(milliseconds(10000)).has_value());
  status_spy.wait_drained(milliseconds(1000));
  health_spy.wait_drained(milliseconds(1000));

  int in_auto = 0, following = 0;
  double clearance_min = 1e9, z_design_err = 0.0;
  std::map<std::string, int> modes;  // for the failure message: what the samples were
  for (const auto& s : spy_samples(status_spy)) {
    const int mode = static_cast<int>(number(s.data, "mode"));
    ++modes[std::string(mode_name(mode)) + " flags " + std::to_string(static_cast<long>(number(s.data, "fault_flags")))];
    if (!is_auto(mode)) continue;
    ++in_auto;
    if (number(s.data, "design_state") >= 1.0) ++following;
    const double zd = number(s.data, "z_design");
    z_design_err = std::max(z_design_err, std::isfinite(zd) ? std::fabs(zd - kPadZ) : 1e9);
    const double c = number(s.data, "design_clearance");
    if (std::isfinite(c)) clearance_min = std::min(clearance_min, c);
  }
  std::cout << "ControlStatus: " << in_auto << " samples in AUTO, " << following
            << " following the design; |z_design - pad| <= " << z_design_err << " m, lowest clearance "
            << clearance_min << " m\n";
  std::string seen;
  for (const auto& [m, n] : modes) seen += " " + m + ": " + std::to_string(n) + ";";
  ASSERT_GE(in_auto, 200) << "control left AUTO over the pad; samples:" << seen << "\n" << control.transcript();
  EXPECT_EQ(following, in_auto) << "design_state NONE with the edge over the design";
  EXPECT_LT(z_design_err, 0.005) << "z_design is not the pad's elevation under the edge";
  EXPECT_GE(clearance_min, -0.02) << "the edge went more than 2 cm below the design";

  bool control_health = false;
  for (const auto& s : spy_samples(health_spy)) {
    const JsonValue* svc = s.data.find("service");
    if (svc == nullptr || svc->string != "dozer-control") continue;
    control_health = true;
    EXPECT_GE(named(s.data, "counters", "designs_received"), 1.0);
    EXPECT_EQ(named(s.data, "counters", "designs_rejected"), 0.0);
    EXPECT_EQ(named(s.data, "counters", "design_changes"), 1.0);
    EXPECT_GT(named(s.data, "gauges", "design_nodes"), 0.0);
  }
  EXPECT_TRUE(control_health) << "no Health of dozer-control";

  // The pass stops; once the last changed tiles are out (0.5 s timer), late spies get the newest
  // sample of every tile on both topics (transient-local, one per tile).
  const auto sim_end = sim.stop(milliseconds(5000));
  EXPECT_TRUE(sim_end.exited && sim_end.exit_code == 0) << sim_end.describe();
  std::this_thread::sleep_for(milliseconds(2000));
  Process tiles_spy("tiles-spy", spy_echo("rt/dozer/map/tiles", 4, 0, 16), in_namespace(ns));
  Process cutfill_spy("cutfill-spy", spy_echo("rt/dozer/map/cutfill", 4, 0, 16), in_namespace(ns));
  ASSERT_TRUE(tiles_spy.wait_exit(milliseconds(10000)).has_value());
  ASSERT_TRUE(cutfill_spy.wait_exit(milliseconds(10000)).has_value());
  tiles_spy.wait_drained(milliseconds(1000));
  cutfill_spy.wait_drained(milliseconds(1000));
  std::vector<JsonValue> tiles, cutfill;
  for (auto& s : spy_samples(tiles_spy)) tiles.push_back(std::move(s.data));
  for (auto& s : spy_samples(cutfill_spy)) cutfill.push_back(std::move(s.data));
  const auto map_rev = newest_revisions(tiles);
  const auto cf_rev = newest_revisions(cutfill);
  std::cout << "map tiles " << map_rev.size() << ", cut/fill tiles " << cf_rev.size() << "\n";
  ASSERT_FALSE(cf_rev.empty()) << "no cut/fill tile with a design loaded";
  for (const auto& t : cutfill) {
    // Each cut/fill tile lies over the design (some of its cells inside the pad).
    const double x0 = number(t, "origin_x"), y0 = number(t, "origin_y");
    const double size = number(t, "resolution") * number(t, "cells_x");
    EXPECT_TRUE(x0 < kX1 && x0 + size > kX0 && y0 < kY1 && y0 + size > kY0)
        << "cut/fill tile at (" << x0 << ", " << y0 << ") outside the design";
  }
  for (const auto& [key, rev] : cf_rev) {
    const auto it = map_rev.find(key);
    ASSERT_NE(it, map_rev.end()) << "cut/fill tile (" << key.first << ", " << key.second << ") with no map tile";
    EXPECT_EQ(rev, it->second) << "cut/fill tile (" << key.first << ", " << key.second
                               << ") not at its map tile's revision";
  }
  fs::remove_all(dir);
}

TEST(DesignOverDds, AMalformedLandXmlStopsDozerMappingNamingTheFileLineAndElement) {
  NetNamespace ns("designbad");
  const fs::path dir = fs::temp_directory_path() / ("dozer_itest_design_bad_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  // Face 2 names point 9, which the surface does not have.
  const fs::path xml = write_file(dir, "broken.xml", pad_landxml("<F>1 2 3</F><F>1 3 9</F>"));
  std::vector<std::string> args = design_set(xml);
  args.insert(args.end(), {"--set", "store.directory=off"});
  Process mapping("dozer-mapping", service_command(kMapping, args), in_namespace(ns));
  const auto end = mapping.wait_exit(milliseconds(10000));
  ASSERT_TRUE(end.has_value()) << "dozer-mapping kept running with a malformed design";
  mapping.wait_drained(milliseconds(1000));
  EXPECT_TRUE(end->exited && end->exit_code != 0) << end->describe();
  const std::string err = mapping.text();
  std::cout << err << "\n";
  EXPECT_NE(err.find("broken.xml:8: <F>: face index 9 names no <P id> of this surface"), std::string::npos) << err;
  EXPECT_NE(err.find("design.file"), std::string::npos) << err;
  EXPECT_EQ(err.find("started"), std::string::npos) << "dozer-mapping started with a malformed design";
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dozer::itest
