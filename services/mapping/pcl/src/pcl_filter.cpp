#include "dozer/mapping/pcl_filter.hpp"

#include <pcl/filters/conditional_removal.h>
#include <pcl/filters/crop_box.h>
#include <pcl/filters/filter.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cstring>

namespace dozer::mapping {

namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;

// The one copy the PCL filters need: the cloud (SoA, or a PointCloud2 read in place) in PCL's
// own point layout.
void to_pcl(const CloudView& in, Cloud& out) {
  const std::size_t n = in.size();
  out.resize(n);
  out.width = static_cast<std::uint32_t>(n);
  out.height = 1;
  out.is_dense = false;
  for (std::size_t i = 0; i < n; ++i) out[i] = pcl::PointXYZ(in.x[i], in.y[i], in.z[i]);
}

Eigen::Vector4f homogeneous(const Eigen::Vector3d& v) { return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z()), 1.0F}; }

}  // namespace

struct PclCloudFilter::Impl {
  FilterParams params;
  Eigen::Isometry3d X_VS;
  Cloud::Ptr cloud{new Cloud};
  Cloud scratch;
  pcl::IndicesPtr finite{new pcl::Indices};
  pcl::IndicesPtr current{new pcl::Indices};
  pcl::Indices outside;
  pcl::ConditionalRemoval<pcl::PointXYZ> range{true};  // extract removed indices
  pcl::CropBox<pcl::PointXYZ> box;

  void run(const Eigen::Isometry3d& X_VE, bool have_blade, CloudBuffer& out) {
    const std::size_t n = cloud->size();
    out.prefilter.assign(n, Prefilter::kNotFinite);
    pcl::removeNaNFromPointCloud(*cloud, *finite);
    for (const auto i : *finite) out.prefilter[static_cast<std::size_t>(i)] = Prefilter::kKeep;

    range.setInputCloud(cloud);
    range.setIndices(finite);
    range.filter(scratch);
    for (const auto i : *range.getRemovedIndices()) out.prefilter[static_cast<std::size_t>(i)] = Prefilter::kRange;

    current->clear();
    for (const auto i : *finite) {
      if (out.prefilter[static_cast<std::size_t>(i)] == Prefilter::kKeep) current->push_back(i);
    }
    const Eigen::Affine3f T_VS(X_VS.matrix().cast<float>());
    const Eigen::Affine3f T_ES((X_VE.inverse() * X_VS).matrix().cast<float>());
    auto crop = [&](const Box& b, const Eigen::Affine3f& T) {
      if (current->empty()) return;
      box.setInputCloud(cloud);
      box.setIndices(current);
      box.setMin(homogeneous(b.min));
      box.setMax(homogeneous(b.max));
      box.setTransform(T);
      box.setNegative(true);  // keep what lies outside the box
      box.filter(outside);
      for (const auto i : *current) out.prefilter[static_cast<std::size_t>(i)] = Prefilter::kSelf;
      for (const auto i : outside) out.prefilter[static_cast<std::size_t>(i)] = Prefilter::kKeep;
      current->swap(outside);
    };
    for (const Box& b : params.boxes_V) crop(b, T_VS);
    if (have_blade) {
      for (const Box& b : params.boxes_E) crop(b, T_ES);
    }
  }
};

PclCloudFilter::PclCloudFilter(const FilterParams& filter, const Eigen::Isometry3d& X_VS)
    : impl_(std::make_unique<Impl>()) {
  impl_->params = filter;
  impl_->X_VS = X_VS;
  // |p|² − r_min² ≥ 0 and |p|² − r_max² ≤ 0 (p'Ap + 2v'p + c with A = I, v = 0).
  using Cmp = pcl::TfQuadraticXYZComparison<pcl::PointXYZ>;
  const Eigen::Matrix3f A = Eigen::Matrix3f::Identity();
  const Eigen::Vector3f v = Eigen::Vector3f::Zero();
  auto cond = std::make_shared<pcl::ConditionAnd<pcl::PointXYZ>>();
  cond->addComparison(std::make_shared<Cmp>(pcl::ComparisonOps::GE, A, v,
                                            static_cast<float>(-filter.range_min * filter.range_min)));
  cond->addComparison(std::make_shared<Cmp>(pcl::ComparisonOps::LE, A, v,
                                            static_cast<float>(-filter.range_max * filter.range_max)));
  impl_->range.setCondition(cond);
}

PclCloudFilter::~PclCloudFilter() = default;

std::string PclCloudFilter::apply(const sensor_msgs::msg::PointCloud2& msg, const PoseHistory& history,
                                  CloudBuffer& scratch, CloudView& view) {
  if (std::string why = view_msg(msg, scratch, view); !why.empty()) return why;
  to_pcl(view, *impl_->cloud);
  const auto s = history.at(frame_span(view).middle(view.stamp));
  impl_->run(s ? blade_in_vehicle(*s) : Eigen::Isometry3d::Identity(), s.has_value(), scratch);
  view.prefilter = scratch.prefilter;
  return {};
}

void PclCloudFilter::filter(const Eigen::Isometry3d& X_VE, CloudBuffer& out) {
  to_pcl(out.view(), *impl_->cloud);
  impl_->run(X_VE, true, out);
}

std::size_t PclCloudFilter::pcl_points() const { return impl_->cloud->size(); }

Eigen::Isometry3d blade_in_vehicle(const VehicleSample& s) { return s.X_IV().inverse() * s.X_IE(); }

}  // namespace dozer::mapping
