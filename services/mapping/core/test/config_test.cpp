#include "dozer/mapping/config.hpp"

#include <gtest/gtest.h>

namespace dozer::mapping {
namespace {

struct File {
  MappingParams mapping;
};
void read(const config::Node& n, File& f) {
  n.get("mapping", f.mapping);
}

// The shipped config/mapping.yaml as a whole: MappingServiceConfig.ShippedFileAndStoreFolder.
TEST(MappingConfig, ReadsEverySectionAndRejectsUnknownKeys) {
  const auto f = config::load_string<File>(R"(
mapping:
  grid: {resolution: 0.25, max_tiles: 64}
  forget: {rate: 2.0e-4, variance_cap: 0.02}
  filter:
    boxes_E:
      - {min: [-0.5, -2.0, -0.2], max: [0.5, 2.0, 2.5]}
  path: {d_L: 10.0, neighbours: 3}
)",
                                           "test.yaml");
  EXPECT_DOUBLE_EQ(f.mapping.grid.resolution, 0.25);
  EXPECT_EQ(f.mapping.grid.max_tiles, 64);
  EXPECT_DOUBLE_EQ(f.mapping.forget.variance_cap, 0.02);
  ASSERT_EQ(f.mapping.filter.boxes_E.size(), 1U);
  EXPECT_DOUBLE_EQ(f.mapping.filter.boxes_E[0].max.z(), 2.5);
  EXPECT_EQ(f.mapping.path.neighbours, 3);
  EXPECT_EQ(validate(f.mapping), "");
  EXPECT_THROW(config::load_string<File>("mapping: {grid: {resolutoin: 0.2}}", "t.yaml"), config::Error);
  EXPECT_THROW(config::load_string<File>("mapping: {path: {d_L: 0.1}}", "t.yaml"), config::Error);
}

}  // namespace
}  // namespace dozer::mapping
