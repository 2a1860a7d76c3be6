// The dozer-mapping intake path for real PointCloud2 input (DESIGN §6): PointCloud2 (read in
// place, cloud_msg.hpp view_msg) → pcl::PointCloud<pcl::PointXYZ> (the one copy: PCL's own
// layout) → PCL filters, whose verdicts go to the core as CloudView::prefilter:
//   NaN/Inf      pcl::removeNaNFromPointCloud
//   range gate   pcl::ConditionalRemoval with two pcl::TfQuadraticXYZComparison on
//                |p_s|² (range_min² ≤ |p_s|² ≤ range_max², p_s in frame s)
//   self filter  one pcl::CropBox per box: boxes_V with the cloud transformed by X_VS (s → V),
//                boxes_E by X_ES = X_VE⁻¹ X_VS (s → e, the blade at the frame middle)
// Points are not removed from the SoA cloud: the core's adjacent-point outlier test needs the
// scan neighbours. The core's own inline filters (the fast path, used by the in-process
// simulator) take the same decisions; pcl_filter_test checks both on the same clouds.
// PCL stays out of this header (its headers are heavy).
#pragma once

#include <Eigen/Geometry>

#include <memory>
#include <string>

#include "dozer/mapping/cloud_msg.hpp"
#include "dozer/mapping/params.hpp"
#include "dozer/mapping/pose_history.hpp"
#include "sensor_msgs/msg/PointCloud2.h"

namespace dozer::mapping {

class PclCloudFilter {
 public:
  // `filter`: range gate and boxes; X_VS: the lidar mount (params.mount.X_VS()).
  PclCloudFilter(const FilterParams& filter, const Eigen::Isometry3d& X_VS);
  ~PclCloudFilter();
  PclCloudFilter(const PclCloudFilter&) = delete;
  PclCloudFilter& operator=(const PclCloudFilter&) = delete;

  // Views `msg` in place (view_msg; `scratch` for what cannot be), copies its points into the
  // PCL cloud and filters it into scratch.prefilter, which view.prefilter then refers to: `view`
  // is valid while `msg` and `scratch` are. The blade boxes use X_VE from `history` at the
  // frame middle; without a pose there they are skipped (the core then rejects the frame as
  // no_pose anyway). Returns "" or why the message was refused.
  std::string apply(const sensor_msgs::msg::PointCloud2& msg, const PoseHistory& history, CloudBuffer& scratch,
                    CloudView& view);

  // The filters on a cloud already in `out` (its x, y, z), X_VE given: fills out.prefilter.
  void filter(const Eigen::Isometry3d& X_VE, CloudBuffer& out);

  // Points in the PCL cloud of the last apply()/filter() (its size equals out.x.size()).
  std::size_t pcl_points() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// X_VE from a vehicle sample: the blade edge e in V.
Eigen::Isometry3d blade_in_vehicle(const VehicleSample& s);

}  // namespace dozer::mapping
