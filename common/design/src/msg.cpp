#include "dozer/design/msg.hpp"

#include <cmath>
#include <stdexcept>

namespace dozer::design {

void to_msg(const Tin& tin, std::uint64_t design_id, const std::string& source,
            dozer_msgs::msg::DesignSurface& out) {
  namespace C = dozer_msgs::msg::DesignSurface_Constants;
  if (tin.p_I.size() > C::MAX_VERTICES || tin.faces.size() > C::MAX_FACES) {
    throw std::invalid_argument("design '" + tin.name + "': " + std::to_string(tin.p_I.size()) +
                                " vertices and " + std::to_string(tin.faces.size()) +
                                " faces; rt/dozer/design/surface carries at most " +
                                std::to_string(C::MAX_VERTICES) + " and " + std::to_string(C::MAX_FACES));
  }
  const Bounds b = bounds(tin);
  const double zmin = [&] {
    double z = tin.p_I.empty() ? 0.0 : tin.p_I[0].z();
    for (const auto& p : tin.p_I) z = std::min(z, p.z());
    return z;
  }();
  const Eigen::Vector3d o(std::round(0.5 * (b.x_min + b.x_max)), std::round(0.5 * (b.y_min + b.y_max)),
                          std::round(zmin));
  out.header().frame_id("I");
  out.design_id(design_id);
  out.name(tin.name.substr(0, 128));
  out.source(source.size() > 256 ? source.substr(source.size() - 256) : source);
  out.origin().x(o.x());
  out.origin().y(o.y());
  out.origin().z(o.z());
  out.vertices().resize(tin.p_I.size());
  for (std::size_t i = 0; i < tin.p_I.size(); ++i) {
    const Eigen::Vector3d d = tin.p_I[i] - o;
    auto& v = out.vertices()[i];
    v.x(static_cast<float>(d.x()));
    v.y(static_cast<float>(d.y()));
    v.z(static_cast<float>(d.z()));
  }
  out.faces().resize(tin.faces.size());
  for (std::size_t f = 0; f < tin.faces.size(); ++f) {
    out.faces()[f].a(tin.faces[f][0]);
    out.faces()[f].b(tin.faces[f][1]);
    out.faces()[f].c(tin.faces[f][2]);
  }
}

void from_msg(const dozer_msgs::msg::DesignSurface& msg, Tin& out) {
  out.name = msg.name();
  const Eigen::Vector3d o(msg.origin().x(), msg.origin().y(), msg.origin().z());
  out.p_I.resize(msg.vertices().size());
  for (std::size_t i = 0; i < msg.vertices().size(); ++i) {
    const auto& v = msg.vertices()[i];
    out.p_I[i] = o + Eigen::Vector3d(static_cast<double>(v.x()), static_cast<double>(v.y()),
                                     static_cast<double>(v.z()));
  }
  out.faces.resize(msg.faces().size());
  for (std::size_t f = 0; f < msg.faces().size(); ++f) {
    out.faces[f] = {msg.faces()[f].a(), msg.faces()[f].b(), msg.faces()[f].c()};
  }
}

}  // namespace dozer::design
