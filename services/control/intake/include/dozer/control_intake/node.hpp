// dozer::control_intake::ControlNode — one 5 ms cycle of dozer-control without its transports
// and threads: the intake (intake.hpp) turns the cycle's CAN frames and NMEA bytes into
// ControlInputs, the operator command and the map-checked nominal path are set from the DDS
// side, control::ControlStep runs, and the LIFT_VALVE_CMD frame the mode logic asks for is
// built (rolling counter + CRC, DESIGN §8). control_rt::RtLoop drives it from its socket
// transports on CLOCK_MONOTONIC; the in-process closed loop drives it from the simulator's
// bus encoder on plant time. Both run this code, so a figure measured in-process is the
// shipped loop's.
//
//   node.begin_cycle(t, now_ns, stamp_to_t_ns, overran);
//   for (frame : received) node.intake().on_can_frame(frame);
//   node.intake().on_nmea(bytes, true);
//   node.set_operator(op); node.set_path(path);            // newest from the DDS side
//   node.set_design(design);                               // the design the loop holds
//   const auto& out = node.step();
//   if (const can::Frame* f = node.valve_frame()) bus.send(*f);
//
// Real-time contract: after construction nothing here allocates, locks, logs or throws.
#pragma once

#include <cstdint>
#include <optional>

#include "dozer/can/frame.hpp"
#include "dozer/can/safety.hpp"
#include "dozer/control/control_step.hpp"
#include "dozer/control/params.hpp"
#include "dozer/control_intake/intake.hpp"
#include "dozer/spline/piecewise_cubic.hpp"
#include "dozer/time/never.hpp"
#include "dozer_msgs/msg/NominalPath.h"
#include "dozer_msgs/msg/OperatorCommand.h"

namespace dozer::control_intake {

// The operator's command as the loop takes it: what OperatorGate (operator_gate.hpp) accepted,
// with its engage-edge count and stamp on the loop's clock (OperatorInput).
struct OperatorSample {
  std::uint64_t seq = 0;
  control::OperatorInput op;
  bool operator==(const OperatorSample&) const = default;
};
// OperatorCommand → OperatorSample, the fields only (no edge, no stamp, no checks: a sample from
// here never engages); a non-finite target becomes params.c_Ld_default (the control step clamps
// it to c_Ld_max). The services take commands through OperatorGate.
OperatorSample from_msg(const dozer_msgs::msg::OperatorCommand& msg,
                        const control::ControlParams& params);

// A nominal path as the control loop takes it: trivially copyable, handed to the real-time
// thread by value through an SpscQueue. Times are on the loop's clock [s].
struct PathBuffer {
  spline::PiecewiseCubic curve;         // z_G(s) [m]
  double start_x = 0.0, start_y = 0.0;  // [m] blade edge in I at s = 0
  double heading = 0.0;                 // [rad] yaw in I of the s direction
  double t_fit = kNever;                // [s] fit time on the loop's clock (kNever: none yet)
  std::uint64_t seq = 0;
  std::int64_t lidar_stamp_ns = 0;  // [ns, Unix] NominalPath.newest_lidar_stamp: the newest frame it holds
  bool valid = false;     // the path says valid and its curve converted
  bool rejected = false;  // failed the map check
  // The obstacle signal (NominalPath.obstacle, obstacle_s [m] along `heading` from the start),
  // taken from valid and invalid paths alike; a non-finite or negative obstacle_s reads 0.
  bool obstacle = false;
  double obstacle_s = 0.0;
  // The view the control step takes (valid paths only: an invalid one has no curve).
  control::PathView view() const {
    return {valid ? &curve : nullptr, Eigen::Vector2d(start_x, start_y), heading, t_fit, false};
  }
};
// NominalPath → PathBuffer (curve, start, heading, valid, obstacle); t_fit and rejected are the
// caller's.
void to_buffer(const dozer_msgs::msg::NominalPath& msg, PathBuffer& out);

class ControlNode {
 public:
  ControlNode(const IntakeConfig& intake, const control::ControlParams& params);

  // Starts the cycle at t [s] on the controller's clock (see intake.hpp for now_ns and
  // stamp_to_t_ns); `loop_overrun`: the previous cycle overran its period.
  void begin_cycle(double t, std::int64_t now_ns, std::int64_t stamp_to_t_ns, bool loop_overrun);
  ControlIntake& intake() { return intake_; }
  const ControlIntake& intake() const { return intake_; }
  void set_operator(const OperatorSample& op) { op_ = op; }
  // Copies the path (the curve must stay valid as long as it is in use: the node keeps its
  // own copy).
  void set_path(const PathBuffer& path) { path_ = path; }
  // The design surface for the next steps (design::DesignExchange::acquire(): the grid must stay
  // valid until the next call; nullptr: none).
  void set_design(const control::DesignInput& design) { design_ = design; }
  // Ends the intake and runs the control step on this cycle's inputs.
  const control::ControlOutputs& step();
  // The LIFT_VALVE_CMD of the last step (stamped now_ns), or nullptr in OFF (no frames).
  // AUTO: enabled with the spool command (neutral when not finite); STANDBY/FAULT: neutral.
  const can::Frame* valve_frame() const { return send_valve_ ? &valve_ : nullptr; }

  const control::ControlStep& control() const { return step_; }
  const control::ControlInputs& inputs() const { return intake_.inputs(); }
  const OperatorSample& operator_sample() const { return op_; }
  const PathBuffer& path() const { return path_; }

 private:
  ControlIntake intake_;
  control::ControlStep step_;
  can::RollingCounter valve_counter_;
  OperatorSample op_;
  PathBuffer path_;
  control::DesignInput design_;
  can::Frame valve_{};
  bool send_valve_ = false;
  std::int64_t now_ns_ = 0;
};

}  // namespace dozer::control_intake
