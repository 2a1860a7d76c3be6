// WGS84 ↔ worksite frame I (local ENU tangent plane at a geodetic origin), by GeographicLib's
// LocalCartesian (DESIGN §4), and the NMEA-to-filter conversions. Used by the service shell
// when a GNSS sentence arrives, outside the EKF; no allocation after construction.
#pragma once

#include <Eigen/Core>

#include <memory>

namespace dozer::control {

struct GeodeticOrigin {
  double lat_deg = 61.4981;  // [deg] WGS84 latitude of the origin of I
  double lon_deg = 23.7610;  // [deg]
  double h = 120.0;          // [m] ellipsoidal height
};

class WorksiteFrame {
 public:
  explicit WorksiteFrame(const GeodeticOrigin& origin);
  ~WorksiteFrame();
  WorksiteFrame(WorksiteFrame&&) noexcept;
  WorksiteFrame& operator=(WorksiteFrame&&) noexcept;

  // [deg], [deg], [m] ellipsoidal height → p_I [m] (east, north, up).
  Eigen::Vector3d to_I(double lat_deg, double lon_deg, double h) const;
  // p_I [m] → (lat [deg], lon [deg], h [m]).
  Eigen::Vector3d to_geodetic(const Eigen::Vector3d& p_I) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// NMEA HDT true heading (clockwise from north) [rad] → yaw in ENU I (counter-clockwise from
// east) [rad], wrapped to (−π, π].
double yaw_from_true_heading(double heading_rad);

}  // namespace dozer::control
