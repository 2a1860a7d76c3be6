#include "dozer/design/plane.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "dozer/config/eigen.hpp"

namespace dozer::design {

void read(const config::Node& n, PlaneDesign& p) {
  const auto finite = config::Check{[](double v) { return std::isfinite(v); }, "must be finite"};
  n.get("name", p.name);
  n.get("point_I", p.point_I);
  n.get("point_geodetic", p.point_geodetic);
  n.get("mainfall_azimuth_deg", p.mainfall_azimuth_deg, config::Range{-360.0, 360.0});
  n.get("mainfall", p.mainfall, config::Range{-10.0, 10.0});
  n.get("cross_slope", p.cross_slope, config::Range{-10.0, 10.0});
  n.get("half_length", p.half_length, config::Range{0.1, 5000.0}, finite);
  n.get("half_width", p.half_width, config::Range{0.1, 5000.0}, finite);
  n.expect(!(p.point_I && p.point_geodetic), "point_geodetic", "give point_I or point_geodetic, not both");
  n.expect(p.point_I || p.point_geodetic || n.writing(), "point_I", "a plane needs point_I or point_geodetic");
  if (p.point_I) n.expect(p.point_I->allFinite(), "point_I", "must be finite");
  if (p.point_geodetic) n.expect(p.point_geodetic->allFinite(), "point_geodetic", "must be finite");
}

namespace {
struct PlaneFile {
  PlaneDesign plane;
};
void read(const config::Node& n, PlaneFile& f) { n.require("plane", f.plane); }
}  // namespace

PlaneDesign read_plane(const std::filesystem::path& file) {
  return config::load_file<PlaneFile>(file).plane;
}

Tin plane_tin(const PlaneDesign& p, const geometry::GeodeticOrigin& origin) {
  Eigen::Vector3d p0;
  if (p.point_I) {
    p0 = *p.point_I;
  } else if (p.point_geodetic) {
    const Eigen::Vector3d& g = *p.point_geodetic;
    p0 = geometry::WorksiteFrame(origin).to_I(g.x(), g.y(), g.z());
  } else {
    throw std::invalid_argument("plane '" + p.name + "': needs point_I or point_geodetic");
  }
  const double az = p.mainfall_azimuth_deg * std::numbers::pi / 180.0;
  const Eigen::Vector2d u(std::sin(az), std::cos(az));   // along the azimuth (east, north)
  const Eigen::Vector2d r(std::cos(az), -std::sin(az));  // 90° clockwise: its right
  Tin tin;
  tin.name = p.name;
  for (const double a : {-1.0, 1.0}) {
    for (const double b : {-1.0, 1.0}) {
      const Eigen::Vector2d xy = p0.head<2>() + a * p.half_length * u + b * p.half_width * r;
      const double z = p0.z() + p.mainfall * a * p.half_length + p.cross_slope * b * p.half_width;
      tin.p_I.emplace_back(xy.x(), xy.y(), z);
    }
  }
  // Corners 0 (−,−) 1 (−,+) 2 (+,−) 3 (+,+): two faces over the rectangle.
  tin.faces = {{0, 2, 3}, {0, 3, 1}};
  return tin;
}

}  // namespace dozer::design
