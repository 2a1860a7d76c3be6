// The RT loop body with live loopback transports: a peer UdpTunnel plays the machine's CAN nodes
// and a UDP socket plays the GNSS receiver. Start-up to STANDBY, engage to AUTO with valve
// frames that pass the valve driver's SafetyRxChecker, stale sensors → FAULT with neutral, and
// 10 000 cycles after start-up allocate nothing.
#include "dozer/control_rt/rt_loop.hpp"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <string>
#include <thread>

#include "dozer/can/messages.hpp"
#include "dozer/can/udp_tunnel.hpp"
#include "dozer/rt/alloc_hook.hpp"
#include "dozer/config/config.hpp"

namespace dozer::control_rt {
namespace {

constexpr std::uint16_t kLoopCan = 39611, kPeerCan = 39610, kNmea = 39620, kGnss = 39619;

class Machine {
 public:
  Machine() : tunnel_(can::UdpTunnelOptions{kPeerCan, kLoopCan, false, false}),
              checker_(can::SafetyRxConfig{can::spec::kLiftValveCommand.id, 50'000'000, 3}) {
    fd_ = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in local{};  // the GNSS receiver sends from its configured port (rt.nmea's FROM_PORT)
    local.sin_family = AF_INET;
    local.sin_port = htons(kGnss);
    local.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    EXPECT_EQ(::bind(fd_, reinterpret_cast<const sockaddr*>(&local), sizeof local), 0);
    to_.sin_family = AF_INET;
    to_.sin_port = htons(kNmea);
    to_.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  }
  ~Machine() { ::close(fd_); }

  // One 5 ms worth of sensor frames; a GNSS epoch every 20th call.
  void send_sensors() {
    can::Frame f;
    can::encode(can::AngularRate{}, f);
    tunnel_.send(f);
    can::Acceleration a;
    a.f_z = 9.81;
    can::encode(a, f);
    tunnel_.send(f);
    can::encode(can::TrackSpeed{}, f);
    tunnel_.send(f);
    can::HstPressure p;
    p.p_left_a = p.p_right_a = 3e6;
    p.p_left_b = p.p_right_b = 2.5e6;
    can::encode(p, f);
    tunnel_.send(f);
    can::BladeJoint b;
    b.q_lift = 0.1;
    can::encode(b, f);
    tunnel_.send(f);
    can::encode(can::SlopeSensor{}, f);
    tunnel_.send(f);
    if (n_ % 4 == 0) {  // the joystick node, in detent
      can::OperatorJoystick j;
      j.counter = joystick_.next();
      can::encode(j, f);
      tunnel_.send(f);
    }
    // The valve driver's status, echoing the newest command it accepted.
    can::LiftValveStatus st;
    st.state = can::ValveDriverState::kActive;
    st.last_command_counter = last_counter_;
    can::encode(st, f);
    tunnel_.send(f);
    if (++n_ % 20 == 0) send_gnss();
  }
  void send_gnss() {
    tod_ += 0.1;  // the epoch's time of fix moves on
    nmea::Gga g;
    g.time_of_day_s = tod_;
    g.has_position = true;
    g.lat_deg = 61.4981;
    g.lon_deg = 23.7610;
    g.quality = nmea::FixQuality::kRtkFixed;
    g.satellites = 14;
    g.hdop = 0.7;
    g.altitude_msl_m = 102.0;  // + geoid 18 m = the origin's 120 m
    g.geoid_separation_m = 18.0;
    nmea::Gst s;
    s.time_of_day_s = tod_;
    s.sigma_lat_m = s.sigma_lon_m = 0.01;
    s.sigma_alt_m = 0.02;
    nmea::Hdt h;
    h.heading_rad = 1.5707963267948966;  // east: yaw 0 in I
    std::size_t len = nmea::write(g, buf_);
    len += nmea::write(s, std::span<char>(buf_).subspan(len));
    len += nmea::write(h, std::span<char>(buf_).subspan(len));
    ::sendto(fd_, buf_.data(), len, 0, reinterpret_cast<const sockaddr*>(&to_), sizeof to_);
  }
  // Drains valve frames; returns how many, the newest decoded into `last`.
  int valve_frames(can::LiftValveCommand& last, std::int64_t real_now) {
    int n = 0;
    can::Frame f;
    while (tunnel_.receive(f)) {
      if (checker_.check(f, real_now) == can::SafetyVerdict::kAccepted &&
          can::decode(f, last) == can::DecodeStatus::kOk) {
        ++n;
        last_counter_ = last.counter;
      }
    }
    return n;
  }
  const can::SafetyRxCounters& checker() const { return checker_.counters(); }

 private:
  can::UdpTunnel tunnel_;
  can::SafetyRxChecker checker_;
  int fd_ = -1;
  sockaddr_in to_{};
  std::array<char, 512> buf_{};
  long n_ = 0;
  double tod_ = 3600.0;             // [s] UTC time of the GNSS epochs
  can::RollingCounter joystick_;
  std::uint8_t last_counter_ = 0;   // of the newest accepted LIFT_VALVE_CMD
};

std::int64_t real_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return ts.tv_sec * 1'000'000'000LL + ts.tv_nsec;
}

RtConfig test_config() {
  RtConfig c;
  c.can = "udp:" + std::to_string(kLoopCan) + ":" + std::to_string(kPeerCan);
  c.nmea = "udp:" + std::to_string(kNmea) + ":" + std::to_string(kGnss);
  // As relaxed as the mode logic's ages below (the test paces cycles by sleeps).
  auto& t = c.timeouts;
  t.ari = t.accs = t.ssi = t.blade_joint = t.hst_pressure = t.track_speed = t.valve_status = 0.5;
  t.gga = t.gst = t.hdt = 2.0;
  t.valve_counter_window = 0.07;  // under the counter's 80 ms wrap
  c.joystick_timeout = 0.5;
  return c;
}

void pace() { std::this_thread::sleep_for(std::chrono::microseconds(1000)); }

TEST(RtLoop, StandbyEngageFaultOverLoopbackAndNoAllocationInTheLoop) {
  Machine machine;
  // Age limits relaxed to 0.5 s: the test runs cycles back to back on a shared machine, where a
  // 1 ms sleep can take tens of ms; it checks the protocol and allocation paths, not scheduling.
  control::ControlParams params;
  params.modes.max_age_imu = params.modes.max_age_can = 0.5;
  params.localization.gnss_timeout = 2.0;
  RtLoop loop(test_config(), params);
  can::LiftValveCommand cmd;
  Snapshot snap;

  // Start-up: 1.5 s of sensors at a 1 ms pace (each call is one cycle).
  for (int k = 0; k < 1500; ++k) {
    machine.send_sensors();
    loop.cycle(rt::monotonic_ns());
    machine.valve_frames(cmd, real_ns());
    pace();
  }
  EXPECT_EQ(loop.step().output().mode, control::Mode::kStandby);
  EXPECT_EQ(loop.step().output().localization, control::LocStatus::kOk);
  EXPECT_GT(loop.counters().intake.gga, 60u);
  EXPECT_EQ(loop.counters().intake.can_decode_rejected, 0u);
  EXPECT_FALSE(cmd.enable);                      // STANDBY: neutral frames
  EXPECT_DOUBLE_EQ(cmd.spool, 0.0);
  EXPECT_EQ(cmd.mode, can::ControlMode::kStandby);
  EXPECT_GT(machine.checker().accepted, 1000u);  // counter + CRC valid every cycle
  EXPECT_EQ(machine.checker().corrupt + machine.checker().repeated + machine.checker().skipped, 0u);

  // Engage through the DDS-side queue: a fresh edge, and the operator station's heartbeat (a
  // command with a new stamp every 50 ms) from then on.
  OperatorSample op;
  op.seq = 1;
  op.op.engage = true;
  op.op.engage_edges = 1;
  std::int64_t last_heartbeat = 0;
  const auto heartbeat = [&] {
    const std::int64_t now = rt::monotonic_ns();
    if (now - last_heartbeat < 50'000'000) return;
    ++op.seq;
    op.op.t_stamp = static_cast<double>(now) * 1e-9;
    ASSERT_TRUE(loop.operator_queue().try_push(op));
    last_heartbeat = now;
  };
  heartbeat();

  // A design surface loaded (docs/design.md): a plane 2 m below the edge, and a second one
  // (1.5 m below) rasterised now and swapped in half-way through the cycles below — the swap
  // itself (DesignExchange::publish) and the loop's lookups allocate nothing.
  const Eigen::Vector3d e0 = loop.step().output().p_IE_I;
  auto plane = [&](double below) {
    design::Tin t;
    t.name = "pad";
    const double z = e0.z() - below;
    t.p_I = {{e0.x() - 200, e0.y() - 200, z}, {e0.x() + 200, e0.y() - 200, z},
             {e0.x() + 200, e0.y() + 200, z}, {e0.x() - 200, e0.y() + 200, z}};
    t.faces = {{0, 1, 2}, {0, 2, 3}};
    return t;
  };
  design::DesignExchange& designs = loop.design_exchange();
  design::DesignGrid* first = designs.writable();
  first->build(plane(2.0), {0.5, 1u << 22}, 1);
  designs.publish(first, static_cast<double>(rt::monotonic_ns()) * 1e-9);
  loop.cycle(rt::monotonic_ns());  // the loop holds the first
  design::DesignGrid* second = designs.writable();
  ASSERT_NE(second, first);
  second->build(plane(1.5), {0.5, 1u << 22}, 2);

  // 10 000 cycles after start-up: no allocation anywhere in the process (peer included).
  const std::uint64_t before = rt::allocation_count();
  int frames = 0;
  for (int k = 0; k < 10000; ++k) {
    if (k == 5000) designs.publish(second, static_cast<double>(rt::monotonic_ns()) * 1e-9);
    heartbeat();
    if (k % 5 == 0) machine.send_sensors();
    loop.cycle(rt::monotonic_ns());
    frames += machine.valve_frames(cmd, real_ns());
    if (k % 5 == 0) pace();
    loop.snapshot_queue().drain_latest(snap);
  }
  EXPECT_EQ(rt::allocation_count() - before, 0u);
  EXPECT_GT(frames, 9000);
  EXPECT_EQ(loop.step().output().mode, control::Mode::kAutoLoading);
  EXPECT_TRUE(cmd.enable);
  EXPECT_EQ(cmd.mode, can::ControlMode::kAutoLoading);
  EXPECT_EQ(snap.mode, static_cast<std::uint8_t>(control::Mode::kAutoLoading));
  EXPECT_EQ(snap.design_state, static_cast<std::uint8_t>(control::DesignState::kGuarding));
  EXPECT_NEAR(snap.z_design, e0.z() - 1.5, 1e-3);  // the second design is the one in use

  // A nominal path the map check rejected: feedforward dropped, FAULT_PATH_REJECTED reported,
  // automatic control continues; the same path accepted turns the feedforward on.
  // n cycles with fresh sensor frames; snap holds the newest snapshot.
  auto cycles_with_sensors = [&](int n) {
    for (int k = 0; k < n; ++k) {
      heartbeat();
      machine.send_sensors();
      loop.cycle(rt::monotonic_ns());
      machine.valve_frames(cmd, real_ns());
      loop.snapshot_queue().drain_latest(snap);
      pace();
    }
  };
  PathBuffer path;
  const spline::Segment flat{0.0, 0.0, 0.0, 0.0, 0.0};
  ASSERT_TRUE(path.curve.assign(&flat, 1, 50.0));
  path.valid = true;
  path.rejected = true;
  path.t_fit = static_cast<double>(rt::monotonic_ns()) * 1e-9;
  ASSERT_TRUE(loop.path_queue().try_push(path));
  cycles_with_sensors(20);
  EXPECT_NE(snap.fault_flags & control::fault::kPathRejected, 0u);
  EXPECT_FALSE(snap.feedforward_active);
  EXPECT_EQ(snap.mode, static_cast<std::uint8_t>(control::Mode::kAutoLoading));
  path.rejected = false;
  path.t_fit = static_cast<double>(rt::monotonic_ns()) * 1e-9;
  ASSERT_TRUE(loop.path_queue().try_push(path));
  cycles_with_sensors(20);
  EXPECT_EQ(snap.fault_flags & control::fault::kPathRejected, 0u);
  EXPECT_TRUE(snap.feedforward_active);

  // Sensor frames stop: FAULT once they are older than max_age (0.5 s here), valve neutral.
  const std::int64_t stop_ns = rt::monotonic_ns();
  while (loop.step().output().mode != control::Mode::kFault &&
         rt::monotonic_ns() - stop_ns < 3'000'000'000) {
    heartbeat();
    loop.cycle(rt::monotonic_ns());
    machine.valve_frames(cmd, real_ns());
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_GE(rt::monotonic_ns() - stop_ns, 450'000'000);  // not before the age limit (less the last pace)
  loop.cycle(rt::monotonic_ns());
  machine.valve_frames(cmd, real_ns());
  EXPECT_EQ(loop.step().output().mode, control::Mode::kFault);
  EXPECT_FALSE(cmd.enable);
  EXPECT_DOUBLE_EQ(cmd.spool, 0.0);
  EXPECT_EQ(cmd.mode, can::ControlMode::kFault);
}

// Timeouts are finite and > 0: `.inf` would be "never stale" (issue 12). The error names the key
// and the value.
TEST(RtConfig, TimeoutsMustBeFinite) {
  for (const char* bad : {".inf", "0", "-0.1"}) {
    for (const char* key : {"joystick_timeout: ", "timeouts: {ari: ", "timeouts: {gga: ", "timeouts: {valve_status: "}) {
      const std::string k(key);
      const std::string yaml = k + bad + (k.find('{') != std::string::npos ? "}" : "") + "\n";
      try {
        config::load_string<RtConfig>(yaml, "control.yaml");
        ADD_FAILURE() << yaml << " accepted";
      } catch (const config::Error& e) {
        EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("finite"), std::string::npos) << e.what();
      }
    }
  }
  const auto c = config::load_string<RtConfig>("timeouts: {ari: 0.03, hdt: 0.5}\n");
  EXPECT_DOUBLE_EQ(c.timeouts.ari, 0.03);
  EXPECT_DOUBLE_EQ(c.intake().timeouts.hdt, 0.5);
  EXPECT_THROW(config::load_string<control::ControlParams>("modes:\n  max_age_imu: .inf\n"), config::Error);
  EXPECT_THROW(config::load_string<control::ControlParams>("modes:\n  max_age_can: .inf\n"), config::Error);
}

TEST(RtConfig, NmeaDescriptions) {
  EXPECT_NO_THROW(validate_nmea("udp:29520:29519"));
  EXPECT_THROW(validate_nmea("udp:29520"), std::invalid_argument);  // the sender's port is required
  EXPECT_NO_THROW(validate_nmea("tcp:127.0.0.1:2101"));
  EXPECT_NO_THROW(validate_nmea("serial:/dev/ttyS0:115200"));
  EXPECT_THROW(validate_nmea("udp:0:29519"), std::invalid_argument);
  EXPECT_THROW(validate_nmea("udp:70000"), std::invalid_argument);
  EXPECT_THROW(validate_nmea("serial:/dev/ttyS0"), std::invalid_argument);
  EXPECT_THROW(validate_nmea("file:x"), std::invalid_argument);
}

}  // namespace
}  // namespace dozer::control_rt
