#include "dozer/control_rt/rt_loop.hpp"

#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <stdexcept>
#include <system_error>
#include <variant>

#include "dozer/can/open.hpp"
#include "dozer/geometry/rotation.hpp"

namespace dozer::control_rt {

namespace {

std::int64_t clock_ns(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

control::FixQuality quality_of(nmea::FixQuality q) {
  switch (q) {
    case nmea::FixQuality::kRtkFixed: return control::FixQuality::kRtkFixed;
    case nmea::FixQuality::kRtkFloat: return control::FixQuality::kRtkFloat;
    case nmea::FixQuality::kDgps: return control::FixQuality::kDgps;
    case nmea::FixQuality::kGps:
    case nmea::FixQuality::kPps: return control::FixQuality::kSingle;
    default: return control::FixQuality::kNone;
  }
}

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

void read(const config::Node& n, RtConfig& c) {
  n.get("can", c.can);
  n.get("nmea", c.nmea);
  n.get("lock_memory", c.lock_memory);
  n.get("fifo_priority", c.fifo_priority, config::Range{0, 99});
  n.get("cpu", c.cpu, config::Range{-1, 1023});
  n.get("geoid_separation", c.geoid_separation, config::Range{-200.0, 200.0});
  n.get("joystick_timeout", c.joystick_timeout, config::positive());
  try {
    validate_nmea(c.nmea);
  } catch (const std::invalid_argument& e) {
    n.expect(false, "nmea", e.what());
  }
}

void validate_nmea(const std::string& d) { parse_nmea(d); }

RtLoop::RtLoop(const RtConfig& rt, const control::ControlParams& params)
    : cfg_(rt),
      step_(params),
      frame_(rt.origin),
      joystick_(can::SafetyRxConfig{can::spec::kOperatorJoystick.id,
                                    static_cast<std::int64_t>(rt.joystick_timeout * 1e9), 3}) {
  can_ = can::open_transport(cfg_.can);
  nmea_ = std::make_unique<NmeaSource>(cfg_.nmea);
  op_.op.c_Ld = params.c_Ld_default;
  op_.op.engage = false;
  op_.op.feedforward = true;
}

RtLoop::~RtLoop() = default;

std::uint16_t RtLoop::nmea_port() const {
  switch (nmea_->kind()) {
    case NmeaKind::kUdp: return nmea_->udp_port();
    case NmeaKind::kTcp: return nmea_->endpoint().port;
    case NmeaKind::kSerial: return 0;
  }
  return 0;
}

void RtLoop::on_frame(const can::Frame& f, std::int64_t real_ns, std::int64_t real_to_mono_ns) {
  ++rx_.can_frames;
  const double t = static_cast<double>(f.stamp_ns + real_to_mono_ns) * 1e-9;
  const can::MessageSpec* m = can::find_message(f);
  if (m == nullptr) {
    ++rx_.can_unknown;
    return;
  }
  can::DecodeStatus st = can::DecodeStatus::kOk;
  control::CanValues& c = in_.can;
  if (m == &can::spec::kAngularRate) {
    can::AngularRate v;
    st = can::decode(f, v);
    if (st == can::DecodeStatus::kOk) {
      gyro_ = Eigen::Vector3d(v.w_x, v.w_y, v.w_z);
      have_gyro_ = true;
    }
  } else if (m == &can::spec::kAcceleration) {
    can::Acceleration v;
    st = can::decode(f, v);
    if (st == can::DecodeStatus::kOk && have_gyro_) {
      if (in_.imu_count < control::ControlInputs::kMaxImu) {
        control::ImuSample& s = in_.imu[static_cast<std::size_t>(in_.imu_count++)];
        s.t = t;
        s.m.w_V = gyro_;
        s.m.f_V = Eigen::Vector3d(v.f_x, v.f_y, v.f_z);
      } else {
        ++rx_.imu_overflow;
      }
    }
  } else if (m == &can::spec::kTrackSpeed) {
    can::TrackSpeed v;
    st = can::decode(f, v);
    if (st == can::DecodeStatus::kOk) {
      c.omega_left = v.w_left;
      c.omega_right = v.w_right;
      c.t_rpm = t;
    }
  } else if (m == &can::spec::kHstPressure) {
    can::HstPressure v;
    st = can::decode(f, v);
    if (st == can::DecodeStatus::kOk) {
      c.dp_left = v.p_left_a - v.p_left_b;
      c.dp_right = v.p_right_a - v.p_right_b;
      c.t_hst = t;
    }
  } else if (m == &can::spec::kBladeJoint) {
    can::BladeJoint v;
    st = can::decode(f, v);
    if (st == can::DecodeStatus::kOk) {
      c.beta = v.q_lift;
      c.beta_rate = v.qd_lift;
      c.t_lift = t;
    }
  } else if (m == &can::spec::kOperatorJoystick) {
    switch (joystick_.check(f, real_ns)) {
      case can::SafetyVerdict::kAccepted: {
        can::OperatorJoystick v;
        st = can::decode(f, v);
        if (st == can::DecodeStatus::kOk) {
          ++rx_.joy_accepted;
          c.joystick = v.lever_neutral ? 0.0 : v.blade_lever;
        }
        break;
      }
      case can::SafetyVerdict::kCorrupt: ++rx_.joy_corrupt; break;
      case can::SafetyVerdict::kStale: ++rx_.joy_stale; break;
      case can::SafetyVerdict::kRepeated: ++rx_.joy_repeated; break;
      case can::SafetyVerdict::kSkipped: ++rx_.joy_skipped; break;
      case can::SafetyVerdict::kWrongFrame: ++rx_.joy_wrong; break;
    }
  }
  // SSI, LIFT_VALVE_STATUS (and our own command echoed on a bus) are not used by the loop.
  if (st != can::DecodeStatus::kOk) {
    ++rx_.can_decode_rejected;
    ++rx_.can_by_status[static_cast<std::size_t>(st)];
  }
}

void RtLoop::drain_can(std::int64_t real_ns, std::int64_t real_to_mono_ns) {
  can::Frame f;
  for (int k = 0; k < 512 && can_->receive(f); ++k) on_frame(f, real_ns, real_to_mono_ns);
}

void RtLoop::on_sentence(std::string_view line) {
  nmea::Sentence s;
  if (parser_.parse(line, s) != nmea::ParseError::kOk) {
    ++rx_.nmea_rejected;
    return;
  }
  ++rx_.nmea_accepted;
  if (const auto* gga = std::get_if<nmea::Gga>(&s)) {
    ++rx_.gga;
    in_.gnss_new = true;
    in_.gnss.quality = gga->has_position ? quality_of(gga->quality) : control::FixQuality::kNone;
    if (gga->has_position && gga->altitude_msl_m) {
      const double h =
          *gga->altitude_msl_m + gga->geoid_separation_m.value_or(cfg_.geoid_separation);
      in_.gnss.p_IA_I = frame_.to_I(gga->lat_deg, gga->lon_deg, h);
    } else {
      in_.gnss.quality = control::FixQuality::kNone;
    }
    in_.gnss.sigma_enu = gst_sigma_;
  } else if (const auto* gst = std::get_if<nmea::Gst>(&s)) {
    ++rx_.gst;
    gst_sigma_ = Eigen::Vector3d(gst->sigma_lon_m.value_or(0.0), gst->sigma_lat_m.value_or(0.0),
                                 gst->sigma_alt_m.value_or(0.0));
  } else if (const auto* hdt = std::get_if<nmea::Hdt>(&s)) {
    ++rx_.hdt;
    if (hdt->heading_rad) {
      in_.heading_new = true;
      in_.heading.yaw_I = geometry::yaw_from_true_heading(*hdt->heading_rad);
      in_.heading.sigma = 0.0;
    }
  }
}

void RtLoop::drain_nmea(std::int64_t mono_ns) {
  const auto on_line = [this](std::string_view l) { on_sentence(l); };
  bool datagram = false;
  for (int k = 0; k < 64; ++k) {
    const std::size_t n = nmea_->poll(nmea_buf_, mono_ns, datagram);
    if (n == 0) break;
    ++rx_.nmea_datagrams;
    // Streams (tcp, serial): a sentence cut between reads stays in the splitter until its CR/LF.
    splitter_.feed(std::string_view(nmea_buf_.data(), n), on_line);
    if (datagram) splitter_.end_of_datagram(on_line);
  }
  const NmeaLinkCounters& c = nmea_->counters();
  rx_.nmea_connects = c.connects;
  rx_.nmea_disconnects = c.disconnects;
  rx_.nmea_connect_failures = c.connect_failures;
  rx_.nmea_bytes = c.bytes;
}

void RtLoop::send_valve(const control::ControlOutputs& out, std::int64_t real_ns) {
  if (!out.send_valve) return;
  can::LiftValveCommand cmd;
  const bool active = out.mode == control::Mode::kAutoLoading || out.mode == control::Mode::kAutoCarrying;
  cmd.spool = active && std::isfinite(out.valve) ? out.valve : 0.0;
  cmd.enable = active;
  cmd.mode = static_cast<can::ControlMode>(out.mode);
  cmd.counter = valve_counter_.next();
  can::Frame f;
  can::encode(cmd, f);
  f.stamp_ns = real_ns;
  if (can_->send(f) == can::SendStatus::kOk) {
    ++rx_.valve_sent;
  } else {
    ++rx_.valve_send_failed;
  }
}

void RtLoop::push_snapshot(const control::ControlOutputs& o, std::int64_t mono_ns,
                           std::int64_t real_ns, std::int64_t jitter_ns, std::int64_t compute_ns,
                           std::uint64_t overruns, std::uint64_t skipped) {
  Snapshot& s = snap_;
  s.cycle = cycles_;
  s.mono_ns = mono_ns;
  s.real_ns = real_ns;
  s.jitter_ns = jitter_ns;
  s.compute_ns = compute_ns;
  s.overruns = overruns;
  s.skipped = skipped;
  s.mode = static_cast<std::uint8_t>(o.mode);
  s.subtask = static_cast<std::uint8_t>(o.subtask);
  s.gnss_quality = static_cast<std::uint8_t>(o.gnss_quality);
  s.localization = static_cast<std::uint8_t>(o.localization);
  s.fault_flags = o.fault_flags | (path_.rejected ? control::fault::kPathRejected : 0U);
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
  s.rx = rx_;
  if (!snapshot_q_.try_push(s)) ++rx_.snapshots_dropped;
}

void RtLoop::cycle(std::int64_t mono_ns, std::int64_t jitter_ns, std::int64_t compute_ns,
                   std::uint64_t overruns, std::uint64_t skipped) {
  ++cycles_;
  const std::int64_t real_ns = clock_ns(CLOCK_REALTIME);
  const std::int64_t real_to_mono = clock_ns(CLOCK_MONOTONIC) - real_ns;
  t_ = static_cast<double>(mono_ns) * 1e-9;
  in_.t = t_;
  in_.imu_count = 0;
  in_.gnss_new = false;
  in_.heading_new = false;
  in_.loop_overrun = overruns > last_overruns_;  // the previous cycle overran
  last_overruns_ = overruns;

  drain_can(real_ns, real_to_mono);
  if (!joystick_.fresh(real_ns)) in_.can.joystick = 0.0;  // no joystick node: no override
  drain_nmea(mono_ns);

  if (operator_q_.drain_latest(op_) > 0) ++rx_.operator_taken;
  if (path_q_.drain_latest(path_in_) > 0) {
    path_ = path_in_;
    ++rx_.paths_taken;
  }
  in_.op = op_.op;
  in_.path.curve = path_.valid ? &path_.curve : nullptr;
  in_.path.start_I = Eigen::Vector2d(path_.start_x, path_.start_y);
  in_.path.heading = path_.heading;
  in_.path.t_fit = path_.t_fit;
  in_.path.valid = path_.valid && !path_.rejected;
  in_.path.rejected = path_.rejected;

  const control::ControlOutputs& out = step_.step(in_);
  send_valve(out, real_ns);
  push_snapshot(out, mono_ns, real_ns, jitter_ns, compute_ns, overruns, skipped);
}

rt::LoopStats RtLoop::run(const std::atomic<bool>& stop) {
  const auto period = static_cast<std::int64_t>(step_.params().period * 1e9);
  rt::PeriodicTimer timer(period);
  timer.start();
  std::int64_t last_compute = 0;
  while (!stop.load(std::memory_order_relaxed)) {
    const std::int64_t deadline = timer.deadline_ns();
    const std::int64_t now = timer.wait();
    const std::int64_t jitter = now > deadline ? now - deadline : deadline - now;
    const auto& st = timer.stats();
    cycle(now, jitter, last_compute, st.overruns, st.skipped);
    timer.end_cycle();
    last_compute = rt::monotonic_ns() - now;
  }
  return timer.stats();
}

}  // namespace dozer::control_rt
