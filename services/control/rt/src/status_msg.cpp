#include "dozer/control_rt/status_msg.hpp"

#include "dozer/dds/time.hpp"

namespace dozer::control_rt {

namespace {

void copy3(const Eigen::Vector3d& v, double* out) {
  out[0] = v.x();
  out[1] = v.y();
  out[2] = v.z();
}

void copyq(const Eigen::Quaterniond& q, double* out) {
  out[0] = q.w();
  out[1] = q.x();
  out[2] = q.y();
  out[3] = q.z();
}

}  // namespace

void to_snapshot(const control::ControlOutputs& o, Snapshot& s) {
  s.mode = static_cast<std::uint8_t>(o.mode);
  s.subtask = static_cast<std::uint8_t>(o.subtask);
  s.gnss_quality = static_cast<std::uint8_t>(o.gnss_quality);
  s.localization = static_cast<std::uint8_t>(o.localization);
  s.fault_flags = o.fault_flags;
  s.obstacle_distance = o.obstacle_distance;
  s.design_state = static_cast<std::uint8_t>(o.design_state);
  s.z_design = o.z_design;
  s.design_clearance = o.design_clearance;
  s.design_lift = o.design_lift;
  s.send_valve = o.send_valve;
  s.feedforward_enabled = o.feedforward_enabled;
  s.feedforward_active = o.feedforward_active;
  s.valve = o.valve;
  s.c_L_raw = o.c_L_raw;
  s.c_L_filtered = o.c_L_filtered;
  s.alpha = o.alpha;
  s.c_Ld = o.c_Ld;
  s.slip_left = o.slip_left;
  s.slip_right = o.slip_right;
  s.distance = o.distance;
  s.z_d = o.z_d;
  s.zdot_d = o.zdot_d;
  s.z_G = o.z_G;
  s.dzG_ds = o.dzG_ds;
  s.z_edge = o.z_edge;
  copyq(o.q_IV, s.q_IV);
  copy3(o.p_IV_I, s.p_IV);
  copy3(o.v_IV_I, s.v_IV);
  copy3(o.w_IV_V, s.w_IV_V);
  copy3(o.a_IV_V, s.a_IV_V);
  copy3(o.p_IE_I, s.p_IE);
  copyq(o.q_IE, s.q_IE);
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 6; ++c) s.pose_cov[r * 6 + c] = o.pose_covariance(r, c);
  }
  s.speed_V = o.speed_V;
}

void to_msg(const Snapshot& s, std::uint64_t seq, dozer_msgs::msg::VehicleState& v) {
  v.header().frame_id("I");
  v.header().stamp(dozer::dds::to_msg(s.real_ns));
  v.seq(seq);
  auto& p = v.pose_IV();
  p.position().x(s.p_IV[0]);
  p.position().y(s.p_IV[1]);
  p.position().z(s.p_IV[2]);
  p.orientation().w(s.q_IV[0]);
  p.orientation().x(s.q_IV[1]);
  p.orientation().y(s.q_IV[2]);
  p.orientation().z(s.q_IV[3]);
  v.v_IV_I().x(s.v_IV[0]);
  v.v_IV_I().y(s.v_IV[1]);
  v.v_IV_I().z(s.v_IV[2]);
  v.w_IV_V().x(s.w_IV_V[0]);
  v.w_IV_V().y(s.w_IV_V[1]);
  v.w_IV_V().z(s.w_IV_V[2]);
  v.a_IV_V().x(s.a_IV_V[0]);
  v.a_IV_V().y(s.a_IV_V[1]);
  v.a_IV_V().z(s.a_IV_V[2]);
  for (std::size_t i = 0; i < 36; ++i) v.pose_covariance()[i] = s.pose_cov[i];
  auto& e = v.pose_IE();
  e.position().x(s.p_IE[0]);
  e.position().y(s.p_IE[1]);
  e.position().z(s.p_IE[2]);
  e.orientation().w(s.q_IE[0]);
  e.orientation().x(s.q_IE[1]);
  e.orientation().y(s.q_IE[2]);
  e.orientation().z(s.q_IE[3]);
  v.speed_V(s.speed_V);
  v.gnss_quality(s.gnss_quality);
  v.localization_status(s.localization);
}

void to_msg(const Snapshot& s,
            std::int64_t jitter,
            std::int64_t compute,
            dozer_msgs::msg::ControlStatus& c) {
  c.header().frame_id("I");
  c.header().stamp(dozer::dds::to_msg(s.real_ns));
  c.cycle(s.cycle);
  c.mode(s.mode);
  c.subtask(s.subtask);
  c.c_L_raw(static_cast<float>(s.c_L_raw));
  c.c_L_filtered(static_cast<float>(s.c_L_filtered));
  c.alpha(static_cast<float>(s.alpha));
  c.c_Ld(static_cast<float>(s.c_Ld));
  c.slip_left(static_cast<float>(s.slip_left));
  c.slip_right(static_cast<float>(s.slip_right));
  c.distance(s.distance);
  c.z_d(s.z_d);
  c.zdot_d(s.zdot_d);
  c.z_G(s.z_G);
  c.dzG_ds(s.dzG_ds);
  c.z_edge(s.z_edge);
  c.valve_command(static_cast<float>(s.send_valve ? s.valve : 0.0));
  c.feedforward_enabled(s.feedforward_enabled);
  c.feedforward_active(s.feedforward_active);
  c.fault_flags(s.fault_flags);
  c.loop_jitter_us(static_cast<float>(jitter) * 1e-3F);
  c.loop_compute_us(static_cast<float>(compute) * 1e-3F);
  c.loop_overruns(static_cast<std::uint32_t>(s.overruns));
  c.obstacle_distance(static_cast<float>(s.obstacle_distance));
  c.design_state(s.design_state);
  c.z_design(static_cast<float>(s.z_design));
  c.design_clearance(static_cast<float>(s.design_clearance));
  c.design_lift(static_cast<float>(s.design_lift));
  c.path_lidar_stamp(dozer::dds::to_msg(s.path_lidar_ns));
  c.path_taken_stamp(dozer::dds::to_msg(s.path_taken_ns));
}

}  // namespace dozer::control_rt
