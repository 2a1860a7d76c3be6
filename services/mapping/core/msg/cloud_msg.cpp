#include "dozer/mapping/cloud_msg.hpp"

#include <cstring>
#include <optional>
#include <string>

namespace dozer::mapping {
namespace {

using sensor_msgs::msg::PointField_Constants::FLOAT32;
using sensor_msgs::msg::PointField_Constants::FLOAT64;
using sensor_msgs::msg::PointField_Constants::UINT32;

struct Field {
  std::uint32_t offset = 0;
  std::uint8_t type = 0;
};

std::optional<Field> find(const sensor_msgs::msg::PointCloud2& m, const char* name) {
  for (const auto& f : m.fields()) {
    if (f.name() == name) return Field{f.offset(), f.datatype()};
  }
  return std::nullopt;
}

std::size_t size_of(std::uint8_t type) { return type == FLOAT64 ? 8 : 4; }

}  // namespace

std::string from_msg(const sensor_msgs::msg::PointCloud2& m, CloudBuffer& out) {
  out.stamp = m.header().stamp().sec() + 1e-9 * m.header().stamp().nanosec();
  out.x.clear();
  out.y.clear();
  out.z.clear();
  out.t.clear();
  out.prefilter.clear();
  if (m.is_bigendian()) return "big-endian clouds are not supported";
  const auto fx = find(m, "x");
  const auto fy = find(m, "y");
  const auto fz = find(m, "z");
  if (!fx || !fy || !fz) return "x, y and z fields are required";
  if (fx->type != FLOAT32 || fy->type != FLOAT32 || fz->type != FLOAT32) return "x, y, z must be FLOAT32";
  auto ft = find(m, "t");
  if (!ft) ft = find(m, "time");
  bool absolute = false;
  if (!ft) {
    ft = find(m, "timestamp");
    absolute = ft.has_value();
  }
  if (ft && ft->type != FLOAT32 && ft->type != UINT32 && ft->type != FLOAT64) return "time field must be FLOAT32, UINT32 or FLOAT64";
  // No columns but rows: every size check below holds with 0 bytes, and the row loop would
  // visit up to 2³² empty rows (issue 13).
  if (m.width() == 0 && m.height() > 0) return "width 0 with height " + std::to_string(m.height());
  const std::size_t step = m.point_step();
  const std::size_t n = static_cast<std::size_t>(m.width()) * m.height();
  for (const auto& f : {fx, fy, fz, ft}) {
    if (f && f->offset + size_of(f->type) > step) return "a field lies outside point_step";
  }
  if (m.height() > 0 && m.row_step() < m.width() * step) return "row_step shorter than width · point_step";
  if (static_cast<std::size_t>(m.row_step()) * m.height() > m.data().size()) return "data shorter than row_step · height";
  out.x.reserve(n);
  out.y.reserve(n);
  out.z.reserve(n);
  if (ft) out.t.reserve(n);
  const std::uint8_t* base = m.data().data();
  for (std::uint32_t r = 0; r < m.height(); ++r) {
    for (std::uint32_t c = 0; c < m.width(); ++c) {
      const std::uint8_t* p = base + static_cast<std::size_t>(r) * m.row_step() + c * step;
      float v[3];
      std::memcpy(&v[0], p + fx->offset, 4);
      std::memcpy(&v[1], p + fy->offset, 4);
      std::memcpy(&v[2], p + fz->offset, 4);
      out.x.push_back(v[0]);
      out.y.push_back(v[1]);
      out.z.push_back(v[2]);
      if (!ft) continue;
      if (ft->type == FLOAT32) {
        float t = 0;
        std::memcpy(&t, p + ft->offset, 4);
        out.t.push_back(t);
      } else if (ft->type == UINT32) {
        std::uint32_t ns = 0;
        std::memcpy(&ns, p + ft->offset, 4);
        out.t.push_back(static_cast<float>(1e-9 * ns));
      } else {
        double t = 0;
        std::memcpy(&t, p + ft->offset, 8);
        out.t.push_back(static_cast<float>(absolute ? t - out.stamp : t));
      }
    }
  }
  return {};
}

}  // namespace dozer::mapping
