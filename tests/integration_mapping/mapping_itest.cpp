// dozer-mapping over DDS with the simulator's plant and lidar (itest_mapping_feeder, until
// dozer-sim exists): tiles and a nominal path at their rates, a late-started dozer-spy gets
// the whole map, and after kill -9 a restarted dozer-mapping has the map back from its store.
#include <gtest/gtest.h>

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

// Tile keys in a dozer-spy echo transcript of rt/dozer/map/tiles.
Keys tile_keys(const Process& spy, int* samples = nullptr) {
  Keys keys;
  int n = 0;
  for (const auto& line : spy.lines()) {
    if (line.stream != Stream::kStdout || line.text.empty()) continue;
    const auto v = parse_json(line.text);
    if (!v) continue;
    const JsonValue* s = v->find("data") != nullptr ? v->find("data") : &*v;
    const JsonValue* ix = s->find("tile_ix");
    const JsonValue* iy = s->find("tile_iy");
    if (ix == nullptr || iy == nullptr) continue;
    keys.insert({static_cast<int>(ix->number), static_cast<int>(iy->number)});
    ++n;
  }
  if (samples != nullptr) *samples = n;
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

std::vector<std::string> echo(const std::string& topic, int timeout_s, int count = 0) {
  std::vector<std::string> argv{binary("dozer-spy"), "echo", topic, "--timeout", std::to_string(timeout_s),
                                "--max-inline-bytes", "16"};
  if (count > 0) {
    argv.push_back("--count");
    argv.push_back(std::to_string(count));
  }
  return argv;
}

TEST(MappingOverDds, TilesPathLateJoinerAndRestartFromTheStore) {
  NetNamespace ns("map");
  const fs::path store = fs::temp_directory_path() / ("dozer_itest_map_" + std::to_string(::getpid()));
  fs::remove_all(store);
  const std::vector<std::string> args{"--set", "store.directory=" + store.string(), "--set", "store.period=1.0"};
  auto mapping = std::make_unique<Process>("mapping", service_command(kMapping, args), in_namespace(ns));
  ASSERT_TRUE(mapping->wait_for_line(std::regex("started"), milliseconds(5000)));
  Process feeder("feeder", {binary("itest_mapping_feeder"), "--seconds", "12"}, in_namespace(ns));
  // From parked, the ground just ahead of the blade is hidden by it; after ~6 s of driving the
  // whole 8 m ahead has been seen (MappingPipeline.TilesPathAndRestartFromTheStore).
  std::this_thread::sleep_for(milliseconds(7000));

  // Paths at 1 Hz: 4 samples (the first may be the transient-local one) within ~4 s.
  Process path_spy("path-spy", echo("rt/dozer/reference/nominal_path", 10, 4), in_namespace(ns));
  const auto ps = path_spy.wait_exit(milliseconds(15000));
  ASSERT_TRUE(ps.has_value());
  EXPECT_TRUE(ps->exited && ps->exit_code == 0) << ps->describe();
  path_spy.wait_drained(milliseconds(1000));
  std::vector<Clock::time_point> arrivals;
  bool any_valid = false;
  for (const auto& line : path_spy.lines()) {
    if (line.stream != Stream::kStdout) continue;
    const auto v = parse_json(line.text);
    if (!v) continue;
    arrivals.push_back(line.arrived);
    const JsonValue* s = v->find("data") != nullptr ? v->find("data") : &*v;
    const JsonValue* valid = s->find("valid");
    any_valid = any_valid || (valid != nullptr && valid->boolean);
  }
  ASSERT_EQ(arrivals.size(), 4U);
  const double period = seconds(arrivals[3] - arrivals[1]) / 2.0;
  std::cout << "nominal path period " << period << " s\n";
  EXPECT_NEAR(period, 1.0, 0.25);
  EXPECT_TRUE(any_valid) << "no valid path while driving over mapped ground";
  // Tiles at their rate while driving: each tile revision is one publication of a change.
  Process tile_spy("tile-spy", echo("rt/dozer/map/tiles", 2), in_namespace(ns));
  tile_spy.wait_exit(milliseconds(6000));
  tile_spy.wait_drained(milliseconds(1000));
  int tile_samples = 0;
  tile_keys(tile_spy, &tile_samples);
  std::cout << "tiles in 2 s while driving: " << tile_samples << " samples\n";
  EXPECT_GE(tile_samples, 4) << "changed tiles every 0.5 s";

  ASSERT_TRUE(feeder.wait_exit(milliseconds(15000)).has_value());
  std::this_thread::sleep_for(milliseconds(1500));  // last tiles published and stored

  // A late joiner gets the whole map (transient-local, keep last 1 per tile).
  Process late("late-spy", echo("rt/dozer/map/tiles", 3), in_namespace(ns));
  late.wait_exit(milliseconds(8000));
  late.wait_drained(milliseconds(1000));
  int samples = 0;
  const Keys seen = tile_keys(late, &samples);
  const Keys stored = store_keys(store);
  std::cout << "late joiner: " << samples << " tile samples, " << seen.size() << " tiles; store " << stored.size()
            << " tiles\n";
  ASSERT_FALSE(seen.empty());
  EXPECT_EQ(seen, stored);

  // kill -9, restart: the map is back from the store and offered to readers again.
  mapping->kill_hard();
  mapping.reset();
  Process again("mapping-2", service_command(kMapping, args), in_namespace(ns));
  const auto reloaded = again.wait_for_line(std::regex("map store: .* \\(([0-9]+) tiles reloaded, 0 rejected\\)"),
                                            milliseconds(5000));
  ASSERT_TRUE(reloaded.has_value());
  std::smatch m;
  ASSERT_TRUE(std::regex_search(reloaded->text, m, std::regex("\\(([0-9]+) tiles reloaded")));
  EXPECT_EQ(std::stoul(m[1].str()), stored.size());
  Process after("spy-after", echo("rt/dozer/map/tiles", 3), in_namespace(ns));
  after.wait_exit(milliseconds(8000));
  after.wait_drained(milliseconds(1000));
  EXPECT_EQ(tile_keys(after), stored);
  const auto st = again.stop(milliseconds(1000));
  EXPECT_TRUE(st.exited && st.exit_code == 0) << st.describe();
  fs::remove_all(store);
}

}  // namespace
}  // namespace dozer::itest
