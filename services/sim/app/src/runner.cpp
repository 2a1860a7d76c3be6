#include "dozer/sim/runner.hpp"

#include <cmath>
#include <mutex>
#include <stdexcept>

#include "dozer/can/messages.hpp"
#include "dozer/sim/sensors/sensors_config.hpp"
#include "lidar_thread.hpp"
#include "lidar_worker.hpp"
#include "truth_log.hpp"

namespace dozer::sim {

namespace fs = std::filesystem;

const char* to_string(OperatorMode m) {
  switch (m) {
    case OperatorMode::kWaiting:
      return "waiting";
    case OperatorMode::kDriving:
      return "driving";
    case OperatorMode::kEngaged:
      return "engaged";
    case OperatorMode::kFinished:
      return "finished";
    case OperatorMode::kReturning:
      return "returning";
  }
  return "?";
}

RunnerInputs load_runner_inputs(const fs::path& scenario, const fs::path& machine,
                                const dozer::config::Overrides& scenario_overrides) {
  RunnerInputs in;
  in.scenario_path = scenario;
  in.scenario = load_scenario(scenario, scenario_overrides);
  in.machine_path = machine.empty() ? fs::path(in.scenario.machine) : machine;
  // A scenario names its machine as a source-tree path ("config/machine/dh13k.yaml"). When that
  // is not there from the working directory, try it from the tree the scenario sits in
  // (<root>/config/scenarios/x.yaml → <root>/config/machine/…): the source tree, or
  // /usr/share/dozer when installed.
  if (machine.empty() && in.machine_path.is_relative() && !fs::exists(in.machine_path)) {
    const fs::path beside = scenario.parent_path() / ".." / ".." / in.machine_path;
    if (fs::exists(beside)) in.machine_path = beside.lexically_normal();
  }
  in.machine = load_machine(in.machine_path);
  in.sensors = sensors::load_sensors(in.scenario.sensors.node, scenario.string() + ": sensors");
  design::DesignFileConfig& d = in.scenario.design;
  if (!d.file.empty()) {
    fs::path file = d.file;
    if (file.is_relative() && !fs::exists(file)) {
      const fs::path beside = scenario.parent_path() / ".." / ".." / file;
      if (fs::exists(beside)) file = beside.lexically_normal();
    }
    const std::string given = d.file;
    d.file = file.string();
    d.frame.origin = in.machine.origin;  // the design's frame is I (docs/design.md)
    try {
      in.design = design::load_design(d);
    } catch (const std::exception& e) {
      throw dozer::config::Error(scenario.string(), 0, 0, "design.file",
                                 "design.file = " + given + ": " + e.what());
    }
  }
  return in;
}

// ---- runner -------------------------------------------------------------------------------

namespace {

sensors::SensorsConfig suite_config(const sensors::SensorsConfig& c, LidarMode mode) {
  sensors::SensorsConfig out = c;
  if (mode != LidarMode::kInline) out.lidar_enabled = false;
  return out;
}

can::SafetyRxConfig valve_checker_config(const RunnerOptions& o) {
  can::SafetyRxConfig c;
  c.expected_id = can::spec::kLiftValveCommand.id;
  c.timeout_ns = static_cast<std::int64_t>(std::llround(o.valve_frame_timeout * 1e9));
  return c;
}

void validate(const RunnerOptions& o) {
  auto fail = [](const std::string& what) {
    throw std::invalid_argument("RunnerOptions: " + what);
  };
  if (!(o.step > 0.0 && o.step <= 0.1))
    fail("step = " + std::to_string(o.step) + ": expected (0, 0.1] s");
  if (o.duration && !(*o.duration > 0.0))
    fail("duration = " + std::to_string(*o.duration) + ": must be > 0");
  if (!(o.truth_rate_hz > 0.0 && o.truth_rate_hz <= 1000.0)) fail("truth_rate_hz out of (0, 1000]");
  if (!(o.profile_step > 0.0)) fail("profile_step must be > 0");
  if (!(o.valve_status_rate_hz > 0.0)) fail("valve_status_rate_hz must be > 0");
  if (!(o.valve_frame_timeout > 0.0)) fail("valve_frame_timeout must be > 0");
}

BusEncoderOptions bus_options(const RunnerOptions& o) {
  BusEncoderOptions b;
  b.epoch_ns = o.epoch_ns;
  b.hst_charge_pressure = o.hst_charge_pressure;
  b.geoid_separation = o.geoid_separation;
  return b;
}

}  // namespace

Runner::Runner(const RunnerInputs& inputs, const RunnerOptions& options, SimSink* sink)
    : options_(options),
      sink_(sink),
      seed_(options.seed.value_or(inputs.scenario.scenario.seed)),
      scenario_name_(inputs.scenario.scenario.name),
      machine_name_(inputs.machine.name),
      valve_checker_(valve_checker_config(options)),
      bus_(bus_options(options)),
      valve_status_clock_(options.valve_status_rate_hz) {
  validate(options_);
  plant_ = std::make_unique<Plant>(inputs.machine, inputs.scenario.scenario, seed_);
  suite_ = std::make_unique<sensors::SensorSuite>(suite_config(inputs.sensors, options_.lidar),
                                                  inputs.machine, seed_);
  suite_->lidar().set_objects(plant_->scenario().objects);
  if (!options_.run_dir.empty()) {
    truth_ = std::make_unique<TruthLog>(options_.run_dir, options_.truth_rate_hz);
    write_profile(options_.run_dir / "profile_before.csv", plant_->initial_terrain(),
                  pass_line(plant_->scenario(), options_.profile_margin), options_.profile_step);
    if (!inputs.scenario_path.empty()) {
      fs::copy_file(inputs.scenario_path, options_.run_dir / "scenario.yaml",
                    fs::copy_options::overwrite_existing);
    }
    truth_->update(*plant_, mode_, true);
  }
  if (options_.lidar == LidarMode::kWorker && inputs.sensors.lidar_enabled) {
    lidar_worker_ =
        std::make_unique<LidarWorker>(*this, inputs.sensors.lidar, inputs.machine, seed_, *plant_);
  }
  if (options_.lidar == LidarMode::kThreaded && inputs.sensors.lidar_enabled) {
    plant_->take_changed_nodes();  // the snapshot starts as a copy of the terrain now
    lidar_thread_ =
        std::make_unique<LidarThread>(inputs.sensors.lidar, inputs.machine, seed_, *plant_);
  }
}

Runner::~Runner() {
  stop_lidar();
  try {
    finish();
  } catch (...) {
    // A destructor must not throw; finish() reports write errors when called explicitly.
  }
}

void Runner::stop_lidar() {
  lidar_worker_.reset();
  lidar_thread_.reset();
}

bool Runner::wait_lidar(std::chrono::milliseconds limit) {
  return lidar_worker_ == nullptr || lidar_worker_->wait_idle(limit);
}

bool Runner::finished() const {
  return plant_->finished() || (options_.duration && time() >= *options_.duration - 1e-9);
}

std::int64_t Runner::stamp_ns(double t) const {
  return sim::stamp_ns(options_.epoch_ns, t);
}

void Runner::set_valve_command(double u) {
  if (options_.open_loop) {
    ++counters_.valve_ignored;
    return;
  }
  plant_->set_valve_command(u, time());
}

can::SafetyVerdict Runner::receive_can_frame(const can::Frame& f, std::int64_t now_ns) {
  if (!f.extended || can::pgn_of(f.id) != can::pgn::kLiftValveCommand) {
    ++counters_.other_frames;
    return can::SafetyVerdict::kWrongFrame;
  }
  const can::SafetyVerdict v = valve_checker_.check(f, now_ns);
  counters_.valve_checker = valve_checker_.counters();
  valve_rejecting_ = v != can::SafetyVerdict::kAccepted;
  if (v != can::SafetyVerdict::kAccepted) return v;
  can::LiftValveCommand cmd;
  if (can::decode(f, cmd) != can::DecodeStatus::kOk) {
    ++counters_.valve_decode_errors;
    valve_rejecting_ = true;
    return v;
  }
  last_valve_counter_ = cmd.counter;
  if (options_.open_loop) {
    ++counters_.valve_ignored;
  } else if (cmd.enable) {
    plant_->set_valve_command(cmd.spool, time());
  } else {
    ++counters_.valve_disabled;
    plant_->set_valve_command(0.0, time());
  }
  return v;
}

void Runner::step() {
  if (finished()) return;
  const double t0 = time();
  if (options_.open_loop) {
    if (const auto u = options_.open_loop->command(t0, plant_->state().distance)) {
      plant_->set_valve_command(*u, t0);
    }
  }
  {
    std::unique_lock<std::mutex> lk;
    if (lidar_worker_) lk = std::unique_lock<std::mutex>(lidar_worker_->terrain_mutex());
    plant_->step(options_.step);
  }
  const PlantState& s = plant_->state();
  if (lidar_thread_ && plant_->terrain_moves() != terrain_moves_) {
    terrain_moves_ = plant_->terrain_moves();
    lidar_thread_->resync(plant_->terrain());  // the worksite window moved: a fresh snapshot
  }
  // Threaded lidar: hand the step over first, so that it is cast while the other sensors run.
  const bool lidar_frame_due =
      lidar_thread_ && lidar_thread_->push(s, plant_->take_changed_nodes(), plant_->terrain());
  suite_->step(s, plant_->terrain(), sensors::scripted_operator(s, plant_->scenario()), outputs_);
  emit(outputs_);
  if (lidar_frame_due) {
    lidar_thread_->join();
    deliver_lidar(lidar_thread_->frame());  // where emit() delivers the inline frame: last
  }
  if (lidar_worker_ && !lidar_worker_->push(s)) ++counters_.lidar_states_dropped;
  if (options_.encode) encode_valve_status();
  update_operator();
  if (truth_) truth_->update(*plant_, mode_);
  ++counters_.steps;
}

void Runner::emit(const sensors::SensorOutputs& out) {
  counters_.imu += out.imu.size();
  counters_.lift_joint += out.lift_joint.size();
  counters_.track_rpm += out.track_rpm.size();
  counters_.hst_pressure += out.hst_pressure.size();
  counters_.joystick += out.joystick.size();
  counters_.gnss_epochs += out.gnss.size();
  if (sink_ == nullptr) {
    if (out.lidar_ready) ++lidar_frames_;
    return;
  }
  for (const auto& x : out.imu) sink_->on_imu(x);
  for (const auto& x : out.lift_joint) sink_->on_lift_joint(x);
  for (const auto& x : out.track_rpm) sink_->on_track_rpm(x);
  for (const auto& x : out.hst_pressure) sink_->on_hst_pressure(x);
  for (const auto& x : out.joystick) sink_->on_joystick(x);
  for (const auto& x : out.gnss) sink_->on_gnss(x);

  if (options_.encode) {
    traffic_.clear();
    bus_.encode(out, traffic_);
    for (const can::Frame& f : traffic_.frames) {
      ++counters_.can_frames;
      sink_->on_can_frame(f);
    }
    for (const NmeaSentence& sentence : traffic_.sentences) {
      ++counters_.nmea_sentences;
      sink_->on_nmea(sentence.view());
    }
  }
  if (out.lidar_ready) deliver_lidar(out.lidar);
}

void Runner::deliver_lidar(const sensors::LidarFrame& frame) {
  lidar_frames_.fetch_add(1, std::memory_order_relaxed);
  if (sink_ != nullptr) sink_->on_lidar_frame(frame);
}

void Runner::encode_valve_status() {
  const PlantState& s = plant_->state();
  bool due = false;
  while (valve_status_clock_.due(s.t)) due = true;
  if (!due || sink_ == nullptr) return;
  ValveDriverReport r;
  r.t = s.t;
  r.spool = s.spool;
  r.timed_out = s.valve_timed_out;
  r.rejecting = valve_rejecting_;
  r.last_command_counter = last_valve_counter_;
  r.checker = valve_checker_.counters();
  const can::Frame f = bus_.valve_status(r);
  ++counters_.valve_status;
  ++counters_.can_frames;
  sink_->on_can_frame(f);
}

void Runner::update_operator() {
  const PlantState& s = plant_->state();
  const OperatorScript& d = plant_->scenario().driver;
  if (finished()) {
    mode_ = OperatorMode::kFinished;
  } else if (plant_->engaged()) {
    mode_ = OperatorMode::kEngaged;
  } else if (s.phase != OperatorPhase::kForward) {
    mode_ = OperatorMode::kReturning;
  } else if (s.t < d.start_delay) {
    mode_ = OperatorMode::kWaiting;
  } else {
    mode_ = OperatorMode::kDriving;
  }
  const bool engage = mode_ == OperatorMode::kEngaged;
  if (operator_sent_ && engage == operator_.engage) return;
  operator_sent_ = true;
  operator_.t = s.t;
  ++operator_.seq;
  operator_.engage = engage;
  operator_.target_c_ld = d.target_c_ld;
  operator_.feedforward = d.feedforward;
  if (sink_ != nullptr) sink_->on_operator(operator_);
}

void Runner::finish(const std::vector<std::pair<std::string, double>>& extra) {
  if (finished_written_ || !truth_) return;
  finished_written_ = true;
  truth_->update(*plant_, mode_, true);
  truth_->close();
  const fs::path dir = truth_->dir();
  write_profile(dir / "profile_after.csv", plant_->terrain(),
                pass_line(plant_->scenario(), options_.profile_margin), options_.profile_step);

  const PlantState& s = plant_->state();
  RunMeta meta;
  meta.seed = seed_;
  meta.scenario = scenario_name_;
  meta.machine = machine_name_;
  meta.epoch_ns = options_.epoch_ns;
  meta.step = options_.step;
  meta.open_loop = options_.open_loop.has_value();
  meta.end_t = s.t;
  meta.distance = s.distance;
  meta.soil_moved = plant_->soil_moved_bank();
  meta.mode = mode_;
  const RunnerCounters& c = counters_;
  const std::pair<const char*, std::uint64_t> rows[] = {
      {"steps", c.steps},
      {"truth_rows", truth_->rows()},
      {"imu_samples", c.imu},
      {"lift_joint_samples", c.lift_joint},
      {"track_rpm_samples", c.track_rpm},
      {"hst_pressure_samples", c.hst_pressure},
      {"joystick_samples", c.joystick},
      {"gnss_epochs", c.gnss_epochs},
      {"lidar_frames", lidar_frames()},
      {"can_frames", c.can_frames},
      {"valve_status_frames", c.valve_status},
      {"nmea_sentences", c.nmea_sentences},
      {"valve_accepted", c.valve_checker.accepted},
      {"valve_rejected_wrong_frame", c.valve_checker.wrong_frame},
      {"valve_rejected_corrupt", c.valve_checker.corrupt},
      {"valve_rejected_stale", c.valve_checker.stale},
      {"valve_rejected_repeated", c.valve_checker.repeated},
      {"valve_rejected_skipped", c.valve_checker.skipped},
      {"valve_resyncs", c.valve_checker.resyncs},
      {"valve_decode_errors", c.valve_decode_errors},
      {"valve_disabled", c.valve_disabled},
      {"valve_ignored", c.valve_ignored},
      {"other_frames", c.other_frames},
      {"lidar_states_dropped", c.lidar_states_dropped},
  };
  write_meta(dir / "meta.json", meta, rows, extra);
}

}  // namespace dozer::sim
