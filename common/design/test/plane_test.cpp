// Plane designs from YAML: elevation at the point, mainfall along the azimuth, cross slope to its
// right, and errors that name the file and the key.
#include "dozer/design/plane.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "dozer/design/grid.hpp"
#include "dozer/design/load.hpp"

namespace dozer::design {
namespace {

std::filesystem::path write(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::temp_directory_path() / ("dozer_plane_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / name) << text;
  return dir / name;
}

TEST(PlaneDesign, MainfallAlongTheAzimuthAndCrossSlopeToItsRight) {
  // Azimuth 90°: the mainfall runs east (+x), its right is south (−y).
  const auto file = write("pad.yaml",
                          "plane:\n  name: pad A\n  point_I: [10.0, 5.0, 99.5]\n"
                          "  mainfall_azimuth_deg: 90.0\n  mainfall: -0.02\n  cross_slope: 0.01\n"
                          "  half_length: 30.0\n  half_width: 8.0\n");
  DesignFileConfig c;
  c.file = file.string();
  const Tin t = load_design(c);
  EXPECT_EQ(t.name, "pad A");
  DesignGrid g;
  g.build(t, {0.25, 1u << 20}, content_id(t));
  const DesignSample s0 = g.at(10.0, 5.0);
  ASSERT_TRUE(s0.valid);
  EXPECT_NEAR(s0.z, 99.5, 1e-4);
  EXPECT_NEAR(s0.dz_dx, -0.02, 1e-6);
  EXPECT_NEAR(s0.dz_dy, -0.01, 1e-6);  // rising to the south
  EXPECT_NEAR(g.at(30.0, 1.0).z, 99.5 - 0.02 * 20.0 + 0.01 * 4.0, 1e-4);
  EXPECT_FALSE(g.at(10.0, 14.0).valid);  // beyond half_width
}

TEST(PlaneDesign, GeodeticPointAtTheOriginIsTheOriginOfI) {
  geometry::GeodeticOrigin o;
  PlaneDesign p;
  p.point_geodetic = Eigen::Vector3d(o.lat_deg, o.lon_deg, o.h + 2.0);
  const Tin t = plane_tin(p, o);
  DesignGrid g;
  g.build(t, {0.5, 1u << 20}, 1);
  EXPECT_NEAR(g.at(0.0, 0.0).z, 2.0, 1e-4);
}

TEST(PlaneDesign, BadFilesNameTheKey) {
  auto error = [](const std::string& text) {
    try {
      read_plane(write("bad.yaml", text));
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(error("plane:\n  point_I: [0, 0, 1]\n  slope: 0.1\n").find("bad.yaml:3"), std::string::npos);
  EXPECT_NE(error("plane:\n  point_I: [0, 0, 1]\n  slope: 0.1\n").find("plane.slope"), std::string::npos);
  EXPECT_NE(error("plane:\n  mainfall: 0.1\n").find("a plane needs point_I or point_geodetic"), std::string::npos);
  EXPECT_NE(error("plane:\n  point_I: [0, 0, 1]\n  point_geodetic: [61, 23, 100]\n").find("not both"),
            std::string::npos);
  EXPECT_NE(error("plane:\n  point_I: [0, 0, 1]\n  half_width: -3\n").find("plane.half_width = -3"),
            std::string::npos);
}

}  // namespace
}  // namespace dozer::design
