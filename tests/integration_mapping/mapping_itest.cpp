// The real system over DDS in one private network namespace (issue 4, integration): dozer-sim
// drives the `gentle` pass in real time, dozer-control localizes from the sim's CAN and NMEA
// and publishes VehicleState (as on the machine: the sim publishes no pose), dozer-mapping maps
// the sim's lidar frames with that pose. Asserted: nominal paths at 1 Hz (one valid while
// driving over mapped ground), changed tiles every 0.5 s, a late-started dozer-spy gets the
// whole current map (transient-local), and after kill -9 a restarted dozer-mapping has the map
// back from its store and offers it again.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <set>
#include <thread>

#include "dozer_itest.hpp"
#include "json.hpp"

namespace dozer::itest {
namespace {

using std::chrono::milliseconds;
namespace fs = std::filesystem;

using Keys = std::set<std::pair<int, int>>;

struct Sample {
  double stamp_s;  // the writer's source timestamp (_stamp_ns)
  JsonValue data;
};

// Every JSON sample on a dozer-spy echo's stdout.
std::vector<Sample> samples(const Process& spy) {
  std::vector<Sample> out;
  for (const auto& line : spy.lines()) {
    if (line.stream != Stream::kStdout || line.text.empty()) continue;
    const auto v = parse_json(line.text);
    if (!v || v->find("data") == nullptr) continue;
    const JsonValue* st = v->find("_stamp_ns");
    out.push_back({st == nullptr ? 0.0 : st->number * 1e-9, *v->find("data")});
  }
  return out;
}

Keys tile_keys(const std::vector<Sample>& s) {
  Keys keys;
  for (const auto& x : s) {
    const JsonValue* ix = x.data.find("tile_ix");
    const JsonValue* iy = x.data.find("tile_iy");
    if (ix != nullptr && iy != nullptr) keys.insert({static_cast<int>(ix->number), static_cast<int>(iy->number)});
  }
  return keys;
}

Keys store_keys(const fs::path& dir) {
  Keys keys;
  for (const auto& e : fs::directory_iterator(dir)) {
    int tx = 0, ty = 0;
    if (std::sscanf(e.path().filename().c_str(), "tile_%d_%d.dzt", &tx, &ty) == 2 &&
        e.path().extension() == ".dzt") {
      keys.insert({tx, ty});
    }
  }
  return keys;
}

// Runs a dozer-spy echo to its end and returns its samples.
std::vector<Sample> run_echo(const NetNamespace& ns, const std::string& label, std::vector<std::string> argv,
                             int limit_s) {
  Process spy(label, std::move(argv), in_namespace(ns));
  const auto end = spy.wait_exit(milliseconds(limit_s * 1000));
  EXPECT_TRUE(end.has_value()) << label << " did not end";
  EXPECT_TRUE(end && end->exited && end->exit_code == 0) << label << ": " << (end ? end->describe() : "running");
  spy.wait_drained(milliseconds(1000));
  return samples(spy);
}

// Publication instants: source stamps closer than 0.1 s are one batch of the tile timer.
std::vector<double> batches(std::vector<Sample> s) {
  std::vector<double> t;
  for (const auto& x : s) t.push_back(x.stamp_s);
  std::sort(t.begin(), t.end());
  std::vector<double> out;
  for (double v : t) {
    if (out.empty() || v - out.back() > 0.1) out.push_back(v);
  }
  return out;
}

TEST(MappingOverDds, SimControlMappingTilesPathLateJoinerAndRestartFromTheStore) {
  NetNamespace ns("map");
  const fs::path store = fs::temp_directory_path() / ("dozer_itest_map_" + std::to_string(::getpid()));
  fs::remove_all(store);
  const std::vector<std::string> args{"--set", "store.directory=" + store.string(), "--set", "store.period=1.0"};
  auto mapping = std::make_unique<Process>("dozer-mapping", service_command(kMapping, args), in_namespace(ns));
  ASSERT_TRUE(mapping->wait_for_line(std::regex("started"), milliseconds(10000)));
  Process control("dozer-control", service_command(kControl), in_namespace(ns));
  ASSERT_TRUE(control.wait_for_line(std::regex("rt loop running"), milliseconds(10000)));
  // gentle: drives at 0.45 m/s after 1 s, the operator engages at 2 m (≈ 6 s). --duration only
  // bounds the run; the test stops the sim. Its plant thread runs SCHED_FIFO like the machine's
  // hardware keeps its time (integration_control_sim_test).
  Process sim("dozer-sim",
              {binary("dozer-sim"), "--config", source_path("config/sim.yaml"), "--scenario",
               source_path("config/scenarios/gentle.yaml"), "--duration", "45", "--set",
               "sim.realtime.fifo_priority=70", "--set", "sim.realtime.lock_memory=true"},
              in_namespace(ns));
  ASSERT_TRUE(control.wait_for_line(std::regex("mode STANDBY"), milliseconds(15000)))
      << "dozer-control did not localize on the sim's sensors";
  ASSERT_TRUE(sim.wait_for_line(std::regex("operator: engage at t="), milliseconds(20000)))
      << "the scenario's operator did not engage";

  // Paths at 1 Hz: 10 samples (the first may be the transient-local one). At the engage the
  // ground just ahead of the blade has a gap of ≈ 3 m not yet observed (the blade hid it while
  // parked); it closes as the machine drives, so a valid path follows within a few seconds.
  const auto paths = run_echo(ns, "path-spy", spy_echo("rt/dozer/reference/nominal_path", 20, 10, 16), 30);
  ASSERT_EQ(paths.size(), 10U);
  bool any_valid = false;
  for (const auto& p : paths) {
    const JsonValue* valid = p.data.find("valid");
    any_valid = any_valid || (valid != nullptr && valid->boolean);
    const JsonValue* why = p.data.find("invalid_reason");
    const JsonValue* conf = p.data.find("confidence");
    std::cout << "path: valid " << (valid != nullptr && valid->boolean) << " confidence "
              << (conf != nullptr ? conf->number : -1.0) << (why != nullptr && !why->string.empty() ? " (" + why->string + ")" : "")
              << "\n";
  }
  const double period = (paths[9].stamp_s - paths[1].stamp_s) / 8.0;
  std::cout << "nominal path period " << period << " s (source stamps)\n";
  EXPECT_NEAR(period, 1.0, 0.15);
  EXPECT_TRUE(any_valid) << "no valid path while driving over mapped ground";

  // Changed tiles every 0.5 s while driving, seen two ways over the same 6 s: dozer-mapping's
  // own Health (tiles_sent against uptime) and a spy's publication batches (the first batch is
  // the transient-local history it gets on joining; source stamps 0.5 s apart after that).
  Process tile_spy("tile-spy", spy_echo("rt/dozer/map/tiles", 6, 0, 16), in_namespace(ns));
  Process health_spy("health-spy", spy_echo("rt/dozer/health", 6, 0, 16), in_namespace(ns));
  ASSERT_TRUE(tile_spy.wait_exit(milliseconds(15000)).has_value());
  ASSERT_TRUE(health_spy.wait_exit(milliseconds(15000)).has_value());
  tile_spy.wait_drained(milliseconds(1000));
  health_spy.wait_drained(milliseconds(1000));
  const auto tiles = samples(tile_spy);
  std::vector<std::pair<double, double>> sent;  // (uptime_s, tiles_sent) of dozer-mapping
  for (const auto& h : samples(health_spy)) {
    const JsonValue* svc = h.data.find("service");
    if (svc == nullptr || svc->string != "dozer-mapping") continue;
    for (const auto& c : h.data.find("counters")->array) {
      if (c.find("name")->string == "tiles_sent") sent.emplace_back(h.data.find("uptime_s")->number, c.find("value")->number);
    }
  }
  ASSERT_GE(sent.size(), 4U) << "dozer-mapping's Health not received";
  const double tiles_per_s = (sent.back().second - sent.front().second) / (sent.back().first - sent.front().first);
  std::cout << "dozer-mapping tiles_sent: " << tiles_per_s << " tiles/s over "
            << sent.back().first - sent.front().first << " s\n";
  EXPECT_GT(tiles_per_s, 2.0) << "changed tiles published every 0.5 s while driving";
  const auto b = batches(tiles);
  std::cout << "tile spy: " << tiles.size() << " samples in " << b.size() << " batches\n";
  // ≈ 12 batches in 6 s; ≥ 6 leaves the spy's start-up (type lookup) under load. A reader that
  // stalls after its first samples (the spy's instance-limit stall, docs/spy.md) sees 3.
  ASSERT_GE(b.size(), 6U) << "changed tiles every 0.5 s, a late reader keeps receiving them";
  for (std::size_t k = 2; k < b.size(); ++k) {
    EXPECT_NEAR(b[k] - b[k - 1], 0.5, 0.15) << "tile batches " << k - 1 << " and " << k;
  }

  // The pass ends (SIGTERM: a clean stop); no lidar, so no more changes.
  const auto sim_end = sim.stop(milliseconds(5000));
  EXPECT_TRUE(sim_end.exited && sim_end.exit_code == 0) << sim_end.describe();
  std::cout << "dozer-sim stopped " << seconds(sim_end.when - sim.started()) << " s after start\n";
  // The last changed tiles are published within 0.5 s and stored within store.period (1 s):
  // wait until the store has not changed for 1.5 s (bounded by 10 s).
  Keys stored = store_keys(store);
  {
    auto stable_since = Clock::now();
    const auto limit = Clock::now() + milliseconds(10000);
    while (Clock::now() - stable_since < milliseconds(1500) && Clock::now() < limit) {
      std::this_thread::sleep_for(milliseconds(100));
      const Keys now = store_keys(store);
      if (now != stored) {
        stored = now;
        stable_since = Clock::now();
      }
    }
  }

  // A late joiner gets the whole map (transient-local, keep last 1 per tile).
  const auto late = run_echo(ns, "late-spy", spy_echo("rt/dozer/map/tiles", 3, 0, 16), 10);
  const Keys seen = tile_keys(late);
  std::cout << "late joiner: " << late.size() << " tile samples, " << seen.size() << " tiles; store "
            << stored.size() << " tiles\n";
  ASSERT_FALSE(seen.empty());
  EXPECT_EQ(seen, stored);
  for (const auto& k : tile_keys(tiles)) EXPECT_TRUE(seen.count(k) == 1) << "tile " << k.first << "," << k.second;

  // kill -9, restart: the map is back from the store and offered to readers again.
  mapping->kill_hard();
  mapping.reset();
  Process again("dozer-mapping-2", service_command(kMapping, args), in_namespace(ns));
  const auto reloaded = again.wait_for_line(std::regex("map store: .* \\(([0-9]+) tiles reloaded, 0 rejected\\)"),
                                            milliseconds(10000));
  ASSERT_TRUE(reloaded.has_value());
  std::smatch m;
  ASSERT_TRUE(std::regex_search(reloaded->text, m, std::regex("\\(([0-9]+) tiles reloaded")));
  EXPECT_EQ(std::stoul(m[1].str()), stored.size());
  EXPECT_EQ(tile_keys(run_echo(ns, "spy-after", spy_echo("rt/dozer/map/tiles", 3, 0, 16), 10)), stored);
  const auto st = again.stop(milliseconds(3000));
  EXPECT_TRUE(st.exited && st.exit_code == 0) << st.describe();
  const auto cst = control.stop(milliseconds(3000));
  EXPECT_TRUE(cst.exited && cst.exit_code == 0) << cst.describe();
  fs::remove_all(store);
}

}  // namespace
}  // namespace dozer::itest
