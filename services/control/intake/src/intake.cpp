#include "dozer/control_intake/intake.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <variant>

#include "dozer/can/messages.hpp"
#include "dozer/control/modes.hpp"
#include "dozer/geometry/rotation.hpp"
#include "dozer/time/never.hpp"

namespace dozer::control_intake {

namespace {

control::FixQuality quality_of(nmea::FixQuality q) {
  switch (q) {
    case nmea::FixQuality::kRtkFixed:
      return control::FixQuality::kRtkFixed;
    case nmea::FixQuality::kRtkFloat:
      return control::FixQuality::kRtkFloat;
    case nmea::FixQuality::kDgps:
      return control::FixQuality::kDgps;
    case nmea::FixQuality::kGps:
    case nmea::FixQuality::kPps:
      return control::FixQuality::kSingle;
    default:
      return control::FixQuality::kNone;
  }
}

constexpr std::size_t idx(Signal s) { return static_cast<std::size_t>(s); }

constexpr double kDay = 86400.0;  // [s]

}  // namespace

const char* name(Signal s) {
  switch (s) {
    case Signal::kAri: return "ari";
    case Signal::kAccs: return "accs";
    case Signal::kSsi: return "ssi";
    case Signal::kBladeJoint: return "blade_joint";
    case Signal::kHstPressure: return "hst_pressure";
    case Signal::kTrackSpeed: return "track_speed";
    case Signal::kJoystick: return "joystick";
    case Signal::kValveStatus: return "valve_status";
    case Signal::kGga: return "gga";
    case Signal::kGst: return "gst";
    case Signal::kHdt: return "hdt";
    case Signal::kCount: break;
  }
  return "?";
}

double SensorTimeouts::of(Signal s, double joystick) const {
  switch (s) {
    case Signal::kAri: return ari;
    case Signal::kAccs: return accs;
    case Signal::kSsi: return ssi;
    case Signal::kBladeJoint: return blade_joint;
    case Signal::kHstPressure: return hst_pressure;
    case Signal::kTrackSpeed: return track_speed;
    case Signal::kJoystick: return joystick;
    case Signal::kValveStatus: return valve_status;
    case Signal::kGga: return gga;
    case Signal::kGst: return gst;
    case Signal::kHdt: return hdt;
    case Signal::kCount: break;
  }
  return 0.0;
}

void validate(const IntakeConfig& c) {
  const auto check = [](const std::string& key, double v) {
    if (!(std::isfinite(v) && v > 0.0)) {
      throw std::invalid_argument(key + " = " + std::to_string(v) + ": a timeout must be finite and > 0 [s]");
    }
  };
  check("joystick_timeout", c.joystick_timeout);
  for (std::size_t i = 0; i < kSignalCount; ++i) {
    const auto s = static_cast<Signal>(i);
    if (s != Signal::kJoystick) check(std::string("timeouts.") + name(s), c.timeouts.of(s, 1.0));
  }
  check("timeouts.valve_counter_window", c.timeouts.valve_counter_window);
  if (!(std::isfinite(c.max_fix_distance) && c.max_fix_distance > 0.0)) {
    throw std::invalid_argument("max_fix_distance = " + std::to_string(c.max_fix_distance) +
                                ": must be finite and > 0 [m]");
  }
}

namespace {
// Validates before any member is built from the values (a non-finite timeout must not reach the
// checker's integer nanoseconds).
const IntakeConfig& validated(const IntakeConfig& c) {
  validate(c);
  return c;
}
}  // namespace

ControlIntake::ControlIntake(const IntakeConfig& c)
    : frame_(validated(c).origin),
      geoid_separation_(c.geoid_separation),
      max_fix_distance_(c.max_fix_distance),
      joystick_timeout_(c.joystick_timeout),
      timeouts_(c.timeouts),
      joystick_(can::SafetyRxConfig{can::spec::kOperatorJoystick.id,
                                    static_cast<std::int64_t>(c.joystick_timeout * 1e9), 3}) {
  last_.fill(kNever);
  ages_.age.fill(control::ModeInputs::kNoSample);
  sent_at_.fill(kNever);
}

void ControlIntake::begin_cycle(double t, std::int64_t now_ns, std::int64_t stamp_to_t_ns) {
  now_ns_ = now_ns;
  stamp_to_t_ns_ = stamp_to_t_ns;
  in_.t = t;
  in_.imu_count = 0;
  in_.gnss_new = false;
  in_.heading_new = false;
}

void ControlIntake::note_valve_command(std::uint8_t counter) {
  const double t = in_.t;
  if (!sending_ || t - last_sent_ > timeouts_.valve_status) {
    sending_ = true;
    sending_since_ = t;
    status_lag_ = 0;
    status_bad_ = false;
  }
  last_sent_ = t;
  sent_at_[counter & 0x0Fu] = t;
}

std::uint32_t ControlIntake::valve_faults() {
  // Judged only while commands go out, and once they have been going for the status timeout
  // (the driver reports a timeout until our first frames arrive).
  const double t = in_.t;
  const double to = timeouts_.valve_status;
  if (!sending_ || t - last_sent_ > 2.0 * to || t - sending_since_ <= to) return 0;
  const bool stale = ages_[Signal::kValveStatus] > to;
  const bool bad = status_bad_ && status_bad_t_ > sending_since_ + to;
  const bool lag = status_lag_ >= 3;
  if (stale) ++counters_.stale[idx(Signal::kValveStatus)];
  return stale || bad || lag ? control::fault::kValveFeedback : 0U;
}

void ControlIntake::end_cycle() {
  if (!joystick_.fresh(now_ns_)) in_.can.joystick = 0.0;  // no fresh frame: no override
  const double t = in_.t;
  for (std::size_t i = 0; i < kSignalCount; ++i) {
    const double d = t - last_[i];
    // Never seen, or newer than the cycle (time went backwards): stale, not fresh.
    ages_.age[i] = last_[i] == kNever || d < -kMaxFutureS ? control::ModeInputs::kNoSample : std::max(d, 0.0);
  }
  std::uint32_t f = 0;
  const auto stale = [&](Signal s) {
    const bool st = ages_[s] > timeouts_.of(s, joystick_timeout_);
    if (st) ++counters_.stale[idx(s)];
    return st;
  };
  // Every signal is judged (and its staleness counted) before the flags are combined.
  const bool ari = stale(Signal::kAri), accs = stale(Signal::kAccs), gga = stale(Signal::kGga),
             hdt = stale(Signal::kHdt);
  if (ari || accs || gga || hdt) {
    f |= control::fault::kStaleLocalization;
  }
  // The receiver sends GST with a position only.
  if (gga_position_ && stale(Signal::kGst)) f |= control::fault::kStaleLocalization;
  const bool ssi = stale(Signal::kSsi), joint = stale(Signal::kBladeJoint),
             hst = stale(Signal::kHstPressure), track = stale(Signal::kTrackSpeed);
  if (ssi || joint || hst || track) {
    f |= control::fault::kStaleCan;
  }
  if (stale(Signal::kJoystick)) f |= control::fault::kStaleJoystick;
  f |= valve_faults();
  in_.sensor_faults = f;
}

std::optional<double> ControlIntake::frame_time(const can::Frame& f, Signal s) {
  const double t = static_cast<double>(f.stamp_ns + stamp_to_t_ns_) * 1e-9;
  if (!(t <= in_.t + kMaxFutureS)) {
    ++counters_.future;
    reject(s);
    return std::nullopt;
  }
  return t;
}

void ControlIntake::on_can_frame(const can::Frame& f) {
  ++counters_.can_frames;
  const can::MessageSpec* m = can::find_message(f);
  if (m == nullptr) {
    ++counters_.can_unknown;
    return;
  }
  can::DecodeStatus st = can::DecodeStatus::kOk;
  control::CanValues& c = in_.can;
  Signal sig = Signal::kCount;
  if (m == &can::spec::kAngularRate) {
    sig = Signal::kAri;
    const auto t = frame_time(f, sig);
    if (!t) return;
    can::AngularRate v;
    st = can::decode(f, v);
    if (st == can::DecodeStatus::kOk) {
      gyro_ = Eigen::Vector3d(v.w_x, v.w_y, v.w_z);
      have_gyro_ = true;
      accept(sig, *t);
    }
  } else if (m == &can::spec::kAcceleration) {
    sig = Signal::kAccs;
    const auto t = frame_time(f, sig);
    if (!t) return;
    can::Acceleration v;
    st = can::decode(f, v);
    // The gyro it pairs with must be as fresh as the ARI timeout allows.
    if (st == can::DecodeStatus::kOk && have_gyro_ &&
        *t - last_[idx(Signal::kAri)] <= timeouts_.ari) {
      accept(sig, *t);
      if (in_.imu_count < control::ControlInputs::kMaxImu) {
        control::ImuSample& s = in_.imu[static_cast<std::size_t>(in_.imu_count++)];
        s.t = *t;
        s.m.w_V = gyro_;
        s.m.f_V = Eigen::Vector3d(v.f_x, v.f_y, v.f_z);
      } else {
        ++counters_.imu_overflow;
      }
    }
  } else if (m == &can::spec::kSlopeSensor) {
    sig = Signal::kSsi;
    const auto t = frame_time(f, sig);
    if (!t) return;
    can::SlopeSensor v;
    st = can::decode(f, v);
    if (st == can::DecodeStatus::kOk) accept(sig, *t);  // liveness of the IMU node only
  } else if (m == &can::spec::kTrackSpeed) {
    sig = Signal::kTrackSpeed;
    const auto t = frame_time(f, sig);
    if (!t) return;
    can::TrackSpeed v;
    st = can::decode(f, v);
    if (st == can::DecodeStatus::kOk) {
      c.omega_left = v.w_left;
      c.omega_right = v.w_right;
      c.t_rpm = *t;
      accept(sig, *t);
    }
  } else if (m == &can::spec::kHstPressure) {
    sig = Signal::kHstPressure;
    const auto t = frame_time(f, sig);
    if (!t) return;
    can::HstPressure v;
    st = can::decode(f, v);
    if (st == can::DecodeStatus::kOk) {
      c.dp_left = v.p_left_a - v.p_left_b;
      c.dp_right = v.p_right_a - v.p_right_b;
      c.t_hst = *t;
      accept(sig, *t);
    }
  } else if (m == &can::spec::kBladeJoint) {
    sig = Signal::kBladeJoint;
    const auto t = frame_time(f, sig);
    if (!t) return;
    can::BladeJoint v;
    st = can::decode(f, v);
    if (st == can::DecodeStatus::kOk) {
      c.beta = v.q_lift;
      c.beta_rate = v.qd_lift;
      c.t_lift = *t;
      accept(sig, *t);
    }
  } else if (m == &can::spec::kLiftValveStatus) {
    sig = Signal::kValveStatus;
    const auto t = frame_time(f, sig);
    if (!t) return;
    can::LiftValveStatus v;
    st = can::decode(f, v);
    if (st == can::DecodeStatus::kOk) {
      ++counters_.valve_status;
      accept(sig, *t);
      const bool bad = v.state == can::ValveDriverState::kNeutralTimeout ||
                       v.state == can::ValveDriverState::kNeutralRejected ||
                       v.state == can::ValveDriverState::kFault;
      if (bad) {
        ++counters_.valve_bad_state;
        status_bad_ = true;
        status_bad_t_ = *t;
      } else {
        status_bad_ = false;
      }
      const double sent = sent_at_[v.last_command_counter & 0x0Fu];
      if (sending_ && (sent == kNever || *t - sent > timeouts_.valve_counter_window)) {
        ++counters_.valve_counter_lag;
        ++status_lag_;
      } else {
        status_lag_ = 0;
      }
    }
  } else if (m == &can::spec::kOperatorJoystick) {
    sig = Signal::kJoystick;
    const auto t = frame_time(f, sig);
    if (!t) return;
    switch (joystick_.check(f, now_ns_)) {
      case can::SafetyVerdict::kAccepted: {
        can::OperatorJoystick v;
        st = can::decode(f, v);
        if (st == can::DecodeStatus::kOk) {
          ++counters_.joy_accepted;
          c.joystick = v.lever_neutral ? 0.0 : v.blade_lever;
          accept(sig, *t);
        }
        break;
      }
      case can::SafetyVerdict::kCorrupt:
        ++counters_.joy_corrupt;
        reject(sig);
        break;
      case can::SafetyVerdict::kStale:
        ++counters_.joy_stale;
        reject(sig);
        break;
      case can::SafetyVerdict::kRepeated:
        ++counters_.joy_repeated;
        reject(sig);
        break;
      case can::SafetyVerdict::kSkipped:
        ++counters_.joy_skipped;
        reject(sig);
        break;
      case can::SafetyVerdict::kWrongFrame:
        ++counters_.joy_wrong;
        reject(sig);
        break;
    }
  }
  // Our own LIFT_VALVE_CMD (echoed on a bus) is not an input.
  if (st != can::DecodeStatus::kOk) {
    ++counters_.can_decode_rejected;
    ++counters_.can_by_status[static_cast<std::size_t>(st)];
    if (sig != Signal::kCount) reject(sig);
  }
}

void ControlIntake::on_nmea(std::string_view bytes, bool end_of_datagram) {
  const auto on_line = [this](std::string_view l) { on_sentence(l); };
  splitter_.feed(bytes, on_line);
  if (end_of_datagram) splitter_.end_of_datagram(on_line);
}

bool ControlIntake::time_advances(double tod, std::optional<double>& last) {
  if (last) {
    const double step = tod - *last;
    if (step == 0.0) {
      ++counters_.nmea_time_repeated;
      return false;
    }
    // Backwards, unless the day rolled over (the last time in its final hour, the new one early).
    if (step < 0.0 && !(*last > kDay - 3600.0 && tod < 3600.0)) {
      ++counters_.nmea_time_back;
      return false;
    }
  }
  last = tod;
  return true;
}

void ControlIntake::on_sentence(std::string_view line) {
  nmea::Sentence s;
  if (parser_.parse(line, s) != nmea::ParseError::kOk) {
    ++counters_.nmea_rejected;
    // Which sentence it was meant to be, when the framing says so ($ttGGA...).
    if (line.size() >= 6) {
      const std::string_view type = line.substr(3, 3);
      if (type == "GGA") reject(Signal::kGga);
      if (type == "GST") reject(Signal::kGst);
      if (type == "HDT") reject(Signal::kHdt);
    }
    return;
  }
  const double t = in_.t;  // sentences carry no stamp of ours: they count at the cycle
  if (const auto* gga = std::get_if<nmea::Gga>(&s)) {
    if (gga->time_of_day_s && !time_advances(*gga->time_of_day_s, gga_tod_)) {
      ++counters_.nmea_rejected;
      reject(Signal::kGga);
      return;
    }
    const bool position = gga->has_position && gga->altitude_msl_m.has_value();
    Eigen::Vector3d p_IA_I = Eigen::Vector3d::Zero();
    if (position) {
      const double h = *gga->altitude_msl_m + gga->geoid_separation_m.value_or(geoid_separation_);
      p_IA_I = frame_.to_I(gga->lat_deg, gga->lon_deg, h);
      // Off the worksite: refused like a corrupt sentence (the signal goes stale, a FAULT if it
      // lasts), never fused — the filter would re-anchor to it after gate_max_rejects epochs.
      const double off = p_IA_I.cwiseAbs().maxCoeff();
      if (!(off <= max_fix_distance_)) {
        ++counters_.nmea_rejected;
        ++counters_.gga_off_site;
        counters_.gga_off_site_last_m = off;
        reject(Signal::kGga);
        return;
      }
    }
    ++counters_.nmea_accepted;
    ++counters_.gga;
    accept(Signal::kGga, t);
    in_.gnss_new = true;
    in_.gnss.quality = gga->has_position ? quality_of(gga->quality) : control::FixQuality::kNone;
    gga_position_ = position;
    if (gga_position_) {
      in_.gnss.p_IA_I = p_IA_I;
    } else {
      in_.gnss.quality = control::FixQuality::kNone;
    }
    in_.gnss.sigma_enu = gst_sigma_;
  } else if (const auto* gst = std::get_if<nmea::Gst>(&s)) {
    if (!time_advances(gst->time_of_day_s, gst_tod_)) {
      ++counters_.nmea_rejected;
      reject(Signal::kGst);
      return;
    }
    ++counters_.nmea_accepted;
    ++counters_.gst;
    accept(Signal::kGst, t);
    gst_sigma_ = Eigen::Vector3d(gst->sigma_lon_m.value_or(0.0), gst->sigma_lat_m.value_or(0.0),
                                 gst->sigma_alt_m.value_or(0.0));
  } else if (const auto* hdt = std::get_if<nmea::Hdt>(&s)) {
    ++counters_.nmea_accepted;
    ++counters_.hdt;
    accept(Signal::kHdt, t);
    if (hdt->heading_rad) {
      in_.heading_new = true;
      in_.heading.yaw_I = geometry::yaw_from_true_heading(*hdt->heading_rad);
      in_.heading.sigma = 0.0;
    }
  }
}

}  // namespace dozer::control_intake
