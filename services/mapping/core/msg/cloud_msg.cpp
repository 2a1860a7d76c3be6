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

// The fields of a valid cloud, or why it is refused.
struct Layout {
  Field x, y, z;
  std::optional<Field> t;
  bool absolute = false;  // t is "timestamp", absolute seconds
};

std::string check(const sensor_msgs::msg::PointCloud2& m, Layout& L) {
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
  for (const auto& f : {fx, fy, fz, ft}) {
    if (f && f->offset + size_of(f->type) > step) return "a field lies outside point_step";
  }
  if (m.height() > 0 && m.row_step() < m.width() * step) return "row_step shorter than width · point_step";
  if (static_cast<std::size_t>(m.row_step()) * m.height() > m.data().size()) return "data shorter than row_step · height";
  L = Layout{*fx, *fy, *fz, ft, absolute};
  return {};
}

double stamp_of(const sensor_msgs::msg::PointCloud2& m) {
  return m.header().stamp().sec() + 1e-9 * m.header().stamp().nanosec();
}

// A time field as float seconds since the stamp.
float time_at(const std::uint8_t* p, const Field& f, bool absolute, double stamp) {
  if (f.type == FLOAT32) {
    float t = 0;
    std::memcpy(&t, p + f.offset, 4);
    return t;
  }
  if (f.type == UINT32) {
    std::uint32_t ns = 0;
    std::memcpy(&ns, p + f.offset, 4);
    return static_cast<float>(1e-9 * ns);
  }
  double t = 0;
  std::memcpy(&t, p + f.offset, 8);
  return static_cast<float>(absolute ? t - stamp : t);
}

}  // namespace

std::string from_msg(const sensor_msgs::msg::PointCloud2& m, CloudBuffer& out) {
  out.stamp = stamp_of(m);
  out.x.clear();
  out.y.clear();
  out.z.clear();
  out.t.clear();
  out.prefilter.clear();
  Layout L;
  if (std::string why = check(m, L); !why.empty()) return why;
  const std::size_t step = m.point_step();
  const std::size_t n = static_cast<std::size_t>(m.width()) * m.height();
  out.x.reserve(n);
  out.y.reserve(n);
  out.z.reserve(n);
  if (L.t) out.t.reserve(n);
  const std::uint8_t* base = m.data().data();
  for (std::uint32_t r = 0; r < m.height(); ++r) {
    for (std::uint32_t c = 0; c < m.width(); ++c) {
      const std::uint8_t* p = base + static_cast<std::size_t>(r) * m.row_step() + c * step;
      float v[3];
      std::memcpy(&v[0], p + L.x.offset, 4);
      std::memcpy(&v[1], p + L.y.offset, 4);
      std::memcpy(&v[2], p + L.z.offset, 4);
      out.x.push_back(v[0]);
      out.y.push_back(v[1]);
      out.z.push_back(v[2]);
      if (L.t) out.t.push_back(time_at(p, *L.t, L.absolute, out.stamp));
    }
  }
  return {};
}

std::string view_msg(const sensor_msgs::msg::PointCloud2& m, CloudBuffer& scratch, CloudView& view) {
  view = CloudView{};
  scratch.stamp = stamp_of(m);
  scratch.prefilter.clear();
  view.stamp = scratch.stamp;
  Layout L;
  if (std::string why = check(m, L); !why.empty()) {
    from_msg(m, scratch);  // leaves scratch empty, as a refused from_msg does
    return why;
  }
  const std::size_t step = m.point_step();
  const std::size_t n = static_cast<std::size_t>(m.width()) * m.height();
  if (m.height() > 1 && m.row_step() != m.width() * step) {
    from_msg(m, scratch);  // padded rows: no single stride reaches every point
    view = scratch.view();
    return {};
  }
  const std::uint8_t* base = m.data().data();
  view.x = FieldView(base + L.x.offset, n, step);
  view.y = FieldView(base + L.y.offset, n, step);
  view.z = FieldView(base + L.z.offset, n, step);
  if (!L.t) return {};
  if (L.t->type == FLOAT32) {
    view.t = FieldView(base + L.t->offset, n, step);
    return {};
  }
  scratch.t.resize(n);
  for (std::size_t i = 0; i < n; ++i) scratch.t[i] = time_at(base + i * step, *L.t, L.absolute, scratch.stamp);
  view.t = FieldView(scratch.t);
  return {};
}

}  // namespace dozer::mapping
