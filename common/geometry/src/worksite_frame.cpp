#include "dozer/geometry/worksite_frame.hpp"

#include <GeographicLib/LocalCartesian.hpp>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace dozer::geometry {
namespace {

void check(bool ok, const char* field, double value, const char* rule) {
  if (ok) return;
  std::ostringstream msg;
  msg.precision(10);
  msg << "origin." << field << " = " << value << ": must be " << rule;
  throw std::invalid_argument(msg.str());
}

}  // namespace

struct WorksiteFrame::Impl {
  GeographicLib::LocalCartesian lc;
};

WorksiteFrame::WorksiteFrame(const GeodeticOrigin& o) : origin_(o) {
  check(std::isfinite(o.lat_deg) && std::abs(o.lat_deg) <= 90.0, "lat_deg", o.lat_deg,
        "in [-90, 90]");
  check(std::isfinite(o.lon_deg) && std::abs(o.lon_deg) <= 180.0, "lon_deg", o.lon_deg,
        "in [-180, 180]");
  check(std::isfinite(o.h), "h", o.h, "finite");
  impl_ = std::make_unique<Impl>(Impl{GeographicLib::LocalCartesian(o.lat_deg, o.lon_deg, o.h)});
}
WorksiteFrame::~WorksiteFrame() = default;
WorksiteFrame::WorksiteFrame(const WorksiteFrame& other)
    : origin_(other.origin_), impl_(std::make_unique<Impl>(*other.impl_)) {}
WorksiteFrame& WorksiteFrame::operator=(const WorksiteFrame& other) {
  if (this != &other) {
    origin_ = other.origin_;
    impl_ = std::make_unique<Impl>(*other.impl_);
  }
  return *this;
}
WorksiteFrame::WorksiteFrame(WorksiteFrame&&) noexcept = default;
WorksiteFrame& WorksiteFrame::operator=(WorksiteFrame&&) noexcept = default;

Eigen::Vector3d WorksiteFrame::to_I(double lat_deg, double lon_deg, double h) const {
  double x = 0.0, y = 0.0, z = 0.0;
  impl_->lc.Forward(lat_deg, lon_deg, h, x, y, z);
  return {x, y, z};
}

Eigen::Vector3d WorksiteFrame::to_geodetic(const Eigen::Vector3d& p_I) const {
  double lat = 0.0, lon = 0.0, h = 0.0;
  impl_->lc.Reverse(p_I.x(), p_I.y(), p_I.z(), lat, lon, h);
  return {lat, lon, h};
}

}  // namespace dozer::geometry
