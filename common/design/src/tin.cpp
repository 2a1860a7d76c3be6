#include "dozer/design/tin.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>

namespace dozer::design {

void validate(const Tin& tin) {
  if (tin.p_I.empty()) throw std::invalid_argument("design '" + tin.name + "': no vertices");
  if (tin.faces.empty()) throw std::invalid_argument("design '" + tin.name + "': no faces");
  for (std::size_t i = 0; i < tin.p_I.size(); ++i) {
    if (!tin.p_I[i].allFinite()) {
      std::ostringstream m;
      m << "design '" << tin.name << "': vertex " << i << " = (" << tin.p_I[i].x() << ", "
        << tin.p_I[i].y() << ", " << tin.p_I[i].z() << ") is not finite";
      throw std::invalid_argument(m.str());
    }
  }
  const std::size_t n = tin.p_I.size();
  for (std::size_t f = 0; f < tin.faces.size(); ++f) {
    const auto& t = tin.faces[f];
    std::ostringstream m;
    m << "design '" << tin.name << "': face " << f << " = (" << t[0] << " " << t[1] << " " << t[2]
      << ")";
    for (const std::uint32_t k : t) {
      if (k >= n) {
        m << ": index " << k << " >= " << n << " vertices";
        throw std::invalid_argument(m.str());
      }
    }
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      m << ": repeats a vertex";
      throw std::invalid_argument(m.str());
    }
  }
}

Bounds bounds(const Tin& tin) {
  Bounds b;
  if (tin.p_I.empty()) return b;
  b.x_min = b.x_max = tin.p_I[0].x();
  b.y_min = b.y_max = tin.p_I[0].y();
  for (const Eigen::Vector3d& p : tin.p_I) {
    b.x_min = std::min(b.x_min, p.x());
    b.x_max = std::max(b.x_max, p.x());
    b.y_min = std::min(b.y_min, p.y());
    b.y_max = std::max(b.y_max, p.y());
  }
  return b;
}

std::uint64_t content_id(const Tin& tin) {
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&h](const void* data, std::size_t len) {
    const auto* b = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < len; ++i) {
      h ^= b[i];
      h *= 1099511628211ull;
    }
  };
  for (const Eigen::Vector3d& p : tin.p_I) mix(p.data(), 3 * sizeof(double));
  for (const auto& f : tin.faces) mix(f.data(), 3 * sizeof(std::uint32_t));
  return h;
}

}  // namespace dozer::design
