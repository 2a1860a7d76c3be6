// Parity of the two ways dozer-control takes its sensor inputs (issue 11 item 6): the simulator's
// encoded CAN frames and NMEA sentences for the first seconds of the gentle scenario go (a)
// straight into a ControlIntake, as the in-process closed loop feeds it, and (b) over the UDP CAN
// tunnel and an NMEA datagram socket on loopback into a live control_rt::RtLoop. Both must hand
// the controller the same values: every IMU sample, the held CAN signals, the joystick, every
// GNSS fix and heading. Stamps are not compared: the RT side stamps frames on receipt (its own
// clock), the in-process side carries the simulator's.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <string>
#include <vector>

#include "dozer/can/messages.hpp"
#include "dozer/can/udp_tunnel.hpp"
#include "dozer/control_intake/intake.hpp"
#include "dozer/control_rt/rt_loop.hpp"
#include "dozer/rt/periodic.hpp"
#include "dozer/sim/runner.hpp"

namespace dozer::closedloop {
namespace {

constexpr std::uint16_t kLoopCan = 39711, kPeerCan = 39710, kNmea = 39720, kGnss = 39719;

// One runner step's encoded output.
struct StepOutput : sim::SimSink {
  std::vector<can::Frame> frames;
  std::string nmea;
  void on_can_frame(const can::Frame& f) override { frames.push_back(f); }
  void on_nmea(std::string_view s) override { nmea.append(s); }
};

// The values the controller takes, collected over one simulator step.
struct Taken {
  std::vector<control::ImuSample> imu;
  std::vector<control::GnssFix> fixes;
  std::vector<double> headings;
  control::CanValues can;
};

void collect(const control::ControlInputs& in, Taken& out) {
  for (int k = 0; k < in.imu_count; ++k) out.imu.push_back(in.imu[static_cast<std::size_t>(k)]);
  if (in.gnss_new) out.fixes.push_back(in.gnss);
  if (in.heading_new) out.headings.push_back(in.heading.yaw_I);
  out.can = in.can;
}

void expect_same(const Taken& a, const Taken& b, int step) {
  SCOPED_TRACE("step " + std::to_string(step));
  ASSERT_EQ(a.imu.size(), b.imu.size());
  for (std::size_t k = 0; k < a.imu.size(); ++k) {
    EXPECT_EQ(a.imu[k].m.w_V, b.imu[k].m.w_V);
    EXPECT_EQ(a.imu[k].m.f_V, b.imu[k].m.f_V);
  }
  ASSERT_EQ(a.fixes.size(), b.fixes.size());
  for (std::size_t k = 0; k < a.fixes.size(); ++k) {
    EXPECT_EQ(a.fixes[k].p_IA_I, b.fixes[k].p_IA_I);
    EXPECT_EQ(a.fixes[k].sigma_enu, b.fixes[k].sigma_enu);
    EXPECT_EQ(a.fixes[k].quality, b.fixes[k].quality);
  }
  EXPECT_EQ(a.headings, b.headings);
  EXPECT_EQ(a.can.beta, b.can.beta);
  EXPECT_EQ(a.can.beta_rate, b.can.beta_rate);
  EXPECT_EQ(a.can.dp_left, b.can.dp_left);
  EXPECT_EQ(a.can.dp_right, b.can.dp_right);
  EXPECT_EQ(a.can.omega_left, b.can.omega_left);
  EXPECT_EQ(a.can.omega_right, b.can.omega_right);
  EXPECT_EQ(a.can.joystick, b.can.joystick);
}

TEST(IntakeParity, InProcessIntakeAndTheRtLoopTakeTheSameInputsFromTheSimulatorsStream) {
  const std::string root = DOZER_SOURCE_DIR;
  sim::RunnerInputs inputs = sim::load_runner_inputs(root + "/config/scenarios/gentle.yaml",
                                                     root + "/config/machine/dh13k.yaml");
  sim::RunnerOptions ro;
  ro.encode = true;
  ro.lidar = sim::LidarMode::kOff;
  ro.duration = 6.0;
  StepOutput bus;
  sim::Runner runner(inputs, ro, &bus);

  control_rt::RtConfig cfg;
  cfg.can = "udp:" + std::to_string(kLoopCan) + ":" + std::to_string(kPeerCan);
  cfg.nmea = "udp:" + std::to_string(kNmea) + ":" + std::to_string(kGnss);
  // The comparison is of decoding, not of timing: the RT side stamps frames on receipt, so a
  // test thread descheduled between two sends (a loaded machine) would age a gyro sample past
  // its 50 ms ARI timeout on that side only. Timeouts of 5 s take wall-clock scheduling out of it
  // (both sides use the same config; the timeout rules have their own tests in intake_test).
  for (double* t : {&cfg.timeouts.ari, &cfg.timeouts.accs, &cfg.timeouts.ssi, &cfg.timeouts.blade_joint,
                    &cfg.timeouts.hst_pressure, &cfg.timeouts.track_speed, &cfg.timeouts.valve_status,
                    &cfg.timeouts.gga, &cfg.timeouts.gst, &cfg.timeouts.hdt}) {
    *t = 5.0;
  }
  cfg.joystick_timeout = 5.0;
  control_rt::RtLoop loop(cfg, control::ControlParams{});
  control_intake::ControlIntake direct(cfg.intake());

  can::UdpTunnel machine(can::UdpTunnelOptions{kPeerCan, kLoopCan, false, false});
  const int gnss_fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(gnss_fd, 0);
  sockaddr_in from{};  // the loop takes NMEA from its configured sender port only
  from.sin_family = AF_INET;
  from.sin_port = htons(kGnss);
  from.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(gnss_fd, reinterpret_cast<const sockaddr*>(&from), sizeof from), 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(kNmea);
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);

  std::uint64_t frames_sent = 0, nmea_sent = 0;
  std::size_t fixes = 0, imu = 0, joystick_frames = 0;
  int step = 0;
  while (!runner.finished()) {
    bus.frames.clear();
    bus.nmea.clear();
    runner.step();
    const double t = runner.time();
    // (a) in-process.
    Taken a;
    direct.begin_cycle(t, runner.stamp_ns(t), -ro.epoch_ns);
    for (const can::Frame& f : bus.frames) direct.on_can_frame(f);
    if (!bus.nmea.empty()) direct.on_nmea(bus.nmea, true);
    direct.end_cycle();
    collect(direct.inputs(), a);
    // (b) over loopback, cycling the loop until everything sent has been received.
    for (const can::Frame& f : bus.frames) {
      ASSERT_EQ(machine.send(f), can::SendStatus::kOk);
      joystick_frames += f.id == can::spec::kOperatorJoystick.id ? 1 : 0;
    }
    frames_sent += bus.frames.size();
    if (!bus.nmea.empty()) {
      ASSERT_EQ(::sendto(gnss_fd, bus.nmea.data(), bus.nmea.size(), 0,
                         reinterpret_cast<const sockaddr*>(&to), sizeof to),
                static_cast<ssize_t>(bus.nmea.size()));
      ++nmea_sent;
    }
    Taken b;
    for (int k = 0; k < 2000; ++k) {
      // The cycle's time 50 ms ahead of now: a thread preempted between taking its cycle time and
      // reading the socket (a loaded machine) would otherwise see frames received after it as
      // stamped ahead (> 10 ms) and refuse them on this side only. Decoding is what is compared;
      // the future-stamp rule has its own tests (intake_test).
      loop.cycle(rt::monotonic_ns() + 50'000'000);
      collect(loop.last_inputs(), b);
      if (loop.counters().intake.can_frames == frames_sent &&
          loop.counters().nmea_datagrams == nmea_sent)
        break;
    }
    ASSERT_EQ(loop.counters().intake.can_frames, frames_sent);
    ASSERT_EQ(loop.counters().nmea_datagrams, nmea_sent);
    expect_same(a, b, step);
    EXPECT_EQ(loop.counters().intake.future, 0u) << "frames the RT loop refused as stamped ahead";
    fixes += a.fixes.size();
    imu += a.imu.size();
    if (HasFatalFailure() || HasNonfatalFailure()) break;
    ++step;
  }
  ::close(gnss_fd);
  // The stream held what it should: 6 s of IMU at 200 Hz, GNSS at 10 Hz, the joystick node.
  EXPECT_GE(imu, 1195u);
  EXPECT_GE(fixes, 59u);
  EXPECT_GT(joystick_frames, 0u);
  EXPECT_EQ(loop.counters().intake.can_decode_rejected, direct.counters().can_decode_rejected);
  EXPECT_EQ(loop.counters().intake.joy_accepted, direct.counters().joy_accepted);
  EXPECT_EQ(direct.counters().nmea_rejected, 0u);
}

}  // namespace
}  // namespace dozer::closedloop
