#include "dozer/control_intake/intake.hpp"

#include <variant>

#include "dozer/can/messages.hpp"
#include "dozer/geometry/rotation.hpp"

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

}  // namespace

ControlIntake::ControlIntake(const IntakeConfig& c)
    : frame_(c.origin),
      geoid_separation_(c.geoid_separation),
      joystick_(can::SafetyRxConfig{can::spec::kOperatorJoystick.id,
                                    static_cast<std::int64_t>(c.joystick_timeout * 1e9), 3}) {}

void ControlIntake::begin_cycle(double t, std::int64_t now_ns, std::int64_t stamp_to_t_ns) {
  now_ns_ = now_ns;
  stamp_to_t_ns_ = stamp_to_t_ns;
  in_.t = t;
  in_.imu_count = 0;
  in_.gnss_new = false;
  in_.heading_new = false;
}

void ControlIntake::end_cycle() {
  if (!joystick_.fresh(now_ns_)) in_.can.joystick = 0.0;  // no joystick node: no override
}

void ControlIntake::on_can_frame(const can::Frame& f) {
  ++counters_.can_frames;
  const double t = static_cast<double>(f.stamp_ns + stamp_to_t_ns_) * 1e-9;
  const can::MessageSpec* m = can::find_message(f);
  if (m == nullptr) {
    ++counters_.can_unknown;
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
        ++counters_.imu_overflow;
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
    switch (joystick_.check(f, now_ns_)) {
      case can::SafetyVerdict::kAccepted: {
        can::OperatorJoystick v;
        st = can::decode(f, v);
        if (st == can::DecodeStatus::kOk) {
          ++counters_.joy_accepted;
          c.joystick = v.lever_neutral ? 0.0 : v.blade_lever;
        }
        break;
      }
      case can::SafetyVerdict::kCorrupt:
        ++counters_.joy_corrupt;
        break;
      case can::SafetyVerdict::kStale:
        ++counters_.joy_stale;
        break;
      case can::SafetyVerdict::kRepeated:
        ++counters_.joy_repeated;
        break;
      case can::SafetyVerdict::kSkipped:
        ++counters_.joy_skipped;
        break;
      case can::SafetyVerdict::kWrongFrame:
        ++counters_.joy_wrong;
        break;
    }
  }
  // SSI, LIFT_VALVE_STATUS (and our own command echoed on a bus) are not used by the loop.
  if (st != can::DecodeStatus::kOk) {
    ++counters_.can_decode_rejected;
    ++counters_.can_by_status[static_cast<std::size_t>(st)];
  }
}

void ControlIntake::on_nmea(std::string_view bytes, bool end_of_datagram) {
  const auto on_line = [this](std::string_view l) { on_sentence(l); };
  splitter_.feed(bytes, on_line);
  if (end_of_datagram) splitter_.end_of_datagram(on_line);
}

void ControlIntake::on_sentence(std::string_view line) {
  nmea::Sentence s;
  if (parser_.parse(line, s) != nmea::ParseError::kOk) {
    ++counters_.nmea_rejected;
    return;
  }
  ++counters_.nmea_accepted;
  if (const auto* gga = std::get_if<nmea::Gga>(&s)) {
    ++counters_.gga;
    in_.gnss_new = true;
    in_.gnss.quality = gga->has_position ? quality_of(gga->quality) : control::FixQuality::kNone;
    if (gga->has_position && gga->altitude_msl_m) {
      const double h = *gga->altitude_msl_m + gga->geoid_separation_m.value_or(geoid_separation_);
      in_.gnss.p_IA_I = frame_.to_I(gga->lat_deg, gga->lon_deg, h);
    } else {
      in_.gnss.quality = control::FixQuality::kNone;
    }
    in_.gnss.sigma_enu = gst_sigma_;
  } else if (const auto* gst = std::get_if<nmea::Gst>(&s)) {
    ++counters_.gst;
    gst_sigma_ = Eigen::Vector3d(gst->sigma_lon_m.value_or(0.0), gst->sigma_lat_m.value_or(0.0),
                                 gst->sigma_alt_m.value_or(0.0));
  } else if (const auto* hdt = std::get_if<nmea::Hdt>(&s)) {
    ++counters_.hdt;
    if (hdt->heading_rad) {
      in_.heading_new = true;
      in_.heading.yaw_I = geometry::yaw_from_true_heading(*hdt->heading_rad);
      in_.heading.sigma = 0.0;
    }
  }
}

}  // namespace dozer::control_intake
