// sim_probe: stands where dozer-control stands and listens to dozer-sim (test helper).
//
//   sim_probe [--can-port 29511] [--sim-port 29510] [--nmea-port 29520] [--max 20]
//
// Receives rt/dozer/lidar/points and rt/dozer/operator/command over DDS (loopback profile), the
// CAN tunnel on 127.0.0.1:can-port, NMEA datagrams on 127.0.0.1:nmea-port; decodes every frame
// with common/can and every sentence with common/nmea. From 1 s to 3 s after the first CAN frame
// it sends LIFT_VALVE_CMD (spool +0.8, enabled) at 100 Hz, and one corrupt frame at 2 s. It
// prints "probe ready" once listening, ends 1.5 s after the streams stop (or after --max s),
// and prints one JSON object: per stream the count and the arrival rate over the span after
// the first 0.5 s, plus decode results.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "dozer/can/messages.hpp"
#include "dozer/can/safety.hpp"
#include "dozer/can/udp_tunnel.hpp"
#include "dozer/dds/endpoint.hpp"
#include "dozer/dds/participant.hpp"
#include "dozer/dds/time.hpp"
#include "dozer/nmea/nmea.hpp"
#include "dozer_msgs/msg/OperatorCommandPubSubTypes.h"
#include "sensor_msgs/msg/PointCloud2PubSubTypes.h"

namespace {

using Clock = std::chrono::steady_clock;
namespace can = dozer::can;

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

struct Stream {
  std::vector<double> arrivals;  // [s] since the probe started
  void add(double t) { arrivals.push_back(t); }
  // Rate over the arrivals after the first 0.5 s of the stream.
  void print(const char* name, bool last) const {
    double rate = 0.0, span = 0.0;
    std::size_t used = 0;
    if (!arrivals.empty()) {
      const double skip_until = arrivals.front() + 0.5;
      std::size_t first = 0;
      while (first < arrivals.size() && arrivals[first] < skip_until) ++first;
      if (first + 1 < arrivals.size()) {
        span = arrivals.back() - arrivals[first];
        used = arrivals.size() - first;
        rate = span > 0.0 ? static_cast<double>(used - 1) / span : 0.0;
      }
    }
    std::printf("    \"%s\": {\"count\": %zu, \"rate_hz\": %.3f, \"span_s\": %.3f}%s\n", name,
                arrivals.size(), rate, span, last ? "" : ",");
  }
};

int udp_socket(std::uint16_t port) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(port);
  if (fd < 0 || ::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof(a)) != 0) {
    std::perror("sim_probe: NMEA socket");
    std::exit(1);
  }
  return fd;
}

}  // namespace

int main(int argc, char** argv) {
  int can_port = 29511, sim_port = 29510, nmea_port = 29520;
  double max_s = 20.0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i];
    if (k == "--can-port") can_port = std::stoi(argv[i + 1]);
    else if (k == "--sim-port") sim_port = std::stoi(argv[i + 1]);
    else if (k == "--nmea-port") nmea_port = std::stoi(argv[i + 1]);
    else if (k == "--max") max_s = std::stod(argv[i + 1]);
  }
  dozer::dds::ParticipantOptions po;
  po.name = "sim_probe";
  dozer::dds::Participant participant(po);
  dozer::dds::Reader<sensor_msgs::msg::PointCloud2PubSubType> lidar_reader(participant, "rt/dozer/lidar/points",
                                                                           "lidar_points");
  dozer::dds::Reader<dozer_msgs::msg::OperatorCommandPubSubType> op_reader(participant, "rt/dozer/operator/command",
                                                                           "operator_command");
  can::UdpTunnelOptions to;
  to.bind_port = static_cast<std::uint16_t>(can_port);
  to.peer_port = static_cast<std::uint16_t>(sim_port);
  to.only_from_peer = true;
  can::UdpTunnel tunnel(to);
  const int nmea_fd = udp_socket(static_cast<std::uint16_t>(nmea_port));
  std::printf("probe ready\n");
  std::fflush(stdout);

  const auto t0 = Clock::now();
  std::map<std::uint32_t, Stream> can_streams;
  Stream lidar, gga;
  std::size_t decode_errors = 0, joystick_accepted = 0, joystick_rejected = 0, valve_status_active = 0;
  std::size_t lidar_min_width = SIZE_MAX, lidar_bad_layout = 0;
  std::string lidar_frame_id;
  std::size_t op_count = 0;
  bool op_first_engage = true;
  double op_target = -1.0;
  std::size_t gga_fixed = 0, valve_sent = 0, corrupt_sent = 0;
  can::SafetyRxChecker joystick({can::spec::kOperatorJoystick.id, 50'000'000, 3});
  dozer::nmea::LineSplitter splitter;
  dozer::nmea::Parser parser;
  can::RollingCounter valve_counter;
  double first_can = -1.0, last_any = -1.0, next_valve = 0.0;

  sensor_msgs::msg::PointCloud2 cloud;
  dozer_msgs::msg::OperatorCommand op;
  for (;;) {
    const double now = since(t0);
    if (now > max_s || (last_any > 0.0 && now - last_any > 1.5)) break;
    while (lidar_reader.take(cloud)) {
      lidar.add(now);
      last_any = now;
      lidar_frame_id = cloud.header().frame_id();
      lidar_min_width = std::min<std::size_t>(lidar_min_width, cloud.width());
      bool has_t = false;
      for (const auto& f : cloud.fields()) has_t |= f.name() == "t" && f.offset() == 16;
      if (!has_t || cloud.point_step() != 20 || cloud.data().size() != 20U * cloud.width()) ++lidar_bad_layout;
    }
    while (op_reader.take(op)) {
      if (op_count == 0) {
        op_first_engage = op.engage();
        op_target = static_cast<double>(op.target_c_Ld());
      }
      ++op_count;
    }
    can::Frame f;
    while (tunnel.receive(f)) {
      if (first_can < 0.0) first_can = now;
      last_any = now;
      can_streams[f.id].add(now);
      can::DecodeStatus st = can::DecodeStatus::kOk;
      if (f.id == can::spec::kAngularRate.id) {
        can::AngularRate m;
        st = can::decode(f, m);
      } else if (f.id == can::spec::kAcceleration.id) {
        can::Acceleration m;
        st = can::decode(f, m);
        if (st == can::DecodeStatus::kOk && (m.f_z < 8.0 || m.f_z > 11.5)) ++decode_errors;
      } else if (f.id == can::spec::kSlopeSensor.id) {
        can::SlopeSensor m;
        st = can::decode(f, m);
      } else if (f.id == can::spec::kBladeJoint.id) {
        can::BladeJoint m;
        st = can::decode(f, m);
      } else if (f.id == can::spec::kTrackSpeed.id) {
        can::TrackSpeed m;
        st = can::decode(f, m);
      } else if (f.id == can::spec::kHstPressure.id) {
        can::HstPressure m;
        st = can::decode(f, m);
      } else if (f.id == can::spec::kOperatorJoystick.id) {
        if (joystick.check(f, f.stamp_ns) == can::SafetyVerdict::kAccepted) {
          ++joystick_accepted;
          can::OperatorJoystick m;
          st = can::decode(f, m);
        } else {
          ++joystick_rejected;
        }
      } else if (f.id == can::spec::kLiftValveStatus.id) {
        can::LiftValveStatus m;
        st = can::decode(f, m);
        if (st == can::DecodeStatus::kOk && m.state == can::ValveDriverState::kActive) ++valve_status_active;
      } else {
        ++decode_errors;  // a frame dozer-sim should not send
      }
      if (st != can::DecodeStatus::kOk) ++decode_errors;
    }
    char buf[2048];
    for (;;) {
      const ssize_t n = ::recv(nmea_fd, buf, sizeof(buf), 0);
      if (n <= 0) break;
      last_any = now;
      splitter.feed(std::string_view(buf, static_cast<std::size_t>(n)), [&](std::string_view line) {
        dozer::nmea::Sentence s;
        if (parser.parse(line, s) == dozer::nmea::ParseError::kOk) {
          if (const auto* g = std::get_if<dozer::nmea::Gga>(&s)) {
            gga.add(now);
            gga_fixed += g->quality == dozer::nmea::FixQuality::kRtkFixed ? 1 : 0;
          }
        }
      });
    }
    // Valve commands as dozer-control sends them, 1 s .. 3 s after the first CAN frame.
    if (first_can >= 0.0 && now >= first_can + 1.0 && now < first_can + 3.0 && now >= next_valve) {
      next_valve = (next_valve == 0.0 ? now : next_valve) + 0.01;
      can::LiftValveCommand c;
      c.spool = 0.8;
      c.enable = true;
      c.mode = can::ControlMode::kAutoLoading;
      c.counter = valve_counter.next();
      can::Frame v;
      can::encode(c, v);
      v.stamp_ns = dozer::dds::now_ns();
      if (corrupt_sent == 0 && now >= first_can + 2.0) {
        v.data[1] ^= 0x10;  // one flipped bit: the checksum no longer matches
        ++corrupt_sent;
      } else {
        ++valve_sent;
      }
      tunnel.send(v);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ::close(nmea_fd);

  auto stream = [&](const can::MessageSpec& s) -> const Stream& { return can_streams[s.id]; };
  std::printf("{\n  \"streams\": {\n");
  lidar.print("lidar", false);
  gga.print("gga", false);
  stream(can::spec::kAngularRate).print("angular_rate", false);
  stream(can::spec::kAcceleration).print("acceleration", false);
  stream(can::spec::kSlopeSensor).print("slope", false);
  stream(can::spec::kBladeJoint).print("blade_joint", false);
  stream(can::spec::kTrackSpeed).print("track_speed", false);
  stream(can::spec::kHstPressure).print("hst_pressure", false);
  stream(can::spec::kOperatorJoystick).print("joystick", false);
  stream(can::spec::kLiftValveStatus).print("valve_status", true);
  std::printf("  },\n");
  std::printf("  \"lidar_frame_id\": \"%s\",\n", lidar_frame_id.c_str());
  std::printf("  \"lidar_min_width\": %zu,\n", lidar_min_width == SIZE_MAX ? 0 : lidar_min_width);
  std::printf("  \"lidar_bad_layout\": %zu,\n", lidar_bad_layout);
  std::printf("  \"can_decode_errors\": %zu,\n", decode_errors);
  std::printf("  \"joystick_accepted\": %zu,\n", joystick_accepted);
  std::printf("  \"joystick_rejected\": %zu,\n", joystick_rejected);
  std::printf("  \"valve_status_active\": %zu,\n", valve_status_active);
  std::printf("  \"nmea_accepted\": %llu,\n", static_cast<unsigned long long>(parser.accepted()));
  std::printf("  \"nmea_rejected\": %llu,\n", static_cast<unsigned long long>(parser.rejected_total()));
  std::printf("  \"gga_fixed\": %zu,\n", gga_fixed);
  std::printf("  \"operator_count\": %zu,\n", op_count);
  std::printf("  \"operator_first_engage\": %s,\n", op_first_engage ? "true" : "false");
  std::printf("  \"operator_target\": %.4f,\n", op_target);
  std::printf("  \"valve_sent\": %zu,\n", valve_sent);
  std::printf("  \"corrupt_sent\": %zu\n}\n", corrupt_sent);
  return 0;
}
