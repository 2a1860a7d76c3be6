// The cut/fill layer of dozer-mapping (issue 16 item 3, docs/design.md "Cut/fill"): with a
// design loaded, every map tile the service's TilePublisher writes on rt/dozer/map/tiles goes out
// as its cut/fill twin (z = map − design) on rt/dozer/map/cutfill, the same MapTile type, key and
// revision. Real Fast DDS participants on the loopback profile in this process, on a DDS domain
// this process holds alone (dds::testing::test_domain), so the real topic names can be used.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <map>
#include <string>
#include <thread>

#include "dozer/dds/endpoint.hpp"
#include "dozer/dds/participant.hpp"
#include "dozer/dds/test_support.hpp"
#include "dozer/design/grid.hpp"
#include "dozer/design/tin.hpp"
#include "dozer/mapping/pipeline.hpp"
#include "dozer/mapping/service.hpp"
#include "dozer/maptile/msg.hpp"
#include "dozer_msgs/msg/MapTilePubSubTypes.h"

namespace dozer::mapping {
namespace {

using namespace std::chrono_literals;
using TileReader = dds::Reader<dozer_msgs::msg::MapTilePubSubType>;
using dds::testing::wait_until;

const std::string kLoopback = std::string(DOZER_SOURCE_DIR) + "/deploy/fastdds/loopback.xml";
constexpr double kRes = 0.2;  // [m/cell]
constexpr double kTile = kTileCells * kRes;  // [m] 12.8

dds::ParticipantOptions options(const std::string& name) {
  return dds::testing::loopback_options(name, kLoopback);
}

// A 2 % slope along x over x, y in [0, 10] m: z = 1.0 + 0.02·x. It covers part of tile (0, 0)
// only; tile (1, 0) (x from 12.8 m) lies outside it.
design::DesignGrid slope_design() {
  design::Tin tin;
  tin.name = "slope";
  tin.p_I = {{0.0, 0.0, 1.0}, {10.0, 0.0, 1.2}, {10.0, 10.0, 1.2}, {0.0, 10.0, 1.0}};
  tin.faces = {{0, 1, 2}, {0, 2, 3}};
  design::DesignGrid g;
  g.build(tin, design::GridParams{0.25, 1U << 20}, design::content_id(tin));
  return g;
}

// One observation z [m] at map time t [s] into the cell whose centre is nearest (x, y).
void observe(MappingPipeline& p, double x, double y, float z, float t) {
  const CellIndex c = index_of(Position(x, y), kRes);
  Tile* tile = p.map().tile_for_update(tile_of(c));
  ASSERT_NE(tile, nullptr);
  Cell& cell = tile->cells[static_cast<std::size_t>(offset_in_tile(c))];
  ElevationMap::fuse(cell, z, 1e-4F, t, p.map().forget());
  ElevationMap::mark_dirty(*tile, t);
}

// The layer value of the cell nearest (x, y) in a decoded tile [m] (NaN: empty).
float at(const maptile::TileLayers& l, const dozer_msgs::msg::MapTile& m, double x, double y) {
  const auto ix = static_cast<std::size_t>(std::floor((x - m.origin_x()) / kRes));
  const auto iy = static_cast<std::size_t>(std::floor((y - m.origin_y()) / kRes));
  return l.z[iy * l.cells_x + ix];
}

struct Seen {
  std::map<TileKey, dozer_msgs::msg::MapTile> tiles;
  void drain(TileReader& r) {
    dozer_msgs::msg::MapTile m;
    while (r.take(m)) tiles[TileKey{m.tile_ix(), m.tile_iy()}] = m;
  }
};

struct Rig {
  Rig()
      : pipeline(params(), FilterBackend::kFast),
        design(slope_design()),
        mapping(options("cut_fill_mapping")),
        tiles(mapping, "rt/dozer/map/tiles", "map_tiles"),
        cut_fill(mapping, "rt/dozer/map/cutfill", "map_tiles"),
        publisher(tiles),
        control(options("cut_fill_control")),
        tiles_in(control, "rt/dozer/map/tiles", "map_tiles"),
        cut_fill_in(control, "rt/dozer/map/cutfill", "map_tiles") {
    pipeline.start(1000.0);
    publisher.set_cut_fill(&cut_fill, &design);
  }
  static MappingParams params() {
    MappingParams p;
    p.grid.resolution = kRes;
    p.grid.evict_distance = 20.0;
    return p;
  }
  MappingPipeline pipeline;
  design::DesignGrid design;
  dds::Participant mapping;
  TilePublisher::Writer tiles, cut_fill;
  TilePublisher publisher;
  dds::Participant control;
  TileReader tiles_in, cut_fill_in;
};

TEST(CutFill, EachMapTileInsideTheDesignHasItsCutFillTwinOnItsOwnTopic) {
  Rig rig;
  ASSERT_TRUE(wait_until([&] { return rig.tiles.matched() == 1 && rig.cut_fill.matched() == 1; }, 5000ms));
  // Tile (0, 0): 5 cm above grade at x = 2 (design 1.04), 3 cm below at x = 8 (design 1.16),
  // one cell beyond the design (x = 11); tile (1, 0): one cell, outside the design.
  observe(rig.pipeline, 2.1, 5.1, 1.09F, 1.0F);
  observe(rig.pipeline, 8.1, 5.1, 1.13F, 1.0F);
  observe(rig.pipeline, 11.1, 5.1, 1.30F, 1.0F);
  observe(rig.pipeline, kTile + 1.1, 5.1, 1.30F, 1.0F);
  ASSERT_EQ(rig.publisher.publish(rig.pipeline, {}), 2U);
  EXPECT_EQ(rig.publisher.counts().cut_fill_written, 1U);
  EXPECT_EQ(rig.publisher.counts().cut_fill_failed, 0U);

  Seen map, cf;
  ASSERT_TRUE(wait_until(
      [&] {
        map.drain(rig.tiles_in);
        cf.drain(rig.cut_fill_in);
        return map.tiles.size() == 2 && cf.tiles.size() == 1;
      },
      5000ms));
  std::this_thread::sleep_for(300ms);
  cf.drain(rig.cut_fill_in);
  ASSERT_EQ(cf.tiles.size(), 1U) << "the tile outside the design has no cut/fill twin";
  const dozer_msgs::msg::MapTile m = cf.tiles.begin()->second;  // a copy: drain() replaces it
  EXPECT_EQ(m.tile_ix(), 0);
  EXPECT_EQ(m.tile_iy(), 0);
  EXPECT_EQ(m.revision(), map.tiles.at(TileKey{0, 0}).revision());
  EXPECT_EQ(m.stamp().sec(), map.tiles.at(TileKey{0, 0}).stamp().sec());
  maptile::TileLayers l;
  ASSERT_TRUE(static_cast<bool>(maptile::from_msg(m, l)));
  // Cell centres (2.1, 5.1) and (8.1, 5.1): design 1.042 and 1.162; the codec keeps 0.5 mm.
  EXPECT_NEAR(at(l, m, 2.1, 5.1), 1.09 - 1.042, 1e-3);   // above grade: cut 4.8 cm
  EXPECT_NEAR(at(l, m, 8.1, 5.1), 1.13 - 1.162, 1e-3);   // below grade: fill 3.2 cm
  EXPECT_TRUE(std::isnan(at(l, m, 11.1, 5.1))) << "observed, but outside the design";
  EXPECT_TRUE(std::isnan(at(l, m, 4.1, 5.1))) << "inside the design, never observed";

  // A change of the tile sends both again, with the new revision.
  observe(rig.pipeline, 2.1, 5.1, 1.00F, 2.0F);
  ASSERT_EQ(rig.publisher.publish(rig.pipeline, {}), 1U);
  ASSERT_TRUE(wait_until(
      [&] {
        map.drain(rig.tiles_in);
        cf.drain(rig.cut_fill_in);
        return cf.tiles.at(TileKey{0, 0}).revision() == map.tiles.at(TileKey{0, 0}).revision() &&
               cf.tiles.at(TileKey{0, 0}).revision() > m.revision();
      },
      5000ms));
  ASSERT_TRUE(static_cast<bool>(maptile::from_msg(cf.tiles.at(TileKey{0, 0}), l)));
  EXPECT_LT(at(l, cf.tiles.at(TileKey{0, 0}), 2.1, 5.1), 1.09F - 1.042F) << "fused lower: less to cut";
}

TEST(CutFill, WithoutADesignNothingIsWrittenOnTheCutFillTopic) {
  Rig rig;
  rig.publisher.set_cut_fill(&rig.cut_fill, nullptr);
  ASSERT_TRUE(wait_until([&] { return rig.cut_fill.matched() == 1; }, 5000ms));
  observe(rig.pipeline, 2.1, 5.1, 1.09F, 1.0F);
  ASSERT_EQ(rig.publisher.publish(rig.pipeline, {}), 1U);
  EXPECT_EQ(rig.publisher.counts().cut_fill_written, 0U);
  Seen cf;
  std::this_thread::sleep_for(300ms);
  cf.drain(rig.cut_fill_in);
  EXPECT_TRUE(cf.tiles.empty());
}

TEST(CutFill, AnEvictedTileLeavesTheCutFillHistoryToo) {
  Rig rig;
  observe(rig.pipeline, 2.1, 5.1, 1.09F, 1.0F);
  ASSERT_EQ(rig.publisher.publish(rig.pipeline, {}), 1U);
  // The machine 40 m away: tile (0, 0) is evicted (no store: dropped) and unregistered on both.
  rig.pipeline.map().evict_far(Position(40.0 + 0.5 * kTile, 0.5 * kTile));
  rig.publisher.publish(rig.pipeline, {});
  EXPECT_EQ(rig.publisher.counts().unregistered, 1U);
  dds::Participant late(options("cut_fill_late"));
  TileReader late_cf(late, "rt/dozer/map/cutfill", "map_tiles");
  ASSERT_TRUE(wait_until([&] { return rig.cut_fill.matched() == 2; }, 5000ms));
  std::this_thread::sleep_for(500ms);
  Seen cf;
  cf.drain(late_cf);
  EXPECT_TRUE(cf.tiles.empty()) << "a late joiner gets no cut/fill of a tile that is gone";
}

}  // namespace
}  // namespace dozer::mapping
