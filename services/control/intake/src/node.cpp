#include "dozer/control_intake/node.hpp"

#include <algorithm>
#include <cmath>

#include "dozer/can/messages.hpp"
#include "dozer/dds/time.hpp"
#include "dozer/spline/msg.hpp"

namespace dozer::control_intake {

OperatorSample from_msg(const dozer_msgs::msg::OperatorCommand& m,
                        const control::ControlParams& params) {
  OperatorSample o;
  o.seq = m.seq();
  o.op.engage = m.engage();
  o.op.c_Ld =
      std::isfinite(m.target_c_Ld()) ? static_cast<double>(m.target_c_Ld()) : params.c_Ld_default;
  o.op.feedforward = m.feedforward();
  return o;
}

void to_buffer(const dozer_msgs::msg::NominalPath& msg, PathBuffer& out) {
  const bool curve_ok = spline::from_msg(msg, out.curve);
  out.start_x = msg.start().x();
  out.start_y = msg.start().y();
  out.heading = msg.heading();
  out.seq = msg.seq();
  out.lidar_stamp_ns = dds::to_ns(msg.newest_lidar_stamp());
  out.obstacle = msg.obstacle();
  out.obstacle_s = std::isfinite(msg.obstacle_s()) ? std::max(0.0, msg.obstacle_s()) : 0.0;
  out.valid = msg.valid() && curve_ok && std::isfinite(out.start_x) && std::isfinite(out.start_y) &&
              std::isfinite(out.heading);
}

ControlNode::ControlNode(const IntakeConfig& intake, const control::ControlParams& params)
    : intake_(intake), step_(params) {
  op_.op.c_Ld = params.c_Ld_default;
  op_.op.engage = false;
  op_.op.feedforward = true;
}

void ControlNode::begin_cycle(double t,
                              std::int64_t now_ns,
                              std::int64_t stamp_to_t_ns,
                              bool loop_overrun) {
  now_ns_ = now_ns;
  intake_.begin_cycle(t, now_ns, stamp_to_t_ns);
  intake_.inputs().loop_overrun = loop_overrun;
}

const control::ControlOutputs& ControlNode::step() {
  intake_.end_cycle();
  control::ControlInputs& in = intake_.inputs();
  in.op = op_.op;
  in.path.view = path_.view();
  in.path.valid = path_.valid && !path_.rejected;
  in.path.rejected = path_.rejected;
  in.path.obstacle = path_.obstacle;
  in.path.obstacle_s = path_.obstacle_s;
  in.design = design_;
  const control::ControlOutputs& out = step_.step(in);

  send_valve_ = out.send_valve;
  if (send_valve_) {
    can::LiftValveCommand cmd;
    const bool active =
        out.mode == control::Mode::kAutoLoading || out.mode == control::Mode::kAutoCarrying;
    cmd.spool = active && std::isfinite(out.valve) ? out.valve : 0.0;
    cmd.enable = active;
    cmd.mode = static_cast<can::ControlMode>(out.mode);
    cmd.counter = valve_counter_.next();
    can::encode(cmd, valve_);
    valve_.stamp_ns = now_ns_;
    intake_.note_valve_command(cmd.counter);  // the driver's status must echo it
  }
  return out;
}

}  // namespace dozer::control_intake
