// The worksite frame I (DESIGN §4): the local east-north-up tangent plane at a configured WGS84
// geodetic origin, converted by GeographicLib's LocalCartesian (exact ellipsoidal geometry, no
// flat-earth approximation). The one WGS84 ↔ I conversion of the project: dozer-sim's GNSS model
// (I → WGS84 for GGA) and dozer-control's NMEA intake (WGS84 → I) both use it, with the origin of
// the machine description (config/machine/*.yaml `origin:`).
//
// Construction allocates (pimpl); to_I/to_geodetic do not allocate, lock or throw.
#pragma once

#include <Eigen/Core>
#include <memory>

namespace dozer::geometry {

// WGS84 origin of I.
struct GeodeticOrigin {
  double lat_deg = 61.4981;  // [deg] latitude (Tampere, Finland: the default worksite)
  double lon_deg = 23.7610;  // [deg] longitude
  double h = 120.0;          // [m] ellipsoidal height (not MSL)
  bool operator==(const GeodeticOrigin&) const = default;
};

class WorksiteFrame {
 public:
  // Throws std::invalid_argument naming the value when lat_deg is outside [−90, 90], lon_deg
  // outside [−180, 180] or a value is not finite.
  explicit WorksiteFrame(const GeodeticOrigin& origin = {});
  ~WorksiteFrame();
  WorksiteFrame(const WorksiteFrame&);
  WorksiteFrame& operator=(const WorksiteFrame&);
  WorksiteFrame(WorksiteFrame&&) noexcept;
  WorksiteFrame& operator=(WorksiteFrame&&) noexcept;

  // WGS84 latitude [deg], longitude [deg], ellipsoidal height [m] → p_I [m] (east, north, up).
  Eigen::Vector3d to_I(double lat_deg, double lon_deg, double h) const;
  // p_I [m] → (latitude [deg], longitude [deg], ellipsoidal height [m]).
  Eigen::Vector3d to_geodetic(const Eigen::Vector3d& p_I) const;

  const GeodeticOrigin& origin() const { return origin_; }

 private:
  struct Impl;
  GeodeticOrigin origin_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dozer::geometry
