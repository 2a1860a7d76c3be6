#include "dozer/control/geodetic.hpp"

#include <GeographicLib/LocalCartesian.hpp>

#include <cmath>
#include <numbers>

namespace dozer::control {

struct WorksiteFrame::Impl {
  GeographicLib::LocalCartesian lc;
};

WorksiteFrame::WorksiteFrame(const GeodeticOrigin& o)
    : impl_(std::make_unique<Impl>(Impl{GeographicLib::LocalCartesian(o.lat_deg, o.lon_deg, o.h)})) {}
WorksiteFrame::~WorksiteFrame() = default;
WorksiteFrame::WorksiteFrame(WorksiteFrame&&) noexcept = default;
WorksiteFrame& WorksiteFrame::operator=(WorksiteFrame&&) noexcept = default;

Eigen::Vector3d WorksiteFrame::to_I(double lat_deg, double lon_deg, double h) const {
  double x = 0, y = 0, z = 0;
  impl_->lc.Forward(lat_deg, lon_deg, h, x, y, z);
  return {x, y, z};
}

Eigen::Vector3d WorksiteFrame::to_geodetic(const Eigen::Vector3d& p_I) const {
  double lat = 0, lon = 0, h = 0;
  impl_->lc.Reverse(p_I.x(), p_I.y(), p_I.z(), lat, lon, h);
  return {lat, lon, h};
}

double yaw_from_true_heading(double heading_rad) {
  double yaw = std::remainder(0.5 * std::numbers::pi - heading_rad, 2.0 * std::numbers::pi);
  if (yaw <= -std::numbers::pi) yaw += 2.0 * std::numbers::pi;
  return yaw;
}

}  // namespace dozer::control
