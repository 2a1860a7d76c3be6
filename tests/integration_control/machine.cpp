// control_itest_machine: plays dozer-sim's side for the dozer-control integration test, in the
// test's network namespace. The `flat` scenario reduced to what control sees: level ground, the
// machine at rest for 2 s, then accelerating at 0.2 m/s² to 0.4 m/s and driving east (yaw 0 in I).
// It sends the sensor frames on the CAN tunnel (ARI + ACCS every 5 ms, track speed, HST
// pressure, blade joint, SSI and the valve driver's status every 10 ms, the joystick every 20 ms) and GGA/GST/HDT at 10 Hz on UDP, reads LIFT_VALVE_CMD
// through a SafetyRxChecker, and on DDS reads VehicleState / ControlStatus and publishes the
// OperatorCommand. Phases print one line each (the test matches them):
//   ready after T s: mode=STANDBY localization=OK
//   rates: vehicle_state=R Hz control_status=R Hz over 2 s
//   engaged after T s: mode=AUTO_LOADING valve accepted=N rejected=M enable=1 spool=S
//   path rejected after T s: fault_flags=F feedforward_active=0 mode=2
//   fault after T s: mode=FAULT valve enable=0 spool=S
//   loop: jitter_us=J compute_us=C overruns=N
//   done
// Exit 0 when every phase passed, 1 on a timeout (with a "FAIL ..." line).
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "dozer/can/messages.hpp"
#include "dozer/can/safety.hpp"
#include "dozer/can/udp_tunnel.hpp"
#include "dozer/geometry/worksite_frame.hpp"
#include "dozer/control/traction.hpp"
#include "dozer/dds/endpoint.hpp"
#include "dozer/dds/participant.hpp"
#include "dozer/dds/time.hpp"
#include "dozer/nmea/nmea.hpp"
#include "dozer/rt/periodic.hpp"
#include "dozer/maptile/msg.hpp"
#include "dozer/spline/msg.hpp"
#include "dozer_msgs/msg/ControlStatusPubSubTypes.h"
#include "dozer_msgs/msg/MapTilePubSubTypes.h"
#include "dozer_msgs/msg/NominalPathPubSubTypes.h"
#include "dozer_msgs/msg/OperatorCommandPubSubTypes.h"
#include "dozer_msgs/msg/VehicleStatePubSubTypes.h"

namespace {

namespace msg = dozer_msgs::msg;

struct Plant {
  double t = 0.0, x = 0.0, v = 0.0, a = 0.0;
  void step(double dt) {
    a = t < 2.0 ? 0.0 : (v < 0.4 ? 0.2 : 0.0);
    x += v * dt + 0.5 * a * dt * dt;
    v = std::min(0.4, v + a * dt);
    t += dt;
  }
};

double real_s() { return static_cast<double>(dozer::dds::now_ns()) * 1e-9; }

}  // namespace

int main() {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  dozer::can::UdpTunnel tunnel(dozer::can::UdpTunnelOptions{29510, 29511, false, false});
  dozer::can::SafetyRxChecker valve(dozer::can::SafetyRxConfig{dozer::can::spec::kLiftValveCommand.id, 50'000'000, 3});
  const int nmea_fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in from{};  // dozer-sim's NMEA port: control's rt.nmea (udp:29520:29519) takes this sender only
  from.sin_family = AF_INET;
  from.sin_port = htons(29519);
  from.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::bind(nmea_fd, reinterpret_cast<const sockaddr*>(&from), sizeof from) != 0) {
    std::perror("control_itest_machine: bind 127.0.0.1:29519");
    return 1;
  }
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(29520);
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const dozer::geometry::WorksiteFrame frame(dozer::machine::MachineDescription{}.origin);
  const Eigen::Vector3d r_VA(-1.0, 0.5, 2.2);  // LocalizationParams default lever arm
  const double wheel_r = dozer::control::DriveParams{}.wheel_radius;

  dozer::dds::ParticipantOptions po;
  po.name = "control_itest_machine";
  dozer::dds::Participant participant(po);
  dozer::dds::Reader<msg::VehicleStatePubSubType> vs_reader(participant, "rt/dozer/state/vehicle",
                                                     "vehicle_state");
  dozer::dds::Reader<msg::ControlStatusPubSubType> cs_reader(participant, "rt/dozer/control/status",
                                                      "control_status");
  dozer::dds::Writer<msg::OperatorCommandPubSubType> op_writer(participant, "rt/dozer/operator/command",
                                                        "operator_command");

  dozer::dds::Writer<msg::MapTilePubSubType> tile_writer(participant, "rt/dozer/map/tiles",
                                                         "map_tiles");
  dozer::dds::Writer<msg::NominalPathPubSubType> path_writer(
      participant, "rt/dozer/reference/nominal_path", "nominal_path");

  enum class Phase { kReady, kRates, kEngage, kRun, kFault, kDone } phase = Phase::kReady;
  Plant plant;
  msg::VehicleState vs;
  msg::ControlStatus cs;
  std::uint8_t mode = 255, loc = 255;
  long vs_count = 0, cs_count = 0;
  dozer::can::LiftValveCommand cmd;
  long valve_accepted = 0;
  double last_valve_t = 0.0;               // [s] wall time of the newest accepted command
  dozer::can::RollingCounter joystick_counter;
  bool sensors_on = true;
  bool path_sent = false, path_published = false;
  double path_delay_t0 = 0.0;
  double phase_t0 = real_s();
  const double start = phase_t0;
  bool op_engage = false;   // the operator station: disengaged until the engage phase
  std::uint64_t op_seq = 0;
  double op_last = -1.0;    // [s] real_s() of the last OperatorCommand written
  std::array<char, 512> buf{};
  dozer::rt::PeriodicTimer timer(5'000'000);
  timer.start();
  long cycle = 0;
  int rc = 0;
  while (phase != Phase::kDone) {
    timer.wait();
    ++cycle;
    plant.step(0.005);
    if (sensors_on) {
      dozer::can::Frame f;
      dozer::can::encode(dozer::can::AngularRate{}, f);
      tunnel.send(f);
      dozer::can::Acceleration acc;
      acc.f_x = plant.a;
      acc.f_z = 9.81;
      dozer::can::encode(acc, f);
      tunnel.send(f);
      if (cycle % 2 == 0) {
        dozer::can::TrackSpeed ts;
        ts.w_left = ts.w_right = plant.v * 1.05 / wheel_r;
        dozer::can::encode(ts, f);
        tunnel.send(f);
        dozer::can::HstPressure p;
        p.p_left_a = p.p_right_a = 8e6;
        p.p_left_b = p.p_right_b = 2.5e6;
        dozer::can::encode(p, f);
        tunnel.send(f);
        dozer::can::BladeJoint b;
        b.q_lift = 0.1;
        dozer::can::encode(b, f);
        tunnel.send(f);
        dozer::can::SlopeSensor ssi;
        dozer::can::encode(ssi, f);
        tunnel.send(f);
        // The valve driver's status: following while commands arrive, neutral-timeout before.
        dozer::can::LiftValveStatus st;
        // (Judged on the newest accepted command's time, not on valve_accepted: the engage phase
        // restarts that count, and a driver does not report a timeout because a test counts.)
        st.state = last_valve_t > 0.0 && real_s() - last_valve_t < 0.1 ? dozer::can::ValveDriverState::kActive
                                                                        : dozer::can::ValveDriverState::kNeutralTimeout;
        st.last_command_counter = cmd.counter;
        dozer::can::encode(st, f);
        tunnel.send(f);
      }
      if (cycle % 4 == 0) {  // the operator's joystick node, lever in detent
        dozer::can::OperatorJoystick j;
        j.counter = joystick_counter.next();
        dozer::can::encode(j, f);
        tunnel.send(f);
      }
      if (cycle % 20 == 0) {
        const Eigen::Vector3d ant(plant.x + r_VA.x(), r_VA.y(), r_VA.z());
        const Eigen::Vector3d llh = frame.to_geodetic(ant);
        const double tod = std::fmod(real_s(), 86400.0);
        dozer::nmea::Gga g;
        g.time_of_day_s = tod;
        g.has_position = true;
        g.lat_deg = llh.x();
        g.lon_deg = llh.y();
        g.quality = dozer::nmea::FixQuality::kRtkFixed;
        g.satellites = 16;
        g.hdop = 0.7;
        g.altitude_msl_m = llh.z() - 18.0;
        g.geoid_separation_m = 18.0;
        dozer::nmea::Gst s;
        s.time_of_day_s = tod;
        s.sigma_lat_m = s.sigma_lon_m = 0.01;
        s.sigma_alt_m = 0.02;
        dozer::nmea::Hdt h;
        h.heading_rad = M_PI / 2.0;  // east
        std::size_t n = dozer::nmea::write(g, buf);
        n += dozer::nmea::write(s, std::span<char>(buf).subspan(n));
        n += dozer::nmea::write(h, std::span<char>(buf).subspan(n));
        ::sendto(nmea_fd, buf.data(), n, 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
      }
    }
    dozer::can::Frame rx;
    while (tunnel.receive(rx)) {
      if (rx.id != dozer::can::spec::kLiftValveCommand.id) continue;
      if (valve.check(rx, dozer::dds::now_ns()) == dozer::can::SafetyVerdict::kAccepted &&
          dozer::can::decode(rx, cmd) == dozer::can::DecodeStatus::kOk) {
        ++valve_accepted;
        last_valve_t = real_s();
      }
    }
    while (vs_reader.take(vs)) {
      ++vs_count;
      loc = vs.localization_status();
    }
    while (cs_reader.take(cs)) {
      ++cs_count;
      mode = cs.mode();
    }
    const double now = real_s(), in_phase = now - phase_t0;
    const auto rejected = valve.counters().corrupt + valve.counters().repeated +
                          valve.counters().skipped + valve.counters().wrong_frame;
    // The operator station's heartbeat (docs/control.md "Operator contract"): 10 Hz, seq + 1,
    // stamp now; disengaged until the engage below (a fresh false → true edge).
    if (now - op_last >= 0.1) {
      msg::OperatorCommand op;
      op.stamp(dozer::dds::to_msg(dozer::dds::now_ns()));
      op.seq(++op_seq);
      op.engage(op_engage);
      op.target_c_Ld(0.55F);
      op.feedforward(true);
      op_writer.write(op);
      op_last = now;
    }
    switch (phase) {
      case Phase::kReady:
        if (mode == 1 && loc == 2) {
          std::printf("ready after %.2f s: mode=STANDBY localization=OK\n", now - start);
          phase = Phase::kRates;
          phase_t0 = now;
          vs_count = cs_count = 0;
        } else if (in_phase > 20.0) {
          std::printf("FAIL ready: mode=%d localization=%d\n", mode, loc);
          rc = 1;
          phase = Phase::kDone;
        }
        break;
      case Phase::kRates:
        if (in_phase >= 2.0) {
          std::printf("rates: vehicle_state=%.1f Hz control_status=%.1f Hz over 2 s\n",
                      static_cast<double>(vs_count) / in_phase,
                      static_cast<double>(cs_count) / in_phase);
          op_engage = true;
          op_last = -1.0;  // written at once
          phase = Phase::kEngage;
          phase_t0 = now;
          valve_accepted = 0;
        }
        break;
      case Phase::kEngage:
        if (mode == 2 && cmd.enable && cmd.mode == dozer::can::ControlMode::kAutoLoading &&
            in_phase > 1.0) {
          std::printf("engaged after %.2f s: mode=AUTO_LOADING valve accepted=%ld rejected=%llu "
                      "enable=%d spool=%.4f\n",
                      in_phase, valve_accepted, static_cast<unsigned long long>(rejected),
                      cmd.enable ? 1 : 0, cmd.spool);
          phase = Phase::kRun;
          phase_t0 = now;
        } else if (in_phase > 5.0) {
          std::printf("FAIL engage: mode=%d enable=%d accepted=%ld\n", mode, cmd.enable ? 1 : 0,
                      valve_accepted);
          rc = 1;
          phase = Phase::kDone;
        }
        break;
      case Phase::kRun:
        // A flat mapped tile (z = 0) and a nominal path 0.5 m above it: the map check rejects it.
        if (!path_sent) {
          dozer::maptile::TileLayers l;
          l.resize(64, 64);
          for (std::size_t i = 0; i < l.cells(); ++i) {
            l.z[i] = 0.0F;
            l.variance[i] = 1e-4F;
            l.age[i] = 0.0F;
          }
          msg::MapTile tile;
          dozer::maptile::to_msg(l, dozer::maptile::TilePlacement{}, tile);
          tile.map_epoch(1);
          tile.revision(1);
          tile.stamp(dozer::dds::to_msg(dozer::dds::now_ns()));
          tile_writer.write(tile);
          path_delay_t0 = now;
          path_sent = true;
        } else if (!path_published && now - path_delay_t0 > 0.3) {  // the tile first
          dozer::spline::PiecewiseCubic curve;
          const dozer::spline::Segment seg{0.0, 0.5, 0.0, 0.0, 0.0};
          curve.assign(&seg, 1, 8.0);
          msg::NominalPath path;
          dozer::spline::to_msg(curve, path);
          path.header().stamp(dozer::dds::to_msg(dozer::dds::now_ns()));
          path.header().frame_id("I");
          path.seq(1);
          path.start().x(plant.x + 1.0);
          path.start().y(0.0);
          path.start().z(0.5);
          path.heading(0.0);
          path.valid(true);
          path.confidence(0.9F);
          path_writer.write(path);
          path_published = true;
        }
        if (path_published && (cs.fault_flags() & 16U) != 0 && cs.mode() == 2) {
          std::printf("path rejected after %.2f s: fault_flags=%u feedforward_active=%d mode=%d\n",
                      in_phase, cs.fault_flags(), cs.feedforward_active() ? 1 : 0, cs.mode());
          sensors_on = false;
          phase = Phase::kFault;
          phase_t0 = now;
        } else if (in_phase > 5.0) {
          std::printf("FAIL path: fault_flags=%u\n", cs.fault_flags());
          rc = 1;
          phase = Phase::kDone;
        }
        break;
      case Phase::kFault:
        if (mode == 4 && !cmd.enable && cmd.mode == dozer::can::ControlMode::kFault) {
          std::printf("fault after %.2f s: mode=FAULT valve enable=0 spool=%.4f\n", in_phase,
                      cmd.spool);
          std::printf("loop: jitter_us=%.1f compute_us=%.1f overruns=%u\n",
                      static_cast<double>(cs.loop_jitter_us()),
                      static_cast<double>(cs.loop_compute_us()), cs.loop_overruns());
          phase = Phase::kDone;
        } else if (in_phase > 3.0) {
          std::printf("FAIL fault: mode=%d enable=%d\n", mode, cmd.enable ? 1 : 0);
          rc = 1;
          phase = Phase::kDone;
        }
        break;
      case Phase::kDone: break;
    }
    timer.end_cycle();
  }
  std::printf("done\n");
  ::close(nmea_fd);
  return rc;
}
