#include "dozer/sim/sensors/sensors_config.hpp"

#include "dozer/config/config.hpp"
#include "dozer/config/eigen.hpp"

namespace dozer::sim::sensors {

// Fix quality by its GGA meaning.
constexpr dozer::config::EnumNames<FixQuality, 3> config_enum_names(FixQuality) {
  return {{{"fixed", FixQuality::kFixed}, {"float", FixQuality::kFloat}, {"lost", FixQuality::kLost}}};
}

constexpr dozer::config::EnumNames<ScanModel, 2> config_enum_names(ScanModel) {
  return {{{"zigzag", ScanModel::kZigzag}, {"spinning", ScanModel::kSpinning}}};
}

namespace {

using dozer::config::Node;
using dozer::config::non_negative;
using dozer::config::positive;
using dozer::config::Range;

void outages(const Node& n, std::vector<Outage>& o) { n.get("outages", o); }

}  // namespace

void read(const Node& n, ScalarNoiseParams& p) {
  n.get("bias", p.bias);
  n.get("bias_walk", p.bias_walk, non_negative());
  n.get("sigma", p.sigma, non_negative());
}

void read(const Node& n, VectorNoiseParams& p) {
  n.get("bias", p.bias);
  n.get("bias_walk", p.bias_walk, non_negative());
  n.get("sigma", p.sigma, non_negative());
}

void read(const Node& n, Outage& o) {
  n.require("t_begin", o.t_begin);
  n.require("t_end", o.t_end);
  n.expect(o.t_end >= o.t_begin, "t_end", "must be >= t_begin");
}

void read(const Node& n, ImuParams& p) {
  n.get("rate_hz", p.rate_hz, Range{1.0, 10000.0});
  n.get("gyro", p.gyro);
  n.get("accel", p.accel);
  n.get("engine_amplitude", p.engine_amplitude, non_negative());
  n.get("engine_hz", p.engine_hz, non_negative());
  n.get("track_accel_per_speed", p.track_accel_per_speed, non_negative());
  n.get("track_gyro_per_speed", p.track_gyro_per_speed, non_negative());
  outages(n, p.outages);
}

void read(const Node& n, LiftJointParams& p) {
  n.get("rate_hz", p.rate_hz, Range{1.0, 10000.0});
  n.get("angle", p.angle);
  n.get("rate", p.rate);
  n.get("angle_step", p.angle_step, non_negative());
  n.get("rate_step", p.rate_step, non_negative());
  outages(n, p.outages);
}

void read(const Node& n, TrackRpmParams& p) {
  n.get("rate_hz", p.rate_hz, Range{1.0, 10000.0});
  n.get("noise", p.noise);
  n.get("step", p.step, non_negative());
  outages(n, p.outages);
}

void read(const Node& n, HstPressureParams& p) {
  n.get("rate_hz", p.rate_hz, Range{1.0, 10000.0});
  n.get("lag", p.lag, non_negative());
  n.get("noise", p.noise);
  n.get("step", p.step, non_negative());
  outages(n, p.outages);
}

void read(const Node& n, JoystickParams& p) {
  n.get("rate_hz", p.rate_hz, Range{1.0, 10000.0});
  n.get("sigma", p.sigma, non_negative());
  n.get("step", p.step, non_negative());
  outages(n, p.outages);
}

void read(const Node& n, FixEpisode& e) {
  n.require("t_begin", e.t_begin);
  n.require("quality", e.quality);
}

void read(const Node& n, FixMarkovParams& m) {
  n.get("mean_fixed", m.mean_fixed, positive());
  n.get("mean_float", m.mean_float, positive());
  n.get("mean_lost", m.mean_lost, positive());
  n.get("p_fixed_to_lost", m.p_fixed_to_lost, Range{0.0, 1.0});
  n.get("p_float_to_lost", m.p_float_to_lost, Range{0.0, 1.0});
  n.get("p_lost_to_fixed", m.p_lost_to_fixed, Range{0.0, 1.0});
}

void read(const Node& n, GnssParams& p) {
  n.get("rate_hz", p.rate_hz, Range{0.1, 100.0});
  n.get("latency", p.latency, Range{0.0, 2.0});
  n.get("episodes", p.episodes);
  for (std::size_t i = 1; i < p.episodes.size(); ++i) {
    n.expect(p.episodes[i].t_begin >= p.episodes[i - 1].t_begin, "episodes", "t_begin must not decrease");
  }
  n.get("markov", p.markov);
  n.get("initial", p.initial);
  n.get("markov_params", p.markov_params);
  n.get("sigma_fixed_h", p.sigma_fixed_h, non_negative());
  n.get("sigma_fixed_v", p.sigma_fixed_v, non_negative());
  n.get("sigma_float_h", p.sigma_float_h, non_negative());
  n.get("sigma_float_v", p.sigma_float_v, non_negative());
  n.get("tau_float", p.tau_float, positive());
  n.get("sigma_heading_fixed", p.sigma_heading_fixed, non_negative());
  n.get("sigma_heading_float", p.sigma_heading_float, non_negative());
  outages(n, p.outages);
}

void read(const Node& n, ScanPatternParams& p) {
  // The model first: `model: spinning` starts from the spinning lidar's defaults
  // (spinning_pattern(): 1024 columns × 128 channels, 360° × 45°, 10 Hz), which the keys
  // below may then change.
  ScanModel model = p.model;
  n.get("model", model);
  if (model != p.model) p = model == ScanModel::kSpinning ? spinning_pattern() : ScanPatternParams{};
  n.get("h_fov", p.h_fov, Range{0.01, 6.2832});
  n.get("v_min", p.v_min, Range{-1.5708, 1.5708});
  n.get("v_max", p.v_max, Range{-1.5708, 1.5708});
  n.expect(p.v_max > p.v_min, "v_max", "must be > v_min");
  n.get("lines", p.lines, Range{1, 10000});
  n.get("points_per_line", p.points_per_line, Range{2, 10000});
  n.get("frame_period", p.frame_period, Range{0.001, 10.0});
  n.get("interlace", p.interlace, Range{1, 64});
  n.expect(p.model == ScanModel::kZigzag || p.interlace == 1, "interlace", "must be 1 for model spinning");
}

void read(const Node& n, DustParams& p) {
  n.get("rate_hz", p.rate_hz, non_negative());
  n.get("x_min", p.x_min);
  n.get("x_max", p.x_max);
  n.expect(p.x_max > p.x_min, "x_max", "must be > x_min");
  n.get("z_min", p.z_min);
  n.get("z_max", p.z_max);
  n.expect(p.z_max > p.z_min, "z_max", "must be > z_min");
  n.get("margin_y", p.margin_y, non_negative());
}

void read(const Node& n, LidarParams& p) {
  n.get("pattern", p.pattern);
  n.get("range_min", p.range_min, non_negative());
  n.get("range_max", p.range_max, positive());
  n.expect(p.range_max > p.range_min, "range_max", "must be > range_min");
  n.get("sigma_range", p.sigma_range, non_negative());
  n.get("range_bias", p.range_bias);
  n.get("sigma_angle", p.sigma_angle, non_negative());
  n.get("dust", p.dust);
  n.get("reflectivity_ground", p.reflectivity_ground, Range{0.0, 1.0});
  n.get("reflectivity_blade", p.reflectivity_blade, Range{0.0, 1.0});
  n.get("reflectivity_dust", p.reflectivity_dust, Range{0.0, 1.0});
  n.get("intensity_range_ref", p.intensity_range_ref, positive());
  outages(n, p.outages);
}

void read(const Node& n, SensorsConfig& c) {
  n.get("imu", c.imu);
  n.get("lift_joint", c.lift_joint);
  n.get("track_rpm", c.track_rpm);
  n.get("hst_pressure", c.hst_pressure);
  n.get("joystick", c.joystick);
  n.get("gnss", c.gnss);
  n.get("lidar_enabled", c.lidar_enabled);
  n.get("lidar", c.lidar);
}

SensorsConfig load_sensors(const YAML::Node& sensors, const std::string& name) {
  if (!sensors || sensors.IsNull()) {
    return SensorsConfig{};
  }
  // Re-parsed from text: positions in messages refer to the `sensors:` subtree.
  return load_sensors_string(YAML::Dump(sensors), name);
}

SensorsConfig load_sensors_string(const std::string& yaml, const std::string& name) {
  return dozer::config::load_string<SensorsConfig>(yaml, name);
}

}  // namespace dozer::sim::sensors
