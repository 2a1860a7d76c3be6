#include "dozer/mapping/config.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <string>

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
  filter: {range_max: 25.0}
  path: {d_L: 10.0, neighbours: 3}
)",
                                           "test.yaml");
  EXPECT_DOUBLE_EQ(f.mapping.grid.resolution, 0.25);
  EXPECT_EQ(f.mapping.grid.max_tiles, 64);
  EXPECT_DOUBLE_EQ(f.mapping.forget.variance_cap, 0.02);
  EXPECT_DOUBLE_EQ(f.mapping.filter.range_max, 25.0);
  EXPECT_EQ(f.mapping.path.neighbours, 3);
  EXPECT_EQ(validate(f.mapping), "");
  EXPECT_THROW(config::load_string<File>("mapping: {grid: {resolutoin: 0.2}}", "t.yaml"), config::Error);
  EXPECT_THROW(config::load_string<File>("mapping: {path: {d_L: 0.1}}", "t.yaml"), config::Error);
  // The machine's part is the machine description's (machine_model_test.cpp), not a key here.
  EXPECT_THROW(config::load_string<File>("mapping: {mount: {p_VS_V: [0, 0, 1]}}", "t.yaml"), config::Error);
  EXPECT_THROW(config::load_string<File>("mapping: {filter: {boxes_V: []}}", "t.yaml"), config::Error);
}

TEST(MappingConfig, ThePoseGatesBoundsAreFiniteAndInRangeOrAnErrorNamingFileKeyAndValue) {
  const auto f = config::load_string<File>(
      "mapping:\n  pose: {max_position_sigma: 0.2, max_attitude_sigma: 0.03, max_future: 0.3, max_gap: 0.1, "
      "max_position: 5000}\n",
      "t.yaml");
  EXPECT_DOUBLE_EQ(f.mapping.pose.max_position_sigma, 0.2);
  EXPECT_DOUBLE_EQ(f.mapping.pose.max_position, 5000.0);
  EXPECT_DOUBLE_EQ(f.mapping.pose.max_attitude_sigma, 0.03);
  EXPECT_DOUBLE_EQ(f.mapping.pose.max_future, 0.3);
  EXPECT_DOUBLE_EQ(f.mapping.pose.max_gap, 0.1);
  EXPECT_EQ(validate(f.mapping), "");
  for (const std::string bad : {"max_position_sigma: .inf", "max_position_sigma: 0", "max_attitude_sigma: .nan",
                                "max_future: -1", "max_future: .inf", "max_gap: 0", "max_gap: 60",
                                "max_position: 0", "max_position: 1e7", "max_position: .inf"}) {
    try {
      config::load_string<File>("mapping:\n  pose: {" + bad + "}\n", "t.yaml");
      ADD_FAILURE() << bad << " accepted";
    } catch (const config::Error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("t.yaml"), std::string::npos) << what;
      EXPECT_NE(what.find(bad.substr(0, bad.find(':'))), std::string::npos) << what;
    }
  }
  MappingParams p;
  p.pose.max_future = std::numeric_limits<double>::infinity();
  EXPECT_NE(validate(p).find("pose.max_future"), std::string::npos);
  p = MappingParams{};
  p.pose.max_position = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(validate(p).find("pose.max_position"), std::string::npos);
}

TEST(MappingConfig, TheCurvatureKeyIsReadAndBoundedOrAnErrorNamingFileKeyAndValue) {
  EXPECT_EQ(MappingParams{}.path.curvature_t, 0.0);  // off: the paper's window mean
  const auto f = config::load_string<File>("mapping:\n  path: {curvature_t: 2.5}\n", "t.yaml");
  EXPECT_DOUBLE_EQ(f.mapping.path.curvature_t, 2.5);
  EXPECT_EQ(validate(f.mapping), "");
  try {
    config::load_string<File>("mapping:\n  path: {curvature_t: -1}\n", "t.yaml");
    ADD_FAILURE() << "curvature_t -1 accepted";
  } catch (const config::Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("t.yaml"), std::string::npos) << what;
    EXPECT_NE(what.find("curvature_t"), std::string::npos) << what;
  }
  MappingParams p;
  p.path.curvature_t = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(validate(p).find("path.curvature_t"), std::string::npos);
}

TEST(MappingConfig, TheOcclusionKeysAreReadAndBoundedOrAnErrorNamingFileKeyAndValue) {
  const auto f = config::load_string<File>(
      "mapping:\n  path: {min_length: 2.5, interpolated_weight: 0.25, held_weight: 0.75, max_gap: 1.5}\n", "t.yaml");
  EXPECT_DOUBLE_EQ(f.mapping.path.min_length, 2.5);
  EXPECT_DOUBLE_EQ(f.mapping.path.interpolated_weight, 0.25);
  EXPECT_DOUBLE_EQ(f.mapping.path.held_weight, 0.75);
  EXPECT_DOUBLE_EQ(f.mapping.path.max_gap, 1.5);
  EXPECT_EQ(validate(f.mapping), "");
  for (const std::string bad : {"min_length: -1", "min_length: 9", "interpolated_weight: 1.5", "held_weight: -0.1"}) {
    try {
      config::load_string<File>("mapping:\n  path: {" + bad + "}\n", "t.yaml");
      ADD_FAILURE() << bad << " accepted";
    } catch (const config::Error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("t.yaml"), std::string::npos) << what;
      EXPECT_NE(what.find(bad.substr(0, bad.find(':'))), std::string::npos) << what;
    }
  }
  MappingParams p;
  p.path.min_length = 20.0;
  EXPECT_NE(validate(p).find("path.min_length"), std::string::npos);
}

TEST(MappingConfig, TheIncrementalRefitKeysAreReadAndBoundedOrAnErrorNamingFileKeyAndValue) {
  const auto f = config::load_string<File>("mapping:\n  path: {keep_ahead: 1.2, keep_behind: 1.0}\n", "t.yaml");
  EXPECT_DOUBLE_EQ(f.mapping.path.keep_ahead, 1.2);
  EXPECT_DOUBLE_EQ(f.mapping.path.keep_behind, 1.0);
  EXPECT_EQ(validate(f.mapping), "");
  EXPECT_DOUBLE_EQ(PathParams{}.keep_ahead, 0.0) << "off unless configured";
  for (const std::string bad : {"keep_ahead: -0.1", "keep_ahead: .nan", "keep_ahead: 7.9", "keep_behind: 6"}) {
    try {
      config::load_string<File>("mapping:\n  path: {" + bad + "}\n", "t.yaml");
      ADD_FAILURE() << bad << " accepted";
    } catch (const config::Error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("t.yaml"), std::string::npos) << what;
      EXPECT_NE(what.find(bad.substr(0, bad.find(':'))), std::string::npos) << what;
    }
  }
  MappingParams p;
  p.path.keep_ahead = 8.0;
  EXPECT_NE(validate(p).find("path.keep_ahead"), std::string::npos);
}

}  // namespace
}  // namespace dozer::mapping

