// Design files into a TIN in the worksite frame I (tin.hpp), as dozer-mapping loads the design
// named in config/mapping.yaml `design:` (docs/design.md):
//   - LandXML 1.2 (.xml, .landxml): one <Surface> TIN (landxml.hpp);
//   - a plane (.yaml, .yml): elevation at a point, mainfall and cross slope, extent (plane.hpp).
// The frame: `coordinates: local` takes the design's grid (easting, northing, elevation) as
// metres from `local_origin`, the point of the grid at I's origin (a site calibration already
// applied); `coordinates: utm` takes them as UTM grid coordinates (zone from the file's
// <CoordinateSystem epsgCode> or `utm_zone`) with orthometric elevations, converted to WGS84 by
// GeographicLib (UTMUPS) and into I through the geodetic origin (geometry::WorksiteFrame), the
// elevation + `geoid_separation` being the ellipsoidal height. Bad files and values throw
// std::invalid_argument naming the file, line and element or key. Not real-time.
#pragma once

#include <Eigen/Core>

#include <filesystem>
#include <string>

#include "dozer/config/config.hpp"
#include "dozer/design/tin.hpp"
#include "dozer/geometry/worksite_frame.hpp"

namespace dozer::design {

enum class Coordinates { kLocal, kUtm };
constexpr config::EnumNames<Coordinates, 2> config_enum_names(Coordinates) {
  return {{{"local", Coordinates::kLocal}, {"utm", Coordinates::kUtm}}};
}

// How the design's coordinates reach I (the origin of I is the machine file's, not a key).
struct DesignFrame {
  Coordinates coordinates = Coordinates::kLocal;
  Eigen::Vector3d local_origin = Eigen::Vector3d::Zero();  // [m] (E, N, elevation) of I's origin
  int utm_zone = 0;                // 1..60; 0: from the file's CoordinateSystem epsgCode
  bool northern = true;            // hemisphere of utm_zone
  double geoid_separation = 18.0;  // [m] ellipsoidal height − design elevation (utm)
  geometry::GeodeticOrigin origin;  // WGS84 origin of I (not a key)
};

// `design:` of config/mapping.yaml.
struct DesignFileConfig {
  std::string file;     // LandXML or plane YAML; empty: no design
  std::string surface;  // LandXML Surface name; empty: the file's only surface
  DesignFrame frame;    // its keys sit at this level: coordinates, local_origin, utm_zone, ...
};
void read(const config::Node& n, DesignFileConfig& c);

// Throws std::invalid_argument (bad content) or std::runtime_error (unreadable file).
Tin load_design(const DesignFileConfig& c);

}  // namespace dozer::design
