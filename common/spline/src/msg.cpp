#include "dozer/spline/msg.hpp"

#include <array>

namespace dozer::spline {

void to_msg(const PiecewiseCubic& curve, dozer_msgs::msg::NominalPath& msg) {
  auto& out = msg.segments();
  out.resize(curve.size());
  for (std::size_t k = 0; k < curve.size(); ++k) {
    const Segment& g = curve.segment(k);
    out[k].s0(g.s0);
    out[k].g0(g.g0);
    out[k].g1(g.g1);
    out[k].g2(g.g2);
    out[k].g3(g.g3);
  }
  msg.s_end(curve.s_end());
}

bool from_msg(const dozer_msgs::msg::NominalPath& msg, PiecewiseCubic& curve) {
  const auto& in = msg.segments();
  if (in.empty() || in.size() > PiecewiseCubic::kMaxSegments) {
    curve.clear();
    return false;
  }
  std::array<Segment, PiecewiseCubic::kMaxSegments> segs{};
  for (std::size_t k = 0; k < in.size(); ++k) {
    segs[k] = Segment{in[k].s0(), in[k].g0(), in[k].g1(), in[k].g2(), in[k].g3()};
  }
  return curve.assign(segs.data(), in.size(), msg.s_end());
}

}  // namespace dozer::spline
