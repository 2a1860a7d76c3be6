#include "dozer/sim/bus_encoder.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "dozer/can/messages.hpp"

namespace dozer::sim {

namespace {

constexpr double kRpmToRadPerS = 2.0 * std::numbers::pi / 60.0;

nmea::FixQuality gga_quality(sensors::FixQuality q) {
  switch (q) {
    case sensors::FixQuality::kFixed:
      return nmea::FixQuality::kRtkFixed;
    case sensors::FixQuality::kFloat:
      return nmea::FixQuality::kRtkFloat;
    case sensors::FixQuality::kLost:
      return nmea::FixQuality::kInvalid;
  }
  return nmea::FixQuality::kInvalid;
}

}  // namespace

std::int64_t stamp_ns(std::int64_t epoch_ns, double t) {
  return epoch_ns + static_cast<std::int64_t>(std::llround(t * 1e9));
}

void BusEncoder::encode(const sensors::SensorOutputs& samples, BusTraffic& traffic) {
  encode_can(samples, traffic.frames);
  encode_nmea(samples.gnss, traffic.sentences);
}

void BusEncoder::encode_can(const sensors::SensorOutputs& samples,
                            std::vector<can::Frame>& frames) {
  can::Frame f;
  auto send = [&](double t) {
    f.stamp_ns = stamp_ns(options_.epoch_ns, t);
    frames.push_back(f);
  };
  for (const auto& x : samples.imu) {
    can::AngularRate ari;
    ari.w_x = x.w_IV_V.x();
    ari.w_y = x.w_IV_V.y();
    ari.w_z = x.w_IV_V.z();
    can::encode(ari, f);
    send(x.t);
    can::Acceleration accs;
    accs.f_x = x.f_V.x();
    accs.f_y = x.f_V.y();
    accs.f_z = x.f_V.z();
    can::encode(accs, f);
    send(x.t);
  }
  for (const auto& x : samples.lift_joint) {
    can::encode(can::BladeJoint{x.beta, x.beta_rate}, f);
    send(x.t);
  }
  for (const auto& x : samples.track_rpm) {
    can::encode(can::TrackSpeed{x.rpm[0] * kRpmToRadPerS, x.rpm[1] * kRpmToRadPerS}, f);
    send(x.t);
  }
  for (const auto& x : samples.hst_pressure) {
    // Δp_m = p_A − p_B (docs/protocols.md): the low side sits at the charge pressure.
    const double pc = options_.hst_charge_pressure;
    can::encode(can::HstPressure{pc + std::max(x.dp[0], 0.0), pc + std::max(-x.dp[0], 0.0),
                                 pc + std::max(x.dp[1], 0.0), pc + std::max(-x.dp[1], 0.0)},
                f);
    send(x.t);
  }
  for (const auto& x : samples.joystick) {
    can::OperatorJoystick j;
    j.blade_lever = x.lever;
    j.auto_engage = x.engage;
    j.lever_neutral = std::abs(x.lever) < 0.02;
    j.counter = joystick_counter_;
    joystick_counter_ = static_cast<std::uint8_t>((joystick_counter_ + 1u) & 0x0Fu);
    can::encode(j, f);
    send(x.t);
  }
  // SSI at 10 ms (every other IMU sample): the IMU's tilt from its accelerometers, as a static
  // inclinometer reports it (roll = atan2(f_y, f_z), pitch positive nose down).
  for (const auto& x : samples.imu) {
    if (x.t + 1e-9 < next_ssi_t_) continue;
    next_ssi_t_ = x.t + kSsiPeriod - 1e-6;
    can::SlopeSensor ssi;
    ssi.roll = std::atan2(x.f_V.y(), x.f_V.z());
    ssi.pitch = std::atan2(-x.f_V.x(), std::hypot(x.f_V.y(), x.f_V.z()));
    ssi.pitch_rate = x.w_IV_V.y();
    can::encode(ssi, f);
    send(x.t);
  }
}

void BusEncoder::encode_nmea(const std::vector<sensors::GnssSample>& epochs,
                             std::vector<NmeaSentence>& sentences) const {
  NmeaSentence s;
  auto put = [&](std::size_t n) {
    if (n == 0) return;
    s.size = n;
    sentences.push_back(s);
  };
  for (const auto& g : epochs) {
    const std::int64_t ns = stamp_ns(options_.epoch_ns, g.t);
    const double tod = static_cast<double>(ns % 86'400'000'000'000) * 1e-9;
    nmea::Gga gga;
    gga.time_of_day_s = tod;
    gga.satellites = static_cast<std::uint8_t>(std::clamp(g.satellites, 0, 99));
    gga.quality = gga_quality(g.quality);
    if (g.has_position && gga.quality != nmea::FixQuality::kInvalid) {
      gga.has_position = true;
      gga.lat_deg = g.lat_deg;
      gga.lon_deg = g.lon_deg;
      gga.hdop = g.hdop;
      gga.altitude_msl_m = g.h - options_.geoid_separation;
      gga.geoid_separation_m = options_.geoid_separation;
      gga.age_of_differential_s = g.age_of_corrections;
    }
    put(nmea::write(gga, s.text));
    nmea::Hdt hdt;
    if (g.has_heading) hdt.heading_rad = g.heading;
    put(nmea::write(hdt, s.text));
    if (g.has_position) {
      nmea::Gst gst;
      gst.time_of_day_s = tod;
      const double major = std::max(g.sigma_east, g.sigma_north);
      const double minor = std::min(g.sigma_east, g.sigma_north);
      gst.rms_m = std::hypot(g.sigma_east, g.sigma_north);
      gst.sigma_major_m = major;
      gst.sigma_minor_m = minor;
      gst.orientation_rad = g.sigma_north >= g.sigma_east ? 0.0 : std::numbers::pi / 2.0;
      gst.sigma_lat_m = g.sigma_north;
      gst.sigma_lon_m = g.sigma_east;
      gst.sigma_alt_m = g.sigma_up;
      put(nmea::write(gst, s.text));
    }
  }
}

can::Frame BusEncoder::valve_status(const ValveDriverReport& r) const {
  can::LiftValveStatus st;
  st.spool_position = r.spool;
  const double i = std::abs(r.spool) > 0.01 ? 0.2 + 0.6 * std::abs(r.spool) : 0.0;
  st.current_a = r.spool > 0.0 ? i : 0.0;
  st.current_b = r.spool < 0.0 ? i : 0.0;
  if (r.rejecting) {
    st.state = can::ValveDriverState::kNeutralRejected;
  } else if (r.timed_out) {
    st.state = can::ValveDriverState::kNeutralTimeout;
  } else {
    st.state = can::ValveDriverState::kActive;
  }
  st.last_command_counter = r.last_command_counter;
  const can::SafetyRxCounters& c = r.checker;
  st.rejected_commands = static_cast<std::uint8_t>(
      (c.wrong_frame + c.corrupt + c.stale + c.repeated + c.skipped) & 0xFFu);
  can::Frame f;
  can::encode(st, f);
  f.stamp_ns = stamp_ns(options_.epoch_ns, r.t);
  return f;
}

}  // namespace dozer::sim
