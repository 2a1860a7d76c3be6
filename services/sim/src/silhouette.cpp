#include "dozer/sim/plant.hpp"

namespace dozer::sim {

MachineSilhouette machine_silhouette(const PlantState& s, const MachineParams& m) {
  const Eigen::Matrix3d R_IE = s.q_IE.toRotationMatrix();
  const Eigen::Matrix3d R_IV = s.q_IV.toRotationMatrix();
  const Eigen::Vector3d& p_IE = s.p_IE_I;
  const BladeParams& b = m.blade;
  auto in_I = [&](double x, double y, double z) -> Eigen::Vector3d {
    return p_IE + R_IE * Eigen::Vector3d(x, y, z);
  };
  MachineSilhouette out;
  const double hw = 0.5 * b.width;
  out.blade.corner = in_I(0.0, -hw, 0.0);
  out.blade.edge_u = R_IE * Eigen::Vector3d(0.0, b.width, 0.0);
  out.blade.edge_v = R_IE * Eigen::Vector3d(b.r_E_top.x(), 0.0, b.r_E_top.y());
  for (int k = 0; k < 2; ++k) {
    const double side = (k == 0) ? 1.0 : -1.0;  // 0 = left (+y), 1 = right
    const Eigen::Vector3d base = in_I(b.r_E_top.x(), side * b.mast_y, b.r_E_top.y());
    out.masts[static_cast<std::size_t>(k)] = {base, base + R_IE * Eigen::Vector3d(0, 0, b.mast_height),
                                               b.mast_radius};
    const Eigen::Vector3d pivot =
        s.p_IV_I + R_IV * Eigen::Vector3d(m.linkage.p_VP.x(), side * m.linkage.arm_y,
                                          m.linkage.p_VP.y());
    const Eigen::Vector3d attach = in_I(b.r_E_arm.x(), side * m.linkage.arm_y, b.r_E_arm.y());
    out.arms[static_cast<std::size_t>(k)] = {pivot, attach, b.arm_radius};
  }
  // Pile: a triangular prism ahead of the edge; its sloping face rises from the ground at
  // pile_length ahead of the edge to pile_height at the blade face.
  const Eigen::Vector3d fwd = R_IE.col(0);
  Eigen::Vector3d fwd_h(fwd.x(), fwd.y(), 0.0);
  if (fwd_h.norm() > 1e-9) fwd_h.normalize();
  const Eigen::Vector3d left = R_IE.col(1);
  const Eigen::Vector3d toe = p_IE + fwd_h * s.pile_length - left * hw;
  out.pile_face.corner = toe;
  out.pile_face.edge_u = left * b.width;
  out.pile_face.edge_v = -fwd_h * s.pile_length + Eigen::Vector3d(0, 0, s.pile_height);
  out.pile_top = {toe, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  return out;
}

}  // namespace dozer::sim
