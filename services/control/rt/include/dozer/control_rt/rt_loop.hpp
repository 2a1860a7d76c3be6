// The real-time shell of dozer-control (DESIGN §7, issue 5 item 6–7): one 5 ms cycle that drains
// the CAN transport (IMU ARI/ACCS, track speed, HST pressure, blade joint, operator joystick
// through a SafetyRxChecker) and the NMEA source (UDP, TCP or serial: nmea_source.hpp; GGA, GST,
// HDT; WGS84 → I), takes the DDS
// inputs handed in through SpscQueues (operator command, map-checked nominal path), runs
// control::ControlStep, sends LIFT_VALVE_CMD (rolling counter + CRC) every cycle the mode logic
// asks for it (AUTO: the command, STANDBY/FAULT: neutral, OFF: nothing), and pushes a Snapshot of
// the cycle into an SpscQueue for the non-RT publisher thread.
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

#include "dozer/can/messages.hpp"
#include "dozer/can/safety.hpp"
#include "dozer/can/transport.hpp"
#include "dozer/config/config.hpp"
#include "dozer/control/control_step.hpp"
#include "dozer/geometry/worksite_frame.hpp"
#include "dozer/control_rt/map_mirror.hpp"
#include "dozer/control_rt/nmea_source.hpp"
#include "dozer/nmea/nmea.hpp"
#include "dozer/rt/periodic.hpp"
#include "dozer/rt/spsc_queue.hpp"

namespace dozer::control_rt {

// `rt:` section of config/control.yaml.
struct RtConfig {
  std::string can = "udp:29511:29510";  // open_transport(): "udp:BIND:PEER" | "socketcan:IF"
  // "udp:PORT" (127.0.0.1:PORT) | "tcp:HOST:PORT" (client, reconnects) | "serial:DEVICE:BAUD"
  // (raw 8N1 tty): NmeaSource.
  std::string nmea = "udp:29520";
  bool lock_memory = true;     // mlockall; a warning when not permitted
  int fifo_priority = 80;      // SCHED_FIFO priority of the loop thread, 0: normal scheduling
  int cpu = -1;                // pin the loop thread to this CPU, -1: no pinning
  geometry::GeodeticOrigin origin;  // WGS84 origin of I: the machine description's (not a key)
  double geoid_separation = 18.0;  // [m] used when a GGA leaves it empty
  double joystick_timeout = 0.1;   // [s] SafetyRxChecker timeout of OPERATOR_JOYSTICK
};
void read(const config::Node& n, RtConfig& c);
// Throws std::invalid_argument naming the value when `nmea` is not one of the forms above (or
// a serial baud rate termios does not have).
void validate_nmea(const std::string& description);

struct OperatorSample {
  std::uint64_t seq = 0;
  control::OperatorInput op;
  bool operator==(const OperatorSample&) const = default;
};

// Rejected-input counters (monotonic since start).
struct RxCounters {
  std::uint64_t can_frames = 0, can_unknown = 0, can_decode_rejected = 0;
  std::array<std::uint64_t, 6> can_by_status{};  // can::DecodeStatus
  std::uint64_t imu_overflow = 0;                // IMU samples beyond ControlInputs::kMaxImu
  std::uint64_t joy_accepted = 0, joy_corrupt = 0, joy_stale = 0, joy_repeated = 0,
                joy_skipped = 0, joy_wrong = 0;
  std::uint64_t nmea_datagrams = 0, nmea_accepted = 0, nmea_rejected = 0;  // datagrams: or stream reads
  std::uint64_t nmea_connects = 0, nmea_disconnects = 0, nmea_connect_failures = 0;  // tcp, serial
  std::uint64_t nmea_bytes = 0;
  std::uint64_t gga = 0, gst = 0, hdt = 0;
  std::uint64_t valve_sent = 0, valve_send_failed = 0;
  std::uint64_t paths_taken = 0, operator_taken = 0, snapshots_dropped = 0;
};

// One cycle as the publisher thread sees it. Plain data (SpscQueue needs trivially copyable).
struct Snapshot {
  std::uint64_t cycle = 0;
  std::int64_t mono_ns = 0;   // cycle wake-up, CLOCK_MONOTONIC
  std::int64_t real_ns = 0;   // same instant on CLOCK_REALTIME (message stamps)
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
  RxCounters rx;
};

class RtLoop {
 public:
  // Opens the CAN transport and the NMEA socket (throws with the reason), allocates everything.
  RtLoop(const RtConfig& rt, const control::ControlParams& params);
  ~RtLoop();
  RtLoop(const RtLoop&) = delete;
  RtLoop& operator=(const RtLoop&) = delete;

  // DDS side (one producer thread each) and publisher side (one consumer thread).
  rt::SpscQueue<OperatorSample, 8>& operator_queue() { return operator_q_; }
  rt::SpscQueue<PathBuffer, 4>& path_queue() { return path_q_; }
  rt::SpscQueue<Snapshot, 256>& snapshot_queue() { return snapshot_q_; }

  // One cycle at `mono_ns` (CLOCK_MONOTONIC). jitter/compute/overruns go into the snapshot.
  void cycle(std::int64_t mono_ns, std::int64_t jitter_ns = 0, std::int64_t compute_ns = 0,
             std::uint64_t overruns = 0, std::uint64_t skipped = 0);
  // The periodic loop on absolute deadlines until `stop`; returns its timing statistics.
  rt::LoopStats run(const std::atomic<bool>& stop);

  const control::ControlStep& step() const { return step_; }
  const RxCounters& counters() const { return rx_; }
  std::uint16_t nmea_port() const;  // udp: the bound local port; tcp: the remote port; serial: 0
  const NmeaSource& nmea() const { return *nmea_; }
  // The inputs the last cycle() handed to ControlStep (gnss_new / heading_new: that cycle decoded
  // a GGA / HDT; gnss and heading hold the newest).
  const control::ControlInputs& last_inputs() const { return in_; }
  const can::Transport& transport() const { return *can_; }

 private:
  void drain_can(std::int64_t real_ns, std::int64_t real_to_mono_ns);
  void on_frame(const can::Frame& f, std::int64_t real_ns, std::int64_t real_to_mono_ns);
  void drain_nmea(std::int64_t mono_ns);
  void on_sentence(std::string_view line);
  void send_valve(const control::ControlOutputs& out, std::int64_t real_ns);
  void push_snapshot(const control::ControlOutputs& out, std::int64_t mono_ns, std::int64_t real_ns,
                     std::int64_t jitter_ns, std::int64_t compute_ns, std::uint64_t overruns,
                     std::uint64_t skipped);

  RtConfig cfg_;
  control::ControlStep step_;
  geometry::WorksiteFrame frame_;
  std::unique_ptr<can::Transport> can_;
  std::unique_ptr<NmeaSource> nmea_;
  nmea::LineSplitter splitter_;
  nmea::Parser parser_;
  std::array<char, 2048> nmea_buf_{};
  can::SafetyRxChecker joystick_;
  can::RollingCounter valve_counter_;
  rt::SpscQueue<OperatorSample, 8> operator_q_;
  rt::SpscQueue<PathBuffer, 4> path_q_;
  rt::SpscQueue<Snapshot, 256> snapshot_q_;
  PathBuffer path_;        // the path in use (curve_ points into it)
  PathBuffer path_in_;     // scratch for draining
  OperatorSample op_;
  control::ControlInputs in_;
  Eigen::Vector3d gyro_ = Eigen::Vector3d::Zero();
  bool have_gyro_ = false;
  Eigen::Vector3d gst_sigma_ = Eigen::Vector3d::Zero();
  double t_ = 0.0;  // [s] this cycle, monotonic
  std::uint64_t cycles_ = 0;
  std::uint64_t last_overruns_ = 0;
  RxCounters rx_;
  Snapshot snap_;
};

}  // namespace dozer::control_rt
