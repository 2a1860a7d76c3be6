#include "dozer/closedloop/closed_loop.hpp"

#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <stdexcept>

#include "dozer/config/config.hpp"
#include "dozer/control/control_step.hpp"
#include "dozer/control/machine_model.hpp"
#include "dozer/control/params.hpp"
#include "dozer/geometry/rotation.hpp"
#include "dozer/mapping/config.hpp"
#include "dozer/mapping/elevation_map.hpp"
#include "dozer/mapping/integrator.hpp"
#include "dozer/mapping/machine_model.hpp"
#include "dozer/mapping/nominal_path.hpp"
#include "dozer/mapping/pose_history.hpp"
#include "dozer/sim/runner.hpp"

namespace dozer::closedloop {
namespace {

constexpr double kPi = 3.14159265358979323846;

// The `section:` of a service config file as its own YAML text (the other sections belong to
// the service shell and are not read here).
template <class T>
T load_section(const std::filesystem::path& file, const char* section) {
  const YAML::Node root = YAML::LoadFile(file.string());
  if (!root[section]) return T{};
  YAML::Emitter e;
  e << root[section];
  return config::load_string<T>(e.c_str(), file.string() + " (" + section + ")");
}

control::FixQuality quality(sim::sensors::FixQuality q) {
  switch (q) {
    case sim::sensors::FixQuality::kFixed: return control::FixQuality::kRtkFixed;
    case sim::sensors::FixQuality::kFloat: return control::FixQuality::kRtkFloat;
    default: return control::FixQuality::kNone;
  }
}

// Collects what one runner step emitted, as the control core's inputs.
class Sink : public sim::SimSink {
 public:
  control::ControlInputs in;
  std::vector<sim::sensors::LidarFrame> frames;  // this step's frames (integrated after control)
  bool engage = false;
  double target = 0.55;
  bool feedforward = true;
  bool ff_option = true;

  void begin() {
    in.imu_count = 0;
    in.gnss_new = false;
    in.heading_new = false;
    frames.clear();
  }
  void on_imu(const sim::sensors::ImuSample& s) override {
    if (in.imu_count >= control::ControlInputs::kMaxImu) return;
    auto& x = in.imu[static_cast<std::size_t>(in.imu_count++)];
    x.t = s.t;
    x.m.w_V = s.w_IV_V;
    x.m.f_V = s.f_V;
  }
  void on_lift_joint(const sim::sensors::LiftJointSample& s) override {
    in.can.t_lift = s.t;
    in.can.beta = s.beta;
    in.can.beta_rate = s.beta_rate;
  }
  void on_track_rpm(const sim::sensors::TrackRpmSample& s) override {
    in.can.t_rpm = s.t;
    in.can.omega_left = s.rpm[0] * 2.0 * kPi / 60.0;
    in.can.omega_right = s.rpm[1] * 2.0 * kPi / 60.0;
  }
  void on_hst_pressure(const sim::sensors::HstPressureSample& s) override {
    in.can.t_hst = s.t;
    in.can.dp_left = s.dp[0];
    in.can.dp_right = s.dp[1];
  }
  void on_joystick(const sim::sensors::JoystickSample& s) override { in.can.joystick = s.lever; }
  void on_gnss(const sim::sensors::GnssSample& s) override {
    if (s.has_position && s.quality != sim::sensors::FixQuality::kLost) {
      in.gnss_new = true;
      in.gnss.p_IA_I = s.p_IA_I;
      in.gnss.sigma_enu = Eigen::Vector3d(s.sigma_east, s.sigma_north, s.sigma_up);
      in.gnss.quality = quality(s.quality);
    }
    if (s.has_heading) {
      in.heading_new = true;
      in.heading.yaw_I = geometry::yaw_from_true_heading(s.heading);
      in.heading.sigma = s.sigma_heading;
    }
  }
  void on_lidar_frame(const sim::sensors::LidarFrame& f) override { frames.push_back(f); }
  void on_operator(const sim::OperatorEvent& e) override {
    engage = e.engage;
    target = e.target_c_ld;
    feedforward = e.feedforward && ff_option;
  }
};

void write_path_row(std::ofstream& f, const mapping::NominalPath& p, double d_L) {
  f << p.t << ',' << p.seq << ',' << (p.valid ? 1 : 0) << ',' << p.start_I.x() << ',' << p.start_I.y() << ','
    << p.start_I.z() << ',' << p.heading << ',' << p.confidence << ',' << (p.valid ? "" : p.invalid_reason);
  for (double s = 0.0; s <= d_L + 1e-9; s += 0.5) {
    f << ',';
    if (p.valid && !p.curve.empty()) f << p.curve.evaluate(s).z;
  }
  f << '\n';
}

// The observed cells of `map` inside [lo, hi] (m, I) grown by a margin: x, y (cell centre), z [m],
// variance [m²] (as fused, without forgetting), count.
void write_map_csv(const std::filesystem::path& file, const mapping::ElevationMap& map, Eigen::Vector2d lo,
                   Eigen::Vector2d hi) {
  constexpr double kMargin = 10.0;  // [m] beyond the blade's path: what the lidar saw around it
  std::ofstream f(file);
  if (!f) throw std::runtime_error("cannot write " + file.string());
  f << "x,y,z,variance,count\n";
  const double res = map.resolution();
  const mapping::CellIndex a = mapping::index_of(lo - Eigen::Vector2d::Constant(kMargin), res);
  const mapping::CellIndex b = mapping::index_of(hi + Eigen::Vector2d::Constant(kMargin), res);
  for (std::int32_t iy = a.iy; iy <= b.iy; ++iy) {
    for (std::int32_t ix = a.ix; ix <= b.ix; ++ix) {
      const mapping::CellIndex c{ix, iy};
      const mapping::Cell* cell = map.find_cell(c);
      if (cell == nullptr || !cell->observed()) continue;
      const mapping::Position p = mapping::center_of(c, res);
      f << p.x() << ',' << p.y() << ',' << cell->z << ',' << cell->variance << ',' << cell->count << '\n';
    }
  }
  if (!f) throw std::runtime_error("cannot write " + file.string());
}

}  // namespace

RunResult run_closed_loop(const ClosedLoopOptions& o) {
  sim::RunnerInputs inputs = sim::load_runner_inputs(o.scenario, o.machine);
  if (o.pass_length) inputs.scenario.scenario.pass_length = *o.pass_length;
  auto cp = load_section<control::ControlParams>(o.control_config, "control");
  auto mp = load_section<mapping::MappingParams>(o.mapping_config, "mapping");
  // The plant's machine description, with the configs' explicit `machine_override:` if any.
  control::apply(machine::with_override(inputs.machine, machine::load_override(o.control_config)), cp);
  mapping::apply(machine::with_override(inputs.machine, machine::load_override(o.mapping_config)), mp);
  if (const std::string err = mapping::validate(mp); !err.empty())
    throw std::invalid_argument(o.mapping_config.string() + ": " + err);

  sim::RunnerOptions ro;
  ro.seed = o.seed;
  ro.step = cp.period;
  ro.duration = o.duration;
  ro.lidar = sim::LidarMode::kInline;
  ro.run_dir = o.out;
  if (!o.out.empty()) std::filesystem::create_directories(o.out);

  Sink sink;
  sink.ff_option = o.feedforward;
  sim::Runner runner(inputs, ro, &sink);
  control::ControlStep control(cp);
  mapping::ElevationMap map(mp.grid, mp.forget);
  mapping::PoseHistory history;
  mapping::CloudIntegrator integrator(mp);
  mapping::NominalPathFitter fitter(mp.path);

  std::ofstream control_csv, paths_csv;
  if (!o.out.empty()) {
    control_csv.open(o.out / "control.csv");
    paths_csv.open(o.out / "paths.csv");
    control_csv.precision(10);  // dozer-report recomputes the summary from this file
    paths_csv.precision(10);
    if (!control_csv || !paths_csv) throw std::runtime_error("cannot write into " + o.out.string());
    control_csv << "t,distance,mode,subtask,engaged,c_L_raw,c_L_filtered,alpha,c_Ld,slip_left,slip_right,"
                   "z_d,zdot_d,z_G,dzG_ds,z_edge,z_edge_true,valve,feedforward_active,faults,compute_us,"
                   "path_age,spool_true\n";
    paths_csv << "t,seq,valid,start_x,start_y,start_z,heading,confidence,invalid_reason";
    for (double s = 0.0; s <= mp.path.d_L + 1e-9; s += 0.5) paths_csv << ",z_" << s;
    paths_csv << '\n';
  }

  RunResult res;
  RunSeries& series = res.series;
  series.period = cp.period;
  series.s0 = cp.blade.s0;
  series.spool_deadband = runner.plant().machine().valve.deadband;
  series.rows.reserve(8192);
  series.compute_us.reserve(32768);

  // Mapping state: the path handed to control and the lidar frames it includes.
  mapping::NominalPath path;        // copy of the newest fit in use by control
  bool path_new = false;            // fitted, not yet seen by control
  constexpr double kNoFrame = -std::numeric_limits<double>::infinity();
  double newest_frame_t0 = kNoFrame;  // [s] stamp of the newest integrated frame
  double path_frame_t0 = kNoFrame;    // [s] the newest frame included in `path`
  FrameLatencyTimer latency;
  double next_fit = mp.path.period;
  std::vector<float> x, y, z, tt;
  long cycle = 0;
  const double cut0 = runner.plant().state().cut_bank_volume;

  Eigen::Vector2d lo_xy = runner.plant().state().p_IE_I.head<2>(), hi_xy = lo_xy;  // the edge's extent
  while (!runner.finished()) {
    sink.begin();
    runner.step();
    const double t = runner.time();
    lo_xy = lo_xy.cwiseMin(runner.plant().state().p_IE_I.head<2>());
    hi_xy = hi_xy.cwiseMax(runner.plant().state().p_IE_I.head<2>());
    control::ControlInputs& in = sink.in;
    in.t = t;
    in.op.engage = sink.engage;
    in.op.c_Ld = sink.target;
    in.op.feedforward = sink.feedforward;
    in.path.curve = path.valid ? &path.curve : nullptr;
    in.path.start_I = path.start_I.head<2>();
    in.path.heading = path.heading;
    in.path.t_fit = path.valid ? path.t : -1e9;
    in.path.valid = path.valid;
    in.path.rejected = false;
    if (path_new) latency.on_path(t, path_frame_t0, path.valid, series.lidar_to_path_latency);
    path_new = false;

    const auto c0 = std::chrono::steady_clock::now();
    const control::ControlOutputs& out = control.step(in);
    const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - c0).count();
    series.compute_us.push_back(us);
    // No deadline in-process (the plant waits for the step): compute times are recorded as a
    // figure, never fed back as a loop overrun (the RT shell does that against its 5 ms).
    runner.set_valve_command(out.send_valve ? out.valve : 0.0);

    // Vehicle states at 100 Hz into the pose history (as dozer-control publishes them).
    if (cycle % 2 == 0 && out.localization != control::LocStatus::kUninitialized) {
      mapping::VehicleSample v;
      v.t = t;
      v.p_IV_I = out.p_IV_I;
      v.q_IV = out.q_IV;
      v.pose_covariance = out.pose_covariance;
      v.p_IE_I = out.p_IE_I;
      v.q_IE = out.q_IE;
      history.push(v);
    }
    for (const auto& f : sink.frames) {
      const std::size_t n = f.points.size();
      x.resize(n);
      y.resize(n);
      z.resize(n);
      tt.resize(n);
      for (std::size_t i = 0; i < n; ++i) {
        x[i] = f.points[i].p_s.x();
        y[i] = f.points[i].p_s.y();
        z[i] = f.points[i].p_s.z();
        tt[i] = f.points[i].t;
      }
      map.set_time_origin(f.t0);
      const mapping::FrameResult fr = integrator.integrate(mapping::CloudView{f.t0, x, y, z, tt, {}}, history, map);
      if (fr.pose_ok) newest_frame_t0 = std::max(newest_frame_t0, f.t0);
    }
    res.lidar_frames += sink.frames.size();
    // Nominal path every path.period from the estimated edge along the estimated heading.
    if (t + 1e-9 >= next_fit) {
      next_fit += mp.path.period;
      if (out.localization == control::LocStatus::kOk && map.has_time_origin()) {
        const mapping::NominalPath& p = fitter.fit(map, t, out.p_IE_I, geometry::yaw_of(out.q_IV), false, newest_frame_t0);
        ++res.paths;
        if (paths_csv.is_open()) write_path_row(paths_csv, p, mp.path.d_L);
        if (p.valid) {
          ++res.valid_paths;
          path = p;
          path_new = true;
          path_frame_t0 = newest_frame_t0;
          // Map error ahead of the blade: fitted points' cells vs the current true surface.
          const auto& terrain = runner.plant().terrain();
          const Eigen::Vector2d dir(std::cos(p.heading), std::sin(p.heading));
          for (double s = 0.5; s <= mp.path.d_L; s += mp.path.step) {
            const Eigen::Vector2d q = p.start_I.head<2>() + s * dir;
            const mapping::CellIndex c = mapping::index_of(q, map.resolution());
            const mapping::Cell* cell = map.find_cell(c);
            if (cell == nullptr || !cell->observed()) continue;
            const mapping::Position cc = mapping::center_of(c, map.resolution());
            series.map_errors.push_back(static_cast<double>(cell->z) - terrain.surface_height(cc.x(), cc.y()));
          }
        }
      }
    }
    // Records every 20 ms.
    if (cycle % 4 == 3) {
      ControlRecord r;
      r.t = t;
      r.distance = runner.plant().state().distance;
      r.mode = static_cast<int>(out.mode);
      r.subtask = static_cast<int>(out.subtask);
      r.engaged = sink.engage;
      r.c_L_raw = out.c_L_raw;
      r.c_L_filtered = out.c_L_filtered;
      r.alpha = out.alpha;
      r.c_Ld = out.c_Ld;
      r.slip_left = out.slip_left;
      r.slip_right = out.slip_right;
      r.z_d = out.z_d;
      r.zdot_d = out.zdot_d;
      r.z_G = out.z_G;
      r.dzG_ds = out.dzG_ds;
      r.z_edge = out.z_edge;
      r.z_edge_true = runner.plant().state().p_IE_I.z();
      r.spool_true = runner.plant().state().spool;
      r.valve = out.send_valve ? out.valve : 0.0;
      r.feedforward_active = out.feedforward_active;
      r.faults = out.fault_flags;
      r.compute_us = us;
      r.path_age = path.valid ? t - path.t : 0.0;
      series.rows.push_back(r);
      if (control_csv.is_open()) {
        control_csv << r.t << ',' << r.distance << ',' << r.mode << ',' << r.subtask << ',' << (r.engaged ? 1 : 0)
                    << ',' << r.c_L_raw << ',' << r.c_L_filtered << ',' << r.alpha << ',' << r.c_Ld << ','
                    << r.slip_left << ',' << r.slip_right << ',' << r.z_d << ',' << r.zdot_d << ',' << r.z_G << ','
                    << r.dzG_ds << ',' << r.z_edge << ',' << r.z_edge_true << ',' << r.valve << ','
                    << (r.feedforward_active ? 1 : 0) << ',' << r.faults << ',' << r.compute_us << ','
                    << r.path_age << ',' << r.spool_true << '\n';
      }
    }
    if (o.progress && cycle % 200 == 199)
      o.progress(t, runner.plant().state().distance, static_cast<int>(out.mode), out.c_L_filtered);
    ++cycle;
  }
  if (!o.out.empty()) write_map_csv(o.out / "map.csv", map, lo_xy, hi_xy);
  series.soil_moved_m3 = runner.plant().state().cut_bank_volume - cut0;
  res.sim_time = runner.time();
  res.summary = compute_summary(series);
  runner.finish({{"control_loop_overruns", static_cast<double>(res.summary.loop_overruns)},
                 {"paths", static_cast<double>(res.paths)}});
  if (!o.out.empty()) {
    std::ofstream j(o.out / "summary.json");
    j << to_json(res.summary);
    if (!j) throw std::runtime_error("cannot write " + (o.out / "summary.json").string());
  }
  return res;
}

}  // namespace dozer::closedloop
