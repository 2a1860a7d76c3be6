// The real-time shell of dozer-control (DESIGN §7): one 5 ms cycle that drains the CAN transport
// and the NMEA source (UDP, TCP or serial: nmea_source.hpp) into the control node
// (control_intake::ControlNode: the intake's decoding rules, ControlStep and the valve frame —
// the same code the in-process closed loop runs), takes the DDS inputs handed in through
// SpscQueues (operator command, map-checked nominal path) and the design surface through a
// design::DesignExchange, sends the node's LIFT_VALVE_CMD
// every cycle the mode logic asks for it (AUTO: the command, STANDBY/FAULT: neutral, OFF:
// nothing), and pushes a Snapshot of the cycle into an SpscQueue for the non-RT publisher
// thread.
//
// Clocks: the loop runs on CLOCK_MONOTONIC [ns]; ControlStep times are monotonic seconds. CAN
// frames carry receive stamps on CLOCK_REALTIME (SocketCAN, UdpTunnel), converted per cycle.
//
// Real-time contract: after construction, cycle() and run() do not allocate, lock, log or throw
// (test/rt_loop_test.cpp counts allocations over 10 000 cycles with live loopback transports).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "dozer/can/transport.hpp"
#include "dozer/config/config.hpp"
#include "dozer/control/control_step.hpp"
#include "dozer/control_intake/node.hpp"
#include "dozer/design/exchange.hpp"
#include "dozer/geometry/worksite_frame.hpp"
#include "dozer/control_rt/map_mirror.hpp"
#include "dozer/control_rt/nmea_source.hpp"
#include "dozer/rt/periodic.hpp"
#include "dozer/rt/spsc_queue.hpp"

namespace dozer::control_intake {
// `rt.timeouts:` (each finite and > 0: `.inf`, NaN, 0 or a negative value is an error naming
// the file, key and value).
void read(const config::Node& n, SensorTimeouts& t);
}  // namespace dozer::control_intake

namespace dozer::control_rt {

// `rt:` section of config/control.yaml.
struct RtConfig {
  std::string can = "udp:29511:29510";  // open_transport(): "udp:BIND:PEER" | "socketcan:IF"
  // "udp:PORT:FROM_PORT" (127.0.0.1:PORT, from 127.0.0.1:FROM_PORT only) | "tcp:HOST:PORT"
  // (client, reconnects) | "serial:DEVICE:BAUD" (raw 8N1 tty): NmeaSource.
  std::string nmea = "udp:29520:29519";
  bool lock_memory = true;     // mlockall; a warning when not permitted
  int fifo_priority = 80;      // SCHED_FIFO priority of the loop thread, 0: normal scheduling
  int cpu = -1;                // pin the loop thread to this CPU, -1: no pinning
  geometry::GeodeticOrigin origin;  // WGS84 origin of I: the machine description's (not a key)
  double geoid_separation = 18.0;  // [m] used when a GGA leaves it empty
  double max_fix_distance = 20000.0;  // [m] a GGA farther from the origin of I is refused (IntakeConfig)
  double joystick_timeout = 0.08;  // [s] SafetyRxChecker timeout of OPERATOR_JOYSTICK (20 ms frames)
  control_intake::SensorTimeouts timeouts;  // [s] per signal: older is a fault (docs/control.md)
  control_intake::IntakeConfig intake() const {
    return {origin, geoid_separation, joystick_timeout, timeouts, max_fix_distance};
  }
};
void read(const config::Node& n, RtConfig& c);
// Throws std::invalid_argument naming the value when `nmea` is not one of the forms above (or
// a serial baud rate termios does not have).
void validate_nmea(const std::string& description);

using control_intake::OperatorSample;
using control_intake::PathBuffer;

// Input and transport counters (monotonic since start).
struct RxCounters {
  control_intake::IntakeCounters intake;  // frames and sentences as decoded
  control_intake::SignalAges ages;        // [s] per signal, of the cycle (not a counter)
  std::uint64_t nmea_datagrams = 0;       // datagrams, or stream reads
  std::uint64_t nmea_connects = 0, nmea_disconnects = 0, nmea_connect_failures = 0;  // tcp, serial
  std::uint64_t nmea_bytes = 0;
  std::uint64_t nmea_rejected_foreign_sender = 0;  // udp: datagrams not from the configured sender
  std::uint64_t valve_sent = 0, valve_send_failed = 0;
  std::uint64_t paths_taken = 0, operator_taken = 0, snapshots_dropped = 0;
  // The CAN transport's refusals (UDP tunnel: malformed datagrams, and datagrams from a sender
  // other than the configured peer, dropped before decoding).
  std::uint64_t can_rejected_datagrams = 0, can_rejected_foreign_sender = 0;
};

// One cycle as the publisher thread sees it. Plain data (SpscQueue needs trivially copyable).
struct Snapshot {
  std::uint64_t cycle = 0;
  std::int64_t mono_ns = 0;     // cycle wake-up, CLOCK_MONOTONIC
  std::int64_t real_ns = 0;     // same instant on CLOCK_REALTIME (message stamps)
  std::int64_t jitter_ns = 0;   // |wake − deadline| of this cycle
  std::int64_t compute_ns = 0;  // previous cycle's compute time
  std::uint64_t overruns = 0, skipped = 0;
  // ControlOutputs, flattened.
  std::uint8_t mode = 0, subtask = 0, gnss_quality = 0, localization = 0;
  std::uint32_t fault_flags = 0;
  bool send_valve = false, feedforward_enabled = false, feedforward_active = false;
  double valve = 0.0;
  double c_L_raw = 0.0, c_L_filtered = 0.0, alpha = 0.0, c_Ld = 0.0, slip_left = 0.0,
         slip_right = 0.0;
  double distance = 0.0, z_d = 0.0, zdot_d = 0.0, z_G = 0.0, dzG_ds = 0.0, z_edge = 0.0;
  double q_IV[4] = {1, 0, 0, 0};  // w, x, y, z
  double p_IV[3] = {}, v_IV[3] = {}, w_IV_V[3] = {}, a_IV_V[3] = {}, p_IE[3] = {};
  double q_IE[4] = {1, 0, 0, 0};
  double pose_cov[36] = {};
  double speed_V = 0.0;
  double obstacle_distance = 0.0;  // [m] +inf: none
  std::uint8_t design_state = 0;
  double z_design = 0.0, design_clearance = 0.0, design_lift = 0.0;  // [m] NaN: none
  // The newest valid, map-checked path taken into use (0: none yet): the newest lidar frame it
  // holds and the cycle that took it (real_ns of that cycle), both Unix ns.
  std::int64_t path_lidar_ns = 0, path_taken_ns = 0;
  RxCounters rx;
};

class RtLoop {
 public:
  using PathQueue = rt::SpscQueue<PathBuffer, 4>;
  // Opens the CAN transport and the NMEA socket (throws with the reason), allocates everything.
  RtLoop(const RtConfig& rt, const control::ControlParams& params);
  ~RtLoop();
  RtLoop(const RtLoop&) = delete;
  RtLoop& operator=(const RtLoop&) = delete;

  // DDS side (one producer thread each) and publisher side (one consumer thread).
  rt::SpscQueue<OperatorSample, 8>& operator_queue() { return operator_q_; }
  PathQueue& path_queue() { return path_q_; }
  // The design surface (docs/design.md): the wait-set thread publishes, each cycle takes the newest.
  design::DesignExchange& design_exchange() { return design_; }
  rt::SpscQueue<Snapshot, 256>& snapshot_queue() { return snapshot_q_; }

  // One cycle at `mono_ns` (CLOCK_MONOTONIC). jitter/compute/overruns go into the snapshot.
  void cycle(std::int64_t mono_ns,
             std::int64_t jitter_ns = 0,
             std::int64_t compute_ns = 0,
             std::uint64_t overruns = 0,
             std::uint64_t skipped = 0);
  // The periodic loop on absolute deadlines until `stop`; returns its timing statistics.
  rt::LoopStats run(const std::atomic<bool>& stop);

  const control::ControlStep& step() const { return node_.control(); }
  const RxCounters& counters() const { return rx_; }
  std::uint16_t nmea_port() const;  // udp: the bound local port; tcp: the remote port; serial: 0
  const NmeaSource& nmea() const { return *nmea_; }
  // The inputs the last cycle() handed to ControlStep (gnss_new / heading_new: that cycle decoded
  // a GGA / HDT; gnss and heading hold the newest).
  const control::ControlInputs& last_inputs() const { return node_.inputs(); }
  const can::Transport& transport() const { return *can_; }

 private:
  void drain_can();
  void drain_nmea(std::int64_t mono_ns);
  void send_valve();
  void push_snapshot(const control::ControlOutputs& out,
                     std::int64_t mono_ns,
                     std::int64_t real_ns,
                     std::int64_t jitter_ns,
                     std::int64_t compute_ns,
                     std::uint64_t overruns,
                     std::uint64_t skipped);

  RtConfig cfg_;
  control_intake::ControlNode node_;
  std::unique_ptr<can::Transport> can_;
  std::unique_ptr<NmeaSource> nmea_;
  std::array<char, 2048> nmea_buf_{};
  rt::SpscQueue<OperatorSample, 8> operator_q_;
  PathQueue path_q_;
  design::DesignExchange design_;
  rt::SpscQueue<Snapshot, 256> snapshot_q_;
  PathBuffer path_in_;    // scratch for draining
  OperatorSample op_in_;  // scratch for draining
  std::uint64_t cycles_ = 0;
  std::uint64_t last_overruns_ = 0;
  RxCounters rx_;
  Snapshot snap_;
  std::int64_t path_lidar_ns_ = 0, path_taken_ns_ = 0;  // Snapshot::path_lidar_ns, path_taken_ns
};

}  // namespace dozer::control_rt
