// A plane design from YAML: the design elevation at a point, the mainfall (the grade along a
// direction given as a true azimuth) and the cross slope (the grade to its right), over a
// rectangle around the point. Becomes a two-face TIN in the worksite frame I (exactly planar).
//
//   plane:
//     name: pad A
//     point_I: [10.0, 0.0, 99.5]        # [m] in I — or point_geodetic: [lat_deg, lon_deg, h]
//     mainfall_azimuth_deg: 90.0        # [deg] clockwise from true north
//     mainfall: -0.02                   # [m/m] grade along the azimuth (negative: falls)
//     cross_slope: 0.01                 # [m/m] grade 90° clockwise of it
//     half_length: 60.0                 # [m] extent along the azimuth, each side of the point
//     half_width: 20.0                  # [m] across
// Unknown keys, wrong types and out-of-range values are errors naming file, line, key and value
// (dozer::config). point_geodetic's h is ellipsoidal (as I's origin).
#pragma once

#include <Eigen/Core>

#include <filesystem>
#include <optional>
#include <string>

#include "dozer/config/config.hpp"
#include "dozer/design/tin.hpp"
#include "dozer/geometry/worksite_frame.hpp"

namespace dozer::design {

struct PlaneDesign {
  std::string name = "plane";
  std::optional<Eigen::Vector3d> point_I;         // [m]
  std::optional<Eigen::Vector3d> point_geodetic;  // [deg, deg, m]
  double mainfall_azimuth_deg = 0.0;              // [deg]
  double mainfall = 0.0;                          // [m/m]
  double cross_slope = 0.0;                       // [m/m]
  double half_length = 50.0;                      // [m]
  double half_width = 50.0;                       // [m]
};
void read(const config::Node& n, PlaneDesign& p);

// Throws config::Error (file, line, key) for a bad file, std::invalid_argument for neither or
// both of point_I and point_geodetic.
PlaneDesign read_plane(const std::filesystem::path& file);
// The plane as a TIN in I (four corners, two faces).
Tin plane_tin(const PlaneDesign& p, const geometry::GeodeticOrigin& origin);

}  // namespace dozer::design
