// Map tiles evicted far from the machine leave the DDS history (dozer issue 4): the mapping
// pipeline's published set and TilePublisher (services/mapping/app) against real Fast DDS
// participants on the loopback profile, with a tiles writer and reader that hold only 8
// instances (tiles_small.xml). The machine drives past 30 tiles, so every write after the 8th
// distinct tile fails unless evicted tiles are unregistered, and the reader stops receiving new
// tiles unless the unregistrations it takes free its instances.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <filesystem>
#include <map>
#include <string>
#include <thread>

#include "dozer/dds/endpoint.hpp"
#include "dozer/dds/participant.hpp"
#include "dozer/dds/profile.hpp"
#include "dozer/dds/test_support.hpp"
#include "dozer/mapping/file_store.hpp"
#include "dozer/mapping/pipeline.hpp"
#include "dozer/mapping/service.hpp"
#include "dozer_msgs/msg/MapTilePubSubTypes.h"

namespace dozer::mapping {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using TileReader = dds::Reader<dozer_msgs::msg::MapTilePubSubType>;

const std::string kLoopback = std::string(DOZER_SOURCE_DIR) + "/deploy/fastdds/loopback.xml";
const std::string kSmall = std::string(DOZER_SOURCE_DIR) + "/tests/integration_mapping/tiles_small.xml";
// A topic of its own, so parallel DDS tests on the same domain never see these tiles.
const std::string kTopic = "rt/dozer/test/tile_eviction";
[[maybe_unused]] constexpr int kInstances = 8;  // max_instances of map_tiles_small (named in comments)
constexpr int kDistinct = 30;   // distinct tiles driven past, > kInstances
constexpr double kRes = 0.2;    // [m/cell]
constexpr double kTile = kTileCells * kRes;  // [m] 12.8

using dds::testing::test_domain;
using dds::testing::wait_until;
dds::ParticipantOptions options(const std::string& name) { return dds::testing::loopback_options(name, kLoopback); }

// Evicted beyond 20 m: with the machine at a tile's centre only that tile and its neighbour
// behind (12.8 m) stay resident.
MappingParams params() {
  MappingParams p;
  p.grid.resolution = kRes;
  p.grid.evict_distance = 20.0;
  return p;
}

// The machine at the centre of tile (tx, 0) [m] in I.
Position centre(int tx) { return Position((tx + 0.5) * kTile, 0.5 * kTile); }

// One observation z [m] at map time t [s] in the middle cell of tile (tx, 0), as the integrator
// makes it (tile_for_update loads the tile from the store when it was evicted).
void observe(MappingPipeline& p, int tx, float z, float t) {
  Tile* tile = p.map().tile_for_update(TileKey{tx, 0});
  ASSERT_NE(tile, nullptr);
  Cell& cell = tile->cells[static_cast<std::size_t>(offset_in_tile(CellIndex{tx * kTileCells + 32, 32}))];
  ElevationMap::fuse(cell, z, 1e-4F, t, p.map().forget());
  ElevationMap::mark_dirty(*tile, t);
}

// Newest revision per tile key seen by a reader (valid samples only; take() consumes and skips
// the unregistration notifications, exactly as dozer-control's map mirror feed does).
struct Seen {
  std::map<TileKey, std::uint64_t> revision;
  std::size_t samples = 0;
  void drain(TileReader& r) {
    dozer_msgs::msg::MapTile m;
    while (r.take(m)) {
      revision[TileKey{m.tile_ix(), m.tile_iy()}] = m.revision();
      ++samples;
    }
  }
};

// The pipeline's resident tiles with their revisions: what a late joiner must get.
std::map<TileKey, std::uint64_t> resident(const MappingPipeline& p) {
  std::map<TileKey, std::uint64_t> r;
  p.map().for_each_tile([&](const Tile& t) { r[t.key] = t.revision; });
  return r;
}

// A reader joining now gets exactly `expected` (waits for it, then 0.3 s more for extras).
void expect_late_joiner_gets(dds::Participant& part, const std::map<TileKey, std::uint64_t>& expected) {
  TileReader late(part, kTopic, "map_tiles");
  Seen seen;
  EXPECT_TRUE(wait_until(
      [&] {
        seen.drain(late);
        return seen.revision.size() >= expected.size();
      },
      5000ms))
      << "late joiner got " << seen.revision.size() << " of " << expected.size() << " tiles";
  std::this_thread::sleep_for(300ms);
  seen.drain(late);
  EXPECT_EQ(seen.revision, expected);
  EXPECT_EQ(seen.samples, expected.size()) << "one sample per in-memory tile, nothing evicted";
}

// Loads the 8-instance profiles once the participant exists (the writer and reader use them).
dds::Participant& with_small_profiles(dds::Participant& p) {
  dds::load_profiles(kSmall);
  return p;
}

// dozer-mapping's side: store, pipeline and the tiles writer with TilePublisher.
struct MappingRig {
  explicit MappingRig(const fs::path& dir)
      : store(dir, kRes),
        pipeline(params(), FilterBackend::kFast, &store),
        mapping(options("tile_eviction_mapping")),
        writer(with_small_profiles(mapping), kTopic, "map_tiles_small"),
        publisher(writer) {
    pipeline.start(1000.0);
  }
  FileTileStore store;
  MappingPipeline pipeline;
  dds::Participant mapping;
  TilePublisher::Writer writer;
  TilePublisher publisher;
};

// And a reader on dozer-control's side, matched before the test goes on.
struct LiveRig : MappingRig {
  explicit LiveRig(const fs::path& dir)
      : MappingRig(dir), control(options("tile_eviction_control")), reader(control, kTopic, "map_tiles_small") {}
  bool matched() { return wait_until([&] { return writer.matched() == 1; }, 5000ms); }
  dds::Participant control;
  TileReader reader;
};

class TileEviction : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("dozer_tile_eviction_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(TileEviction, WriterWithoutReadersKeepsOnlyTheResidentTiles) {
  MappingRig rig(dir_);
  MappingPipeline& pipeline = rig.pipeline;
  TilePublisher& publisher = rig.publisher;
  for (int k = 0; k < kDistinct; ++k) {
    observe(pipeline, k, 1.0F + 0.01F * static_cast<float>(k), static_cast<float>(k));
    pipeline.map().evict_far(centre(k));
    ASSERT_EQ(publisher.publish(pipeline, {}), 1U) << "tile " << k << " not written";
  }
  const TilePublishCounts& c = publisher.counts();
  EXPECT_EQ(c.write_failed, 0U);
  EXPECT_EQ(c.written, static_cast<std::uint64_t>(kDistinct));
  EXPECT_EQ(c.unregistered, static_cast<std::uint64_t>(kDistinct - 2));  // all but tiles 28, 29
  EXPECT_EQ(c.unregister_failed, 0U);
  EXPECT_EQ(pipeline.published_tiles(), 2U);
  const auto expected = resident(pipeline);
  ASSERT_EQ(expected.size(), 2U);
  ASSERT_TRUE(expected.contains(TileKey{kDistinct - 1, 0}));
  // The evicted tiles are in the store, not in the DDS history.
  EXPECT_EQ(rig.store.keys().size(), static_cast<std::size_t>(kDistinct - 2));
  dds::Participant control(options("tile_eviction_control"));
  expect_late_joiner_gets(control, expected);
}

TEST_F(TileEviction, LiveReaderFollowsAndAReturningTileContinuesItsRevision) {
  LiveRig rig(dir_);
  ASSERT_TRUE(rig.matched());
  MappingPipeline& pipeline = rig.pipeline;
  TilePublisher& publisher = rig.publisher;
  TileReader& live = rig.reader;
  Seen seen;
  for (int k = 0; k < kDistinct; ++k) {
    observe(pipeline, k, 1.0F, static_cast<float>(k));
    pipeline.map().evict_far(centre(k));
    ASSERT_EQ(publisher.publish(pipeline, {}), 1U) << "tile " << k << " not written";
    ASSERT_TRUE(wait_until(
        [&] {
          seen.drain(live);
          return seen.revision.contains(TileKey{k, 0});
        },
        5000ms))
        << "tile " << k << " never reached the reader (its instances are full?)";
  }
  EXPECT_EQ(seen.revision.size(), static_cast<std::size_t>(kDistinct));
  EXPECT_EQ(seen.revision.at(TileKey{0, 0}), 1U);
  // The reader let go of the far tiles' instances once it took their unregistrations.
  dozer_msgs::msg::MapTile far;
  far.tile_ix(0);
  far.tile_iy(0);
  EXPECT_TRUE(wait_until(
      [&] {
        seen.drain(live);
        return live.get().lookup_instance(&far) == eprosima::fastdds::dds::HANDLE_NIL;
      },
      2000ms));

  // The machine comes back: tiles 1 and 0 are reloaded from the store, changed and published
  // again as fresh instances, their revisions continuing; the far end is unregistered.
  observe(pipeline, 1, 1.5F, 40.0F);
  observe(pipeline, 0, 1.5F, 41.0F);
  pipeline.map().evict_far(centre(0));
  ASSERT_EQ(publisher.publish(pipeline, {}), 2U);
  EXPECT_EQ(publisher.counts().write_failed, 0U);
  EXPECT_EQ(publisher.counts().unregistered, static_cast<std::uint64_t>(kDistinct));
  const auto expected = resident(pipeline);
  ASSERT_EQ(expected.size(), 2U);
  EXPECT_EQ(expected.at(TileKey{0, 0}), 2U);  // revision 1 before the eviction
  EXPECT_TRUE(wait_until(
      [&] {
        seen.drain(live);
        return seen.revision.at(TileKey{0, 0}) == 2U && seen.revision.at(TileKey{1, 0}) == 2U;
      },
      5000ms));
  expect_late_joiner_gets(rig.control, expected);
}

// The reader learns that the writer let go of the tile (NOT_ALIVE_NO_WRITERS), not that the
// tile was deleted (NOT_ALIVE_DISPOSED): it still exists, in the mapping store.
TEST_F(TileEviction, EvictedTileIsUnregisteredNotDisposed) {
  LiveRig rig(dir_);
  ASSERT_TRUE(rig.matched());
  MappingPipeline& pipeline = rig.pipeline;
  TilePublisher& publisher = rig.publisher;
  TileReader& reader = rig.reader;
  int valid = 0;
  bool invalid = false;
  eprosima::fastdds::dds::SampleInfo info;
  dozer_msgs::msg::MapTile m;
  auto take_all = [&] {
    while (!invalid && reader.get().take_next_sample(&m, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) {
        ++valid;
      } else {
        invalid = true;
      }
    }
  };
  observe(pipeline, 0, 1.0F, 0.0F);
  ASSERT_EQ(publisher.publish(pipeline, {}), 1U);
  ASSERT_TRUE(wait_until([&] { take_all(); return valid == 1; }, 5000ms)) << "the tile never arrived";
  pipeline.map().evict_far(centre(10));
  EXPECT_EQ(publisher.publish(pipeline, {}), 0U);
  EXPECT_EQ(publisher.counts().unregistered, 1U);
  const bool notified = wait_until([&] { take_all(); return invalid; }, 5000ms);
  ASSERT_TRUE(notified) << "no unregistration reached the reader";
  EXPECT_EQ(valid, 1);
  EXPECT_EQ(info.instance_state, eprosima::fastdds::dds::NOT_ALIVE_NO_WRITERS_INSTANCE_STATE);
}

// Without DDS: a tile changed after its last publication and evicted and reloaded before the
// next cycle is still on the wire with the older revision; take_tiles offers the newer one and
// take_evicted has nothing for it.
TEST(TilePublishedSet, TileReloadedBeforeTheNextCycleIsOfferedWithItsNewerRevision) {
  const fs::path dir = fs::temp_directory_path() / ("dozer_tile_published_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  {
    FileTileStore store(dir, kRes);
    MappingPipeline pipeline(params(), FilterBackend::kFast, &store);
    pipeline.start(1000.0);
    std::vector<dozer_msgs::msg::MapTile> out;
    std::vector<TileKey> evicted;
    observe(pipeline, 0, 1.0F, 0.0F);
    ASSERT_EQ(pipeline.take_tiles(out), 1U);
    EXPECT_EQ(out.back().revision(), 1U);
    observe(pipeline, 0, 1.2F, 1.0F);            // revision 2, not yet published
    pipeline.map().evict_far(centre(10));        // to the store with revision 2
    ASSERT_EQ(pipeline.map().resident_tiles(), 0U);
    ASSERT_NE(pipeline.map().tile_for_update(TileKey{0, 0}), nullptr);  // back, not dirty
    EXPECT_EQ(pipeline.take_evicted(evicted), 0U);
    out.clear();
    ASSERT_EQ(pipeline.take_tiles(out), 1U);
    EXPECT_EQ(out.back().revision(), 2U);
    EXPECT_EQ(pipeline.take_tiles(out), 0U) << "nothing new since";
    // A refused write is offered again, with the same revision.
    pipeline.publish_failed(TileKey{0, 0});
    out.clear();
    ASSERT_EQ(pipeline.take_tiles(out), 1U);
    EXPECT_EQ(out.back().revision(), 2U);
    // Evicted for good: reported once, then the published set is empty.
    pipeline.map().evict_far(centre(10));
    EXPECT_EQ(pipeline.take_evicted(evicted), 1U);
    ASSERT_EQ(evicted.size(), 1U);
    EXPECT_EQ(evicted[0], (TileKey{0, 0}));
    EXPECT_EQ(pipeline.take_evicted(evicted), 0U);
    EXPECT_EQ(pipeline.published_tiles(), 0U);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dozer::mapping
