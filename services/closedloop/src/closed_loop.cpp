#include "dozer/closedloop/closed_loop.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <exception>
#include <fstream>
#include <functional>
#include <limits>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "dozer/can/candump.hpp"
#include "dozer/can/frame.hpp"
#include "dozer/config/config.hpp"
#include "dozer/control/machine_model.hpp"
#include "dozer/control_intake/node.hpp"
#include "dozer/control_rt/config.hpp"
#include "dozer/control_intake/operator_gate.hpp"
#include "dozer/control_rt/dds_intake.hpp"
#include "dozer/control_rt/design_intake.hpp"
#include "dozer/design/exchange.hpp"
#include "dozer/design/load.hpp"
#include "dozer/design/msg.hpp"
#include "dozer/closedloop/design_figures.hpp"
#include "dozer/dds/time.hpp"
#include "dozer/control_rt/status_msg.hpp"
#include "dozer/closedloop/status_record.hpp"
#include "dozer/closedloop/worksite.hpp"
#include "dozer/mapping/file_store.hpp"
#include "dozer/machine/machine_config.hpp"
#include "dozer/mapping/machine_model.hpp"
#include "dozer/mapping/path_schedule.hpp"
#include "dozer/mapping/pipeline.hpp"
#include "dozer/mapping/as_built.hpp"
#include "dozer/mapping/volumes.hpp"
#include "dozer/closedloop/volumes.hpp"
#include "dozer/mapping/service_config.hpp"
#include "dozer/rt/usage.hpp"
#include "dozer/sim/operator_msg.hpp"
#include "dozer/sim/runner.hpp"
#include "dozer/sim/sensors/lidar_msg.hpp"

namespace dozer::closedloop {
namespace {

using dds::to_seconds;

// The in-memory transports: what dozer-sim would put on the CAN tunnel, the NMEA socket and the
// DDS lidar and operator topics during one runner step, in the same encodings.
class Bus : public sim::SimSink {
 public:
  Bus() {
    frames.reserve(256);
    nmea.reserve(1024);
    pack.frame_id = "s";  // dozer-sim's default lidar frame_id; no-return beams left out
  }
  const sim::Runner* runner = nullptr;  // set once constructed (stamps of the lidar frames)
  std::vector<can::Frame> frames;
  std::string nmea;                                   // one datagram per step, as dozer-sim sends
  std::vector<sensor_msgs::msg::PointCloud2> clouds;  // handed to the mapping worker each step
  std::optional<sim::OperatorEvent> op;
  sim::sensors::PackOptions pack;

  void clear() {
    frames.clear();
    nmea.clear();
    clouds.clear();
    op.reset();
  }
  void on_can_frame(const can::Frame& f) override { frames.push_back(f); }
  void on_nmea(std::string_view s) override { nmea.append(s); }
  void on_operator(const sim::OperatorEvent& e) override { op = e; }
  void on_lidar_frame(const sim::sensors::LidarFrame& f) override {
    clouds.emplace_back();
    sim::sensors::pack_point_cloud(f, runner->stamp_ns(f.t0), pack, clouds.back());
  }
};

void write_path_row(std::ofstream& f, const mapping::NominalPath& p, double t, double d_L,
                    bool obstacle, double obstacle_s) {
  f << t << ',' << p.seq << ',' << (p.valid ? 1 : 0) << ',' << p.start_I.x() << ',' << p.start_I.y()
    << ',' << p.start_I.z() << ',' << p.heading << ',' << p.confidence << ','
    << (p.valid ? "" : p.invalid_reason) << ',' << p.coverage << ',' << p.interpolated << ','
    << p.held << ',' << p.s_data_end << ',' << (obstacle ? 1 : 0) << ',' << obstacle_s;
  for (double s = 0.0; s <= d_L + 1e-9; s += 0.5) {
    f << ',';
    if (p.valid && !p.curve.empty()) f << p.curve.evaluate(s).z;
  }
  f << '\n';
}

// The observed cells of `map` inside [lo, hi] (m, I) grown by a margin: x, y (cell centre), z [m],
// variance [m²] (as fused, without forgetting), count.
void write_map_csv(const std::filesystem::path& file,
                   const mapping::ElevationMap& map,
                   Eigen::Vector2d lo,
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
      f << p.x() << ',' << p.y() << ',' << cell->z << ',' << cell->variance << ',' << cell->count
        << '\n';
    }
  }
  if (!f) throw std::runtime_error("cannot write " + file.string());
}

// The run folder's control.csv (one row per ControlRecord) and paths.csv (one row per fit).
class RunFiles {
 public:
  RunFiles(const std::filesystem::path& out, double d_L) : d_L_(d_L) {
    if (out.empty()) return;
    control_.open(out / "control.csv");
    paths_.open(out / "paths.csv");
    control_.precision(10);  // dozer-report recomputes the summary from this file
    paths_.precision(10);
    if (!control_ || !paths_) throw std::runtime_error("cannot write into " + out.string());
    const char* sep = "";
    ControlRecord header;
    for_each_column(header, [&](const char* name, const auto&) {
      control_ << sep << name;
      sep = ",";
    });
    control_ << '\n';
    paths_ << "t,seq,valid,start_x,start_y,start_z,heading,confidence,invalid_reason,coverage,"
              "interpolated,held,s_data_end,obstacle,obstacle_s";
    for (double s = 0.0; s <= d_L + 1e-9; s += 0.5) paths_ << ",z_" << s;
    paths_ << '\n';
  }
  // obstacle, obstacle_s: the message's obstacle signal to control (docs/mapping.md).
  void path(const mapping::NominalPath& p, double t, bool obstacle, double obstacle_s) {
    if (paths_.is_open()) write_path_row(paths_, p, t, d_L_, obstacle, obstacle_s);
  }
  void record(const ControlRecord& r) {
    if (!control_.is_open()) return;
    const char* sep = "";
    for_each_column(r, [&](const char*, const auto& v) {
      control_ << sep << v;  // bools as 1/0
      sep = ",";
    });
    control_ << '\n';
  }

 private:
  double d_L_;
  std::ofstream control_, paths_;
};

// dozer-mapping's worker thread, in-process: the pipeline's per-step work (vehicle states,
// frames once covered, tiles into control's mirror) runs beside the simulator and the
// controller, in the order the main thread hands it over. Before a path fit the main thread
// waits until the worker has caught up (sync), so nothing depends on thread timing: a run is
// deterministic for a seed, as with one thread.
class MappingWorker {
 public:
  struct Step {
    double t = 0.0;  // [s] plant time of the step
    std::optional<mapping::VehicleSample> state;
    std::vector<sensor_msgs::msg::PointCloud2> clouds;
    bool tiles = false;                                // publish the changed tiles after this step
    Eigen::Vector2d p_IV_I = Eigen::Vector2d::Zero();  // [m] the machine (mirror eviction)
  };
  using Work = std::function<void(Step&)>;

  explicit MappingWorker(Work work) : work_(std::move(work)), thread_([this] { run(); }) {}
  ~MappingWorker() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }
  MappingWorker(const MappingWorker&) = delete;
  MappingWorker& operator=(const MappingWorker&) = delete;

  void push(Step&& s) {
    {
      std::lock_guard lock(mutex_);
      queue_.push_back(std::move(s));
    }
    wake_.notify_all();
  }
  // Returns once every pushed step is done; rethrows what the worker threw.
  void sync() {
    std::unique_lock lock(mutex_);
    idle_.wait(lock, [this] { return (queue_.empty() && !busy_) || error_; });
    if (error_) std::rethrow_exception(error_);
  }

 private:
  void run() {
    for (;;) {
      Step s;
      {
        std::unique_lock lock(mutex_);
        wake_.wait(lock, [this] { return stop_ || !queue_.empty(); });
        if (queue_.empty()) return;  // stop_
        s = std::move(queue_.front());
        queue_.pop_front();
        busy_ = true;
      }
      std::exception_ptr error;
      try {
        work_(s);
      } catch (...) {
        error = std::current_exception();
      }
      {
        std::lock_guard lock(mutex_);
        busy_ = false;
        if (error) {
          error_ = error;
          queue_.clear();
        }
      }
      idle_.notify_all();
    }
  }

  Work work_;
  std::mutex mutex_;
  std::condition_variable wake_, idle_;
  std::deque<Step> queue_;
  bool busy_ = false, stop_ = false;
  std::exception_ptr error_;
  std::thread thread_;  // last: starts once the rest is constructed
};

// dozer-sim, dozer-control and dozer-mapping in one process, joined by in-memory transports
// that carry the same encodings as the wire: the runner's CAN frames and NMEA sentences into
// dozer-control's node (intake → ControlStep → valve frame into the runner's valve driver),
// its vehicle states as VehicleState messages and the lidar as PointCloud2 into dozer-mapping's
// pipeline (PCL or inline filter as configured, obstacles, eviction), the pipeline's tiles
// (encoded) into control's map mirror and its paths (as NominalPath messages) through control's
// map check. Scheduling follows the services: tiles every publish.tile_period, a path every
// path.period, a frame integrated once the vehicle states cover it (or after intake.pose_wait),
// and, as the service does, a path at once after a frame that changed the obstacle verdict
// (handed to control at the next 50 ms sync: the worker is joined there, so the run stays
// deterministic).
class InProcessLoop {
 public:
  explicit InProcessLoop(const ClosedLoopOptions& o)
      : o_(o),
        inputs_(load_inputs(o)),
        control_cfg_(load_control(o, inputs_.machine)),
        mapping_cfg_(load_mapping(o, inputs_.machine)),
        runner_(inputs_, runner_options(o, control_cfg_), &bus_),
        epoch_ns_(runner_.options().epoch_ns),
        node_(control_cfg_.rt.intake(), control_cfg_.control),
        dds_(control_cfg_.map_check),
        gate_(control_cfg_.control, runner_.stamp_ns(0.0)),
        store_(open_store(mapping_cfg_, o.mapping_config)),
        mapper_(mapping_cfg_.mapping,
                mapping_cfg_.intake.filter == "fast" ? mapping::FilterBackend::kFast
                                                     : mapping::FilterBackend::kPcl,
                store_.get()),
        files_(o.out, mapping_cfg_.mapping.path.d_L),
        as_built_(mapping_cfg_.mapping.grid.resolution, as_built_params(mapping_cfg_, inputs_.machine)),
        survey_(mapping_cfg_.mapping.grid.resolution, mapping_cfg_.survey.volumes),
        truth_volumes_(runner_.plant()) {
    if (const std::string err = mapping::validate(mapping_cfg_.survey.volumes); !err.empty())
      throw std::invalid_argument(o.mapping_config.string() + ": survey.volumes." + err);
    if (const std::string err = mapping::validate(mapping_cfg_.mapping); !err.empty())
      throw std::invalid_argument(o.mapping_config.string() + ": " + err);
    bus_.runner = &runner_;
    if (!o.candump.empty()) candump_.emplace(o.candump.string());
    mapper_.set_lidar_frame(mapping_cfg_.intake.frame_id);
    mapper_.start(static_cast<double>(epoch_ns_) * 1e-9);
    encode_.var_codes_per_octave =
        static_cast<std::uint8_t>(mapping_cfg_.publish.variance_codes_per_octave);
    RunSeries& series = res_.series;
    series.period = control_cfg_.control.period;
    series.s0 = control_cfg_.control.blade.s0;
    series.spool_deadband = runner_.plant().machine().valve.deadband;
    series.rows.reserve(8192);
    series.compute_us.reserve(32768);
    next_tiles_ = mapping_cfg_.publish.tile_period;
    schedule_.fitted(0.0, -std::numeric_limits<double>::infinity());  // the first timer fit after one period
    cut0_ = runner_.plant().state().cut_bank_volume;
    lo_xy_ = hi_xy_ = runner_.plant().state().p_IE_I.head<2>();
    const sim::Scenario& sc = runner_.plant().scenario();
    worksite_on_ = store_ != nullptr || sc.route.passes > 0 || sc.terrain.window > 0.0;
    setup_design(sc);
    // Per-cell diagnostics of the volumes (volume_cells.csv) on the small scenarios only.
    if (!worksite_on_ && !o_.out.empty()) {
      truth_volumes_.keep_surfaces(true);
      survey_.record_cells(true);
    }
    wall0_ = std::chrono::steady_clock::now();
  }

  RunResult run() {
    while (!runner_.finished()) {
      bus_.clear();
      runner_.step();
      truth_volumes_.on_step(runner_.plant());
      const double t = runner_.time();
      const Eigen::Vector2d edge = runner_.plant().state().p_IE_I.head<2>();
      lo_xy_ = lo_xy_.cwiseMin(edge);
      hi_xy_ = hi_xy_.cwiseMax(edge);
      if (fit_pending_) take_path();
      const control::ControlOutputs& out = control_cycle(t);
      watch_obstacles(t, out);
      map_cycle(t, out);
      record(t, out);
      if (worksite_on_) watch_worksite(out);
      if (o_.progress && cycle_ % 200 == 199)
        o_.progress(t, runner_.plant().state().distance, static_cast<int>(out.mode),
                    out.c_L_filtered);
      ++cycle_;
    }
    return finish();
  }

 private:
  static config::Overrides overrides(const std::vector<std::string>& set, const char* option) {
    config::Overrides ov;
    ov.set = set;
    ov.set_option = option;
    return ov;
  }
  static sim::RunnerInputs load_inputs(const ClosedLoopOptions& o) {
    sim::RunnerInputs in =
        sim::load_runner_inputs(o.scenario, o.machine, overrides(o.scenario_set, "--scenario-set"));
    if (o.pass_length) in.scenario.scenario.pass_length = *o.pass_length;
    return in;
  }
  // The services' own config files read by their readers, with the plant's machine description
  // plus each file's explicit `machine_override:` (their `machine:` key names the deployed
  // machine file; in-process the plant's description stands in for it).
  static control_rt::ControlConfig load_control(const ClosedLoopOptions& o,
                                                const machine::MachineDescription& m) {
    auto c = config::load_file<control_rt::ControlConfig>(o.control_config,
                                                          overrides(o.control_set, "--control-set"));
    const machine::MachineDescription model = machine::with_override(m, c.machine_override);
    control::apply(model, c.control);
    c.rt.origin = model.origin;
    return c;
  }
  // dozer-mapping's tile store in-process: only when `store.directory` names a folder (the
  // default "" resolves without $STATE_DIRECTORY, i.e. off), which must be new or empty (a run
  // starts from no map), with the restore audit on (FileTileStore::set_audit).
  static std::unique_ptr<mapping::FileTileStore> open_store(const mapping::ServiceConfig& c,
                                                            const std::filesystem::path& file) {
    const std::string dir = mapping::resolve_store_directory(c.store, nullptr);
    if (dir.empty()) return nullptr;
    std::error_code ec;
    if (std::filesystem::exists(dir, ec) && !std::filesystem::is_empty(dir, ec)) {
      throw std::invalid_argument(file.string() + ": store.directory: " + dir +
                                  " is not empty: an in-process run starts from no map, give a new folder");
    }
    auto store = std::make_unique<mapping::FileTileStore>(dir, c.mapping.grid.resolution);
    store->set_audit(true);
    return store;
  }
  static mapping::ServiceConfig load_mapping(const ClosedLoopOptions& o,
                                             const machine::MachineDescription& m) {
    auto c = config::load_file<mapping::ServiceConfig>(o.mapping_config,
                                                       overrides(o.mapping_set, "--mapping-set"));
    mapping::apply(machine::with_override(m, c.machine_override), c.mapping);
    return c;
  }
  static mapping::AsBuiltParams as_built_params(const mapping::ServiceConfig& c,
                                                const machine::MachineDescription& m) {
    mapping::AsBuiltParams p = c.survey.as_built;
    const auto blade = machine::with_override(m, c.machine_override).blade;
    p.blade_width = blade.width;
    p.blade_height = blade.height;
    return p;
  }
  static sim::RunnerOptions runner_options(const ClosedLoopOptions& o,
                                           const control_rt::ControlConfig& c) {
    sim::RunnerOptions ro;
    ro.seed = o.seed;
    ro.step = c.control.period;
    ro.duration = o.duration;
    ro.lidar = o.lidar_thread ? sim::LidarMode::kThreaded : sim::LidarMode::kInline;
    ro.encode = true;
    ro.geoid_separation = c.rt.geoid_separation;
    ro.run_dir = o.out;
    if (!o.out.empty()) std::filesystem::create_directories(o.out);
    return ro;
  }
  // The design (docs/design.md "Design scenarios"): the scenario's `design:` or the mapping
  // config's (one of them), loaded as dozer-mapping loads it, sent as the DesignSurface it
  // publishes (at start and every publish.design_period) through dozer-control's DesignIntake
  // checks into the DesignExchange the loop reads every cycle.
  void setup_design(const sim::Scenario& sc) {
    std::string source;
    if (inputs_.design) {
      if (!mapping_cfg_.design.file.empty()) {
        throw config::Error(o_.mapping_config.string(), 0, 0, "design.file",
                            "design.file = " + mapping_cfg_.design.file + ": the scenario " + o_.scenario.string() +
                                " names a design too (design.file = " + inputs_.scenario.design.file +
                                "): give the design in one of them");
      }
      design_tin_ = *inputs_.design;
      source = inputs_.scenario.design.file;
    } else if (!mapping_cfg_.design.file.empty()) {
      design::DesignFileConfig c = mapping_cfg_.design;
      c.frame.origin = machine::with_override(inputs_.machine, mapping_cfg_.machine_override).origin;
      try {
        design_tin_ = design::load_design(c);
      } catch (const std::exception& e) {
        throw config::Error(o_.mapping_config.string(), 0, 0, "design.file",
                            "design.file = " + c.file + ": " + e.what());
      }
      source = c.file;
    }
    if (!design_tin_) return;
    try {
      design::to_msg(*design_tin_, design::content_id(*design_tin_), source, design_msg_);
    } catch (const std::exception& e) {
      throw std::invalid_argument("design.file = " + source + ": " + e.what());
    }
    design_intake_ = std::make_unique<control_rt::DesignIntake>(control_cfg_.design_check, design_exchange_);
    if (sc.terrain.window <= 0.0) {
      design_tracker_.emplace(*design_tin_, runner_.plant().terrain(), runner_.plant().machine().blade.width);
    }
  }
  void design_cycle(double t) {
    if (!design_intake_) return;
    if (t + 1e-9 >= next_design_) {
      next_design_ = t + mapping_cfg_.publish.design_period;
      design_msg_.header().stamp(dozer::dds::to_msg(stamp_ns(t)));
      design_msg_.seq(++design_seq_);
      const control_rt::DesignVerdict v = design_intake_->on_design(design_msg_, stamp_ns(t), t, true);
      if (!v) {
        throw std::invalid_argument(std::string("design surface '") + design_msg_.name().to_string() + "' refused by control's " +
                                    "design_check (" + control_rt::to_string(v.reason) + "): " + v.detail);
      }
    }
    const design::DesignExchange::View view = design_exchange_.acquire();
    node_.set_design({view.grid, view.t_confirmed});
  }

  std::int64_t stamp_ns(double t) const { return runner_.stamp_ns(t); }
  double loop_time(const builtin_interfaces::msg::Time& stamp) const {
    return to_seconds(stamp) - static_cast<double>(epoch_ns_) * 1e-9;
  }

  // dozer-control's cycle: operator and path from the DDS side, the step's frames and sentences
  // through the intake, the control step, the valve frame to the runner's valve driver.
  const control::ControlOutputs& control_cycle(double t) {
    // The operator station as dozer-sim plays it: the command on every change and as a
    // heartbeat every kOperatorHeartbeat [s] of plant time (seq + 1, stamp now), through the
    // same OperatorGate as dozer-control's operator thread.
    if (bus_.op) {
      sim::to_msg(*bus_.op, stamp_ns(bus_.op->t), op_msg_);
      op_msg_.feedforward(op_msg_.feedforward() && o_.feedforward);  // the reactive-only baseline
      have_op_ = true;
    }
    if (have_op_ && (bus_.op || t - op_sent_t_ >= kOperatorHeartbeat - 1e-9)) {
      op_msg_.seq(++op_seq_);
      op_msg_.stamp(dozer::dds::to_msg(stamp_ns(t)));
      gate_.on_command(op_msg_, 1, stamp_ns(t), t);
      node_.set_operator(gate_.sample());
      op_sent_t_ = t;
    }
    if (path_new_) {
      node_.set_path(path_);
      latency_.on_path(t, path_frame_t0_, path_.valid && !path_.rejected,
                       res_.series.lidar_to_path_latency);
      if (path_.valid && !path_.rejected) {  // as RtLoop::cycle: ControlStatus path_*_stamp
        status_snapshot_.path_lidar_ns = path_.lidar_stamp_ns;
        status_snapshot_.path_taken_ns = stamp_ns(t);
        // Frames before the first valid path are the start-up (the map reaching min_length
        // ahead), not the pipeline's latency: not timed.
        if (any_valid_taken_) {
          for (const double f : frames_untimed_) res_.series.frame_to_path_latency.push_back(t - f);
        }
        any_valid_taken_ = true;
        frames_untimed_.clear();
      }
      path_new_ = false;
    }
    const auto c0 = std::chrono::steady_clock::now();
    const std::int64_t now = stamp_ns(t);
    node_.begin_cycle(t, now, -epoch_ns_, false);
    for (const can::Frame& f : bus_.frames) node_.intake().on_can_frame(f);
    if (candump_) {
      for (const can::Frame& f : bus_.frames) candump_->write(f, "can0");
    }
    if (!bus_.nmea.empty()) node_.intake().on_nmea(bus_.nmea, true);
    design_cycle(t);
    const control::ControlOutputs& out = node_.step();
    if (design_tracker_) {
      const sim::PlantState& ps = runner_.plant().state();
      const bool is_auto = out.mode == control::Mode::kAutoLoading || out.mode == control::Mode::kAutoCarrying;
      design_tracker_->on_cycle(ps.p_IE_I, ps.q_IV, is_auto, static_cast<int>(out.design_state), out.design_lift,
                                out.design_clearance, control_cfg_.control.period);
      // The plant's lifting phase begins with the pile left ahead of the edge (its prism over
      // pile_length, as Plant deposits it; + 0.3 m): not at grade there.
      if (ps.phase == sim::OperatorPhase::kLifting && last_phase_ != sim::OperatorPhase::kLifting) {
        design_tracker_->on_pile_left(ps.p_IE_I, ps.yaw, pile_length_ + 0.3);
      }
      last_phase_ = ps.phase;
      pile_length_ = ps.pile_length;
    }
    if (const can::Frame* f = node_.valve_frame()) {
      runner_.receive_can_frame(*f, now);
      if (candump_) {
        can::Frame sent = *f;
        sent.stamp_ns = now;
        candump_->write(sent, "can0");
      }
    }
    // No deadline in-process (the plant waits for the step): compute times are a figure, never
    // fed back as a loop overrun (the RT shell does that against its 5 ms).
    compute_us_ =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - c0).count();
    res_.series.compute_us.push_back(compute_us_);
    if (o_.on_control_cycle) o_.on_control_cycle(node_.inputs(), node_.control());
    return out;
  }

  // dozer-control's publisher (VehicleState at 100 Hz) and dozer-mapping's intake: the step's
  // state and lidar frames go to the mapping worker; tiles and paths on their periods.
  void map_cycle(double t, const control::ControlOutputs& out) {
    MappingWorker::Step step;
    step.t = t;
    if (cycle_ % 2 == 0) {
      control_rt::to_snapshot(out, snapshot_);
      snapshot_.cycle = static_cast<std::uint64_t>(cycle_);
      snapshot_.real_ns = stamp_ns(t);
      control_rt::to_msg(snapshot_, ++state_seq_, state_msg_);
      // dozer-mapping's pose gate (LOC_OK, finite, bounded covariance); no future check here:
      // the in-process stamps are the plant's clock, not a receiver's.
      if (mapping::gate_pose(state_msg_, mapping_cfg_.mapping.pose, std::nan("")) == mapping::PoseVerdict::kOk) {
        step.state = mapping::from_msg(state_msg_);
      }
    }
    step.clouds.swap(bus_.clouds);
    if (t + 1e-9 >= next_tiles_) {
      next_tiles_ += mapping_cfg_.publish.tile_period;
      step.tiles = true;
      step.p_IV_I = Eigen::Vector2d(snapshot_.p_IV[0], snapshot_.p_IV[1]);
    }
    if (fit_may_follow(step)) fit_pending_ = true;  // joined at the next step, as control would take it
    if (cycle_ % kObstacleSync == kObstacleSync - 1) fit_pending_ = true;  // an obstacle or timer fit, if any
    worker_.push(std::move(step));
  }

  // Main thread: whether the worker may fit a path after this step (PathSchedule due after a frame
  // it integrates in this step), predicted from what the worker is handed (its frames and the
  // gated states) with the covers()/pose_wait rule of map_step, against the newest frame of the
  // last path taken. A superset of the worker's fits (a frame predicted may find no pose); fits
  // it misses (obstacle, timer) are taken at the 50 ms join. Deterministic: data, not timing.
  bool fit_may_follow(const MappingWorker::Step& step) {
    for (const auto& c : step.clouds) predicted_frames_.push_back(to_seconds(c.header().stamp()));
    if (step.state) predicted_state_t_ = step.state->t;
    bool due = false;
    while (!predicted_frames_.empty()) {
      const double stamp = predicted_frames_.front();
      const bool covered = predicted_state_t_ >= stamp + mapping::MappingPipeline::kFrameSpan;
      const bool waited = step.t - (stamp - static_cast<double>(epoch_ns_) * 1e-9) >= mapping_cfg_.intake.pose_wait;
      if (!covered && !waited) break;
      predicted_frames_.pop_front();
      if (stamp - taken_frame_stamp_ >= mapping_cfg_.mapping.path.period - mapping::PathSchedule::kStampTolerance) {
        due = true;
      }
    }
    return due;
  }

  // Mapping worker thread (or the main thread while the worker is idle).
  void map_step(MappingWorker::Step& s) {
    const double cpu0 = rt::thread_cpu_seconds();
    map_step_work(s);
    map_cpu_s_ += rt::thread_cpu_seconds() - cpu0;
  }

  void map_step_work(MappingWorker::Step& s) {
    if (s.state) {
      mapper_.add_state(*s.state);
      as_built_.on_state(mapper_.map(), *s.state);
      last_state_ = *s.state;
      if (auto v = survey_.on_state(mapper_.map(), as_built_, *s.state)) map_passes_.push_back(*v);
      last_state_t_ = s.state->t;
    }
    for (auto& c : s.clouds) pending_clouds_.push_back(std::move(c));
    while (!pending_clouds_.empty()) {
      const auto& stamp = pending_clouds_.front().header().stamp();
      const bool waited = s.t - loop_time(stamp) >= mapping_cfg_.intake.pose_wait;
      if (!mapper_.covers(to_seconds(stamp)) && !waited) break;
      const double c0 = rt::thread_cpu_seconds();
      const std::uint64_t fused0 = mapper_.counters().points.fused;
      const std::uint64_t placed = mapper_.counters().frames;
      const double frame_t = loop_time(stamp);  // before the pop: `stamp` is the frame's
      mapper_.integrate(pending_clouds_.front());
      // The heap ahead of the blade: points the map leaves out as obstacles (as_built.hpp).
      if (mapper_.counters().frames > placed && last_state_) {
        as_built_.on_points(mapper_.map(), mapper_.frame_obstacle_points(), *last_state_);
      }
      frame_cpu_ms_.push_back(1e3 * (rt::thread_cpu_seconds() - c0));
      lidar_points_ += static_cast<std::uint64_t>(pending_clouds_.front().width()) * pending_clouds_.front().height();
      // Only a frame that changed the map waits for a tile batch (not one without a pose yet).
      if (oldest_unpublished_end_ < 0.0 && mapper_.counters().points.fused > fused0) {
        oldest_unpublished_end_ = loop_time(stamp) + mapper_.frame_span_max();
      }
      pending_clouds_.pop_front();
      ++lidar_frames_;
      // As the service: the path right after the frame that makes it due, or that changed the
      // obstacle verdict; a timer fit only while no frame comes (PathSchedule).
      const bool due = mapper_.counters().frames > placed &&
                       schedule_.due_after_frame(mapper_.counters().newest_lidar_stamp);
      if (mapper_.counters().frames > placed) integrated_frames_.push_back(frame_t);
      if (due || mapper_.obstacle_changed()) fit_path(s.t);
    }
    if (schedule_.due_on_timer(s.t)) fit_path(s.t);
    if (s.tiles) {
      publish_tiles(s.p_IV_I, s.t);
      survey_.update(mapper_.map(), as_built_);
    }
  }

  void publish_tiles(const Eigen::Vector2d& p_IV_I, double t) {
    tiles_.clear();
    evicted_.clear();
    mapper_.take_evicted(evicted_);  // the mirror keeps an unregistered tile's last state
    const double c0 = rt::thread_cpu_seconds();
    mapper_.take_tiles(tiles_, encode_);
    tiles_cpu_s_ += rt::thread_cpu_seconds() - c0;
    if (!tiles_.empty() && oldest_unpublished_end_ >= 0.0) {
      frame_to_tile_ms_.push_back(1e3 * (t - oldest_unpublished_end_));
      oldest_unpublished_end_ = -1.0;
    }
    dds_.set_machine(p_IV_I.x(), p_IV_I.y());
    const std::int64_t now = stamp_ns(t);
    for (const auto& m : tiles_) dds_.on_tile(m, now);
    dds_.evict_far(p_IV_I.x(), p_IV_I.y());
    if (worksite_on_) measure_tiles(t);
  }

  // Worksite figures (worksite.hpp), on the mapping worker after each publish cycle: the tile
  // samples on the link, what each side holds.
  void measure_tiles(double t) {
    WorksiteFigures& w = ws_;
    std::uint64_t bytes = 0;
    for (const auto& m : tiles_) bytes += dozer_msgs::msg::MapTile::getCdrSerializedSize(m);
    traffic_.add(t, bytes);
    w.tiles_unregistered += evicted_.size();
    w.map_tiles_max = std::max<std::uint64_t>(w.map_tiles_max, mapper_.map().resident_tiles());
    w.mirror_tiles_max = std::max<std::uint64_t>(w.mirror_tiles_max, dds_.mirror().tiles());
    w.obstacle_bytes_max = std::max<std::uint64_t>(w.obstacle_bytes_max, mapper_.obstacles().memory_bytes());
    if (store_) w.audit_bytes_max = std::max<std::uint64_t>(w.audit_bytes_max, store_->audit().kept_bytes);
  }

  // Stepping thread, every cycle: AUTO entered.
  void watch_worksite(const control::ControlOutputs& out) {
    const bool is_auto = out.mode == control::Mode::kAutoLoading || out.mode == control::Mode::kAutoCarrying;
    if (is_auto && !ws_auto_) ++ws_.engagements;
    ws_auto_ = is_auto;
  }

  void finish_worksite() {
    WorksiteFigures& w = ws_;
    const sim::Plant& plant = runner_.plant();
    const sim::Terrain& terrain = plant.terrain();
    w.sim_time_s = runner_.time();
    w.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0_).count();
    w.route_m = plant.state().distance;
    w.extent_x_m = hi_xy_.x() - lo_xy_.x();
    w.extent_y_m = hi_xy_.y() - lo_xy_.y();
    const mapping::MapCounters& mc = mapper_.map().counters();
    w.map_tiles_end = mapper_.map().resident_tiles();
    w.map_tiles_bound = static_cast<std::uint64_t>(mapping_cfg_.mapping.grid.max_tiles);
    w.map_tile_bytes = sizeof(mapping::Tile);
    w.obstacle_bytes_end = mapper_.obstacles().memory_bytes();
    w.tiles_created = mc.tiles_created;
    w.tiles_evicted = mc.tiles_evicted;
    w.tiles_restored = mc.tiles_loaded;
    if (store_) {
      w.store_written = store_->counters().written;
      w.store_files = store_->keys().size();
      const mapping::FileTileStore::Audit& a = store_->audit();
      w.restore_compared = a.compared;
      w.restore_equal = a.equal;
      w.restore_max_dz_m = a.max_dz;
      w.restore_max_dvar_rel = a.max_dvar_rel;
    }
    w.mirror_tiles_end = dds_.mirror().tiles();
    w.mirror_tiles_bound = static_cast<std::uint64_t>(control_cfg_.map_check.max_tiles);
    w.mirror_tile_bytes = static_cast<std::uint64_t>(control_cfg_.map_check.tile_cells) *
                          static_cast<std::uint64_t>(control_cfg_.map_check.tile_cells) * sizeof(float);
    w.tile_samples = traffic_.samples();
    w.tile_bytes = traffic_.total_bytes();
    w.tile_kBps_mean = traffic_.mean_kBps(w.sim_time_s);
    w.tile_kBps_peak = traffic_.peak_kBps();
    w.sim_window_nodes = static_cast<std::uint64_t>(terrain.nx()) * static_cast<std::uint64_t>(terrain.ny());
    w.sim_window_moves = plant.terrain_moves();
    w.sim_terrain_bytes = w.sim_window_nodes * 3 * sizeof(double);
    w.sim_nodes_outside = plant.nodes_held_outside();
    w.sim_outside_bytes = plant.worksite_bytes();
    w.rss_peak_mb = rss_peak_mb();
    w.rss_end_mb = rss_now_mb();
  }

  // Worker: the fit, the path as a NominalPath message, control's map check of it.
  void fit_path(double t) {
    fitted_ = nullptr;
    schedule_.fitted(t, mapper_.counters().frames > 0 ? mapper_.counters().newest_lidar_stamp
                                                     : -std::numeric_limits<double>::infinity());
    if (mapper_.counters().frames == 0) return;
    const mapping::NominalPath* p = mapper_.fit_path();
    if (p == nullptr) return;
    fitted_ = p;
    fit_t_ = t;
    mapper_.to_msg(*p, path_msg_);
    const control_rt::PathResult r =
        dds_.on_path(path_msg_, loop_time(path_msg_.header().stamp()), stamp_ns(t));
    // Refused by the bounds: nothing for the loop (it keeps its last good path), as in the service.
    path_usable_ = r.path != nullptr;
    if (r.path != nullptr) path_ = *r.path;
  }

  // Main thread, at the step after a fit: waits for the worker (the map is then as of the fit),
  // records the path and hands it to the controller.
  void take_path() {
    worker_.sync();
    fit_pending_ = false;
    if (fitted_ == nullptr) return;
    const mapping::NominalPath& p = *fitted_;
    fitted_ = nullptr;  // taken once
    ++res_.paths;
    files_.path(p, p.t - static_cast<double>(epoch_ns_) * 1e-9, path_msg_.obstacle(), path_msg_.obstacle_s());
    path_new_ = path_usable_;
    path_frame_t0_ = loop_time(path_msg_.newest_lidar_stamp());
    taken_frame_stamp_ = std::max(taken_frame_stamp_, to_seconds(path_msg_.newest_lidar_stamp()));
    // The frames this path holds wait for control to take the first valid one (control_cycle).
    while (!integrated_frames_.empty() && integrated_frames_.front() <= path_frame_t0_ + 1e-9) {
      frames_untimed_.push_back(integrated_frames_.front());
      integrated_frames_.pop_front();
    }
    if (p.valid) {
      ++res_.valid_paths;
      path_t_ = fit_t_;
      map_error(p);
    }
  }

  // Map error ahead of the blade: the fitted points' cells against the true surface one step
  // (5 ms) after the fit, 0.5 m and more ahead of the edge.
  void map_error(const mapping::NominalPath& p) {
    const auto& terrain = runner_.plant().terrain();
    const mapping::ElevationMap& map = mapper_.map();
    const auto& path = mapping_cfg_.mapping.path;
    const Eigen::Vector2d dir(std::cos(p.heading), std::sin(p.heading));
    for (double s = 0.5; s <= path.d_L; s += path.step) {
      const Eigen::Vector2d q = p.start_I.head<2>() + s * dir;
      const mapping::CellIndex c = mapping::index_of(q, map.resolution());
      const mapping::Cell* cell = map.find_cell(c);
      if (cell == nullptr || !cell->observed()) continue;
      const mapping::Position cc = mapping::center_of(c, map.resolution());
      res_.series.map_errors.push_back(static_cast<double>(cell->z) -
                                       terrain.surface_height(cc.x(), cc.y()));
    }
  }

  // The scene's objects against the true edge (summary.json "obstacle"): the nearest present
  // object's near face along the heading, and when control left AUTO for it.
  void watch_obstacles(double t, const control::ControlOutputs& out) {
    const auto& objects = runner_.plant().scenario().objects;
    if (objects.empty()) return;
    const auto& st = runner_.plant().state();
    const double yaw = std::atan2(2.0 * (st.q_IV.w() * st.q_IV.z() + st.q_IV.x() * st.q_IV.y()),
                                  1.0 - 2.0 * (st.q_IV.y() * st.q_IV.y() + st.q_IV.z() * st.q_IV.z()));
    const Eigen::Vector2d dir(std::cos(yaw), std::sin(yaw));
    const Eigen::Vector2d p_lidar = (st.p_IV_I + st.q_IV * inputs_.machine.mounts.lidar.p_VS_V).head<2>();
    double nearest = std::numeric_limits<double>::infinity();
    bool in_range = false;
    for (const sim::SceneObject& obj : objects) {
      if (!obj.present(t)) continue;
      const double half = obj.shape == sim::SceneObject::Shape::kBox
                              ? 0.5 * (std::abs(dir.x()) * obj.size_x + std::abs(dir.y()) * obj.size_y)
                              : obj.radius;
      nearest = std::min(nearest, (obj.centre_I - st.p_IE_I.head<2>()).dot(dir) - half);
      in_range = in_range || (obj.centre_I - p_lidar).norm() - half <= mapping_cfg_.mapping.obstacle.max_range;
    }
    ObstacleStop& b = obstacle_;
    if (in_range && b.t_in_range < 0.0) b.t_in_range = t;
    const bool is_auto = out.mode == control::Mode::kAutoLoading || out.mode == control::Mode::kAutoCarrying;
    if (is_auto && std::isfinite(nearest)) b.min_distance_auto_m = std::min(b.min_distance_auto_m, nearest);
    if (was_auto_ && !is_auto && !b.stopped && (out.fault_flags & control::fault::kObstacle) != 0 &&
        std::isfinite(nearest)) {
      b.stopped = true;
      b.t_stop = t;
      b.distance_m = nearest;
      engage_dropped_ = false;
    }
    if (b.stopped && !node_.operator_sample().op.engage) engage_dropped_ = true;
    if (b.stopped && b.t_clear < 0.0 && !std::isfinite(out.obstacle_distance)) b.t_clear = t;
    b.mode_at_end = static_cast<int>(out.mode);
    if (b.stopped && is_auto && !was_auto_ && !engage_dropped_) b.reengaged = true;
    was_auto_ = is_auto;
  }

  // Records every 20 ms.
  void record(double t, const control::ControlOutputs& out) {
    if (cycle_ % 4 != 3) return;
    // The fields dozer-control publishes, through the message it publishes them in.
    control_rt::to_snapshot(out, status_snapshot_);
    status_snapshot_.cycle = static_cast<std::uint64_t>(cycle_);
    status_snapshot_.real_ns = stamp_ns(t);
    control_rt::to_msg(status_snapshot_, 0, static_cast<std::int64_t>(compute_us_ * 1e3), status_msg_);
    ControlRecord r;
    from_status(status_msg_, r);
    r.t = t;
    r.distance = runner_.plant().state().distance;
    r.engaged = node_.operator_sample().op.engage;
    r.z_edge_true = runner_.plant().state().p_IE_I.z();
    r.spool_true = runner_.plant().state().spool;
    r.edge_sigma_z = out.edge_sigma_z;
    r.path_age = path_t_ ? t - *path_t_ : 0.0;
    res_.series.rows.push_back(r);
    files_.record(r);
  }

  RunResult finish() {
    if (fit_pending_) take_path();
    worker_.sync();
    res_.lidar_frames = lidar_frames_;
    res_.mapping_load = mapping_load();
    if (!o_.out.empty()) write_map_csv(o_.out / "map.csv", mapper_.map(), lo_xy_, hi_xy_);
    finish_volumes();
    res_.series.soil_moved_m3 = runner_.plant().state().cut_bank_volume - cut0_;
    res_.sim_time = runner_.time();
    res_.summary = compute_summary(res_.series);
    res_.summary.volumes = summarize_volumes(res_.volumes);
    res_.summary.has_obstacle = !runner_.plant().scenario().objects.empty();
    res_.summary.obstacle = obstacle_;
    if (design_tracker_) {
      res_.design = design_tracker_->finish(runner_.plant().terrain());
      res_.summary.design_json = to_json(*res_.design);
      if (!o_.out.empty()) design_tracker_->write_csv(o_.out / "design_surface.csv", runner_.plant().terrain(), 0.1);
    }
    if (worksite_on_) {
      finish_worksite();
      res_.summary.worksite_json = to_json(ws_);
      res_.has_worksite = true;
      res_.worksite = ws_;
    }
    res_.paths_confirmed = mapper_.counters().paths_confirmed;
    runner_.finish({{"control_loop_overruns", static_cast<double>(res_.summary.loop_overruns)},
                    {"paths", static_cast<double>(res_.paths)},
                    {"paths_confirmed", static_cast<double>(res_.paths_confirmed)}});
    if (!o_.out.empty()) {
      std::ofstream j(o_.out / "summary.json");
      j << to_json(res_.summary);
      if (!j) throw std::runtime_error("cannot write " + (o_.out / "summary.json").string());
      write_overrides();
      std::ofstream l(o_.out / "mapping_load.json");
      l << to_json(res_.mapping_load);
      if (!l) throw std::runtime_error("cannot write " + (o_.out / "mapping_load.json").string());
    }
    return std::move(res_);
  }

  MappingLoad mapping_load() {
    MappingLoad m;
    m.sim_time = runner_.time();
    m.cpu_s = map_cpu_s_;
    m.cpu_ms_per_s = m.sim_time > 0.0 ? 1e3 * map_cpu_s_ / m.sim_time : 0.0;
    m.frames = lidar_frames_;
    m.points = lidar_points_;
    if (!frame_cpu_ms_.empty()) {
      std::vector<double> v = frame_cpu_ms_;
      std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
      m.frame_cpu_ms_p50 = v[v.size() / 2];
      m.frame_cpu_ms_max = *std::max_element(frame_cpu_ms_.begin(), frame_cpu_ms_.end());
    }
    m.tiles_cpu_ms_per_s = m.sim_time > 0.0 ? 1e3 * tiles_cpu_s_ / m.sim_time : 0.0;
    if (!frame_to_tile_ms_.empty()) {
      double sum = 0.0;
      for (const double x : frame_to_tile_ms_) sum += x;
      m.frame_to_tile_ms_mean = sum / static_cast<double>(frame_to_tile_ms_.size());
      m.frame_to_tile_ms_max = *std::max_element(frame_to_tile_ms_.begin(), frame_to_tile_ms_.end());
    }
    m.rss_peak_mib = static_cast<double>(rt::peak_resident_bytes()) / (1024.0 * 1024.0);
    return m;
  }

  // Volumes per pass: the survey's passes (the map) beside the plant's (truth), by index.
  void finish_volumes() {
    if (auto v = survey_.finish(mapper_.map(), as_built_, last_state_t_)) map_passes_.push_back(*v);
    truth_volumes_.finish(runner_.plant());
    const double t0 = static_cast<double>(epoch_ns_) * 1e-9;
    std::vector<PassVolumeRow> rows;
    const auto& truth = truth_volumes_.passes();
    for (std::size_t i = 0; i < map_passes_.size(); ++i) {
      const mapping::PassVolume& m = map_passes_[i];
      PassVolumeRow r;
      r.pass = m.pass;
      r.t_start = m.t_start - t0;
      r.t_end = m.t_end - t0;
      r.cut_bank_m3 = m.cut_bank_m3;
      r.placed_loose_m3 = m.placed_loose_m3;
      r.placed_bank_m3 = m.placed_bank_m3;
      r.carried_loose_m3 = m.carried_loose_m3;
      r.cells = static_cast<double>(m.cells);
      r.placed_est_loose_m3 = m.placed_est_loose_m3;
      r.carried_est_loose_m3 = m.carried_est_loose_m3;
      if (i < truth.size()) {
        r.truth_cut_bank_m3 = truth[i].cut_m3;
        r.truth_placed_loose_m3 = truth[i].placed_m3;
        r.truth_carried_loose_m3 = truth[i].carried_loose_m3;
      }
      rows.push_back(r);
    }
    res_.volumes = rows;
    if (!o_.out.empty()) {
      write_volumes_csv(o_.out / "volumes.csv", rows);
      write_as_built_csv(o_.out / "as_built.csv");
      write_volume_cells_csv(o_.out / "volume_cells.csv");
    }
  }

  // volume_cells.csv: per pass, every cell the survey compared: x, y (centre), before and after
  // (the survey's reference and as-built heights), interpolated (1: the reference is the mean
  // of valid neighbours), true_before and true_after (the plant's surface at the truth pass's
  // start and end, mean over the cell).
  void write_volume_cells_csv(const std::filesystem::path& file) const {
    const auto& rec = survey_.cell_records();
    if (rec.empty() || truth_volumes_.snapshots() < 2) return;
    std::ofstream f(file);
    if (!f) throw std::runtime_error("cannot write " + file.string());
    f << "pass,x,y,before,after,after_est,interpolated,true_before,true_after\n";
    const sim::Terrain& terrain = runner_.plant().terrain();
    const double res = mapper_.map().resolution();
    for (std::size_t k = 0; k < rec.size() && k + 1 < truth_volumes_.snapshots(); ++k) {
      for (const auto& r : rec[k]) {
        const mapping::Position p = mapping::center_of(r.c, res);
        f << k << ',' << p.x() << ',' << p.y() << ',' << r.before << ',' << r.after << ',' << r.after_est << ','
          << (r.interpolated ? 1 : 0) << ',' << truth_volumes_.snapshot_mean(terrain, k, p.x(), p.y(), res) << ','
          << truth_volumes_.snapshot_mean(terrain, k + 1, p.x(), p.y(), res) << '\n';
      }
    }
    if (!f) throw std::runtime_error("cannot write " + file.string());
  }

  // as_built.csv: x, y (cell centres), z (the as-built surface: map + blade, dust left out),
  // z_ref (the first pass's "before" surface; empty where it had none), source (map | edge |
  // heap: AsBuiltLayer::Source),
  // z_true (the plant's surface at the end, mean over the cell), z_true_before (the plant's
  // surface at the start of the run, mean over the cell) —
  // the cells around the edge's track as in map.csv.
  void write_as_built_csv(const std::filesystem::path& file) const {
    constexpr double kMargin = 10.0;  // [m]
    std::ofstream f(file);
    if (!f) throw std::runtime_error("cannot write " + file.string());
    f << "x,y,z,z_ref,source,z_true,z_true_before\n";
    const sim::Terrain& terrain = runner_.plant().terrain();
    const mapping::ElevationMap& map = mapper_.map();
    const double res = map.resolution();
    const mapping::CellIndex a = mapping::index_of(lo_xy_ - Eigen::Vector2d::Constant(kMargin), res);
    const mapping::CellIndex b = mapping::index_of(hi_xy_ + Eigen::Vector2d::Constant(kMargin), res);
    for (std::int32_t iy = a.iy; iy <= b.iy; ++iy) {
      for (std::int32_t ix = a.ix; ix <= b.ix; ++ix) {
        const mapping::CellIndex c{ix, iy};
        mapping::AsBuiltLayer::Source source{};
        const std::optional<float> z = as_built_.height(map, c, &source);
        if (!z) continue;
        const mapping::Position p = mapping::center_of(c, res);
        f << p.x() << ',' << p.y() << ',' << *z << ',';
        if (const auto r = survey_.initial_height(c)) f << *r;
        // The plant's surface averaged over the cell's nodes (the simulation's truth).
        const double h = terrain.cell_size();
        double sum = 0.0, sum0 = 0.0;
        int n = 0;
        for (double yy = p.y() - 0.5 * res + 0.5 * h; yy < p.y() + 0.5 * res; yy += h) {
          for (double xx = p.x() - 0.5 * res + 0.5 * h; xx < p.x() + 0.5 * res; xx += h) {
            sum += terrain.surface_height(xx, yy);
            sum0 += truth_volumes_.initial_surface(terrain, xx, yy);
            ++n;
          }
        }
        const char* from = source == mapping::AsBuiltLayer::Source::kEdge   ? "edge"
                           : source == mapping::AsBuiltLayer::Source::kHeap ? "heap"
                                                                            : "map";
        f << ',' << from << ',' << (n > 0 ? sum / n : 0.0) << ','
          << (n > 0 ? sum0 / n : 0.0) << '\n';
      }
    }
    if (!f) throw std::runtime_error("cannot write " + file.string());
  }

  // overrides.yaml: the assignments this run applied on top of its files (scenario.yaml in the
  // run folder is the file as it was, without them).
  void write_overrides() const {
    if (o_.control_set.empty() && o_.mapping_set.empty() && o_.scenario_set.empty()) return;
    YAML::Emitter e;
    e << YAML::BeginMap;
    auto list = [&](const char* key, const std::filesystem::path& file, const std::vector<std::string>& set) {
      e << YAML::Key << key << YAML::Value << YAML::BeginMap << YAML::Key << "file" << YAML::Value
        << file.string() << YAML::Key << "set" << YAML::Value << YAML::BeginSeq;
      for (const auto& a : set) e << YAML::DoubleQuoted << a;
      e << YAML::EndSeq << YAML::EndMap;
    };
    list("control", o_.control_config, o_.control_set);
    list("mapping", o_.mapping_config, o_.mapping_set);
    list("scenario", o_.scenario, o_.scenario_set);
    e << YAML::EndMap;
    std::ofstream f(o_.out / "overrides.yaml");
    f << e.c_str() << '\n';
    if (!f) throw std::runtime_error("cannot write " + (o_.out / "overrides.yaml").string());
  }

  ClosedLoopOptions o_;
  sim::RunnerInputs inputs_;
  control_rt::ControlConfig control_cfg_;
  mapping::ServiceConfig mapping_cfg_;
  Bus bus_;
  sim::Runner runner_;
  std::int64_t epoch_ns_;
  control_intake::ControlNode node_;
  control_rt::DdsIntake dds_;
  control_intake::OperatorGate gate_;
  std::unique_ptr<mapping::FileTileStore> store_;  // store.directory set: eviction and restore
  mapping::MappingPipeline mapper_;
  maptile::EncodeOptions encode_;
  RunFiles files_;
  std::optional<can::CandumpWriter> candump_;  // options.candump
  RunResult res_;
  // Messages on the in-memory DDS topics (reused).
  dozer_msgs::msg::OperatorCommand op_msg_;
  static constexpr double kOperatorHeartbeat = 0.1;  // [s] plant time (dozer-sim: 10 Hz)
  bool have_op_ = false;
  std::uint64_t op_seq_ = 0;
  double op_sent_t_ = 0.0;  // [s] plant time of the last command handed to the gate
  dozer_msgs::msg::VehicleState state_msg_;
  dozer_msgs::msg::NominalPath path_msg_;
  std::vector<dozer_msgs::msg::MapTile> tiles_;
  std::deque<sensor_msgs::msg::PointCloud2> pending_clouds_;  // waiting for covering states
  std::uint64_t lidar_frames_ = 0;                            // integrated (worker)
  // The mapping load (worker; read after the last sync): MappingLoad.
  double map_cpu_s_ = 0.0;
  double tiles_cpu_s_ = 0.0;
  std::uint64_t lidar_points_ = 0;
  std::vector<double> frame_cpu_ms_;
  std::vector<double> frame_to_tile_ms_;
  double oldest_unpublished_end_ = -1.0;  // [s] plant time; −1: every integrated frame is in a published batch
  std::vector<mapping::TileKey> evicted_;
  control_rt::Snapshot snapshot_;
  control_rt::Snapshot status_snapshot_;  // record(): the ControlStatus of the recorded cycle
  dozer_msgs::msg::ControlStatus status_msg_;
  std::uint64_t state_seq_ = 0;
  // The path control takes next, and the lidar frames it includes.
  control_intake::PathBuffer path_;
  bool path_new_ = false;
  bool path_usable_ = true;  // the last fit passed control's path bounds (worker, read after sync)
  double path_frame_t0_ = -std::numeric_limits<double>::infinity();  // [s] newest frame in `path_`
  std::optional<double> path_t_;  // [s] when the newest valid path was fitted
  static constexpr long kObstacleSync = 10;  // [cycles] worker joined for an obstacle fit (50 ms)
  ObstacleStop obstacle_;
  bool was_auto_ = false;
  bool engage_dropped_ = false;  // the operator's engage read false since the obstacle stop
  bool fit_pending_ = false;      // a fit was handed to the worker with the last step
  const mapping::NominalPath* fitted_ = nullptr;  // its result (worker; read after sync)
  double fit_t_ = 0.0;                            // [s] the step it was fitted after
  FrameLatencyTimer latency_;
  double next_tiles_ = 0.0;
  mapping::PathSchedule schedule_{mapping_cfg_.mapping.path.period};  // worker
  // fit_may_follow (main thread): frames handed over and not yet predicted integrated [s, stamps],
  // the newest gated state handed over [s], the newest frame of the last path taken [s].
  std::deque<double> predicted_frames_;
  // Stamps [s, loop time] of the frames the worker placed and no path taken yet holds (worker;
  // read after sync), and of those a taken path holds but no valid one was used yet (main).
  std::deque<double> integrated_frames_;
  std::vector<double> frames_untimed_;
  bool any_valid_taken_ = false;  // control took a valid path (frame_to_path_latency from then on)
  double predicted_state_t_ = -std::numeric_limits<double>::infinity();
  double taken_frame_stamp_ = -std::numeric_limits<double>::infinity();
  double compute_us_ = 0.0;
  long cycle_ = 0;
  double cut0_ = 0.0;
  mapping::AsBuiltLayer as_built_;    // worker
  std::optional<mapping::VehicleSample> last_state_;  // worker: the newest state
  mapping::VolumeSurvey survey_;      // worker
  std::vector<mapping::PassVolume> map_passes_;  // worker; read after sync
  double last_state_t_ = 0.0;         // [s] newest vehicle state the worker took
  TruthVolumes truth_volumes_;        // main thread
  Eigen::Vector2d lo_xy_, hi_xy_;                                          // the edge's extent
  // Worksite figures (a route, a terrain window or a store): worksite.hpp.
  bool worksite_on_ = false;
  bool ws_auto_ = false;
  WorksiteFigures ws_;
  TrafficMeter traffic_;
  std::chrono::steady_clock::time_point wall0_;
  // The design (setup_design): the TIN, the message dozer-mapping would publish, control's intake
  // and exchange, and the truth figures.
  std::optional<design::Tin> design_tin_;
  dozer_msgs::msg::DesignSurface design_msg_;
  design::DesignExchange design_exchange_;
  std::unique_ptr<control_rt::DesignIntake> design_intake_;
  std::optional<DesignTracker> design_tracker_;
  double next_design_ = 0.0;
  sim::OperatorPhase last_phase_ = sim::OperatorPhase::kForward;
  double pile_length_ = 0.0;  // [m] the plant's pile before the lifting phase cleared it
  std::uint64_t design_seq_ = 0;
  MappingWorker worker_{[this](MappingWorker::Step& s) { map_step(s); }};  // last: joined first
};

}  // namespace

std::string to_json(const MappingLoad& m) {
  char buf[1024];
  std::snprintf(buf, sizeof buf,
                "{\n  \"sim_time_s\": %.3f,\n  \"cpu_s\": %.4f,\n  \"cpu_ms_per_s\": %.2f,\n"
                "  \"cpu_pct_core_at_real_time\": %.2f,\n  \"frames\": %llu,\n  \"points\": %llu,\n"
                "  \"frame_cpu_ms_p50\": %.3f,\n  \"frame_cpu_ms_max\": %.3f,\n  \"tiles_cpu_ms_per_s\": %.2f,\n"
                "  \"frame_to_tile_ms_mean\": %.1f,\n  \"frame_to_tile_ms_max\": %.1f,\n  \"rss_peak_mib\": %.1f\n}\n",
                m.sim_time, m.cpu_s, m.cpu_ms_per_s, 0.1 * m.cpu_ms_per_s, static_cast<unsigned long long>(m.frames),
                static_cast<unsigned long long>(m.points), m.frame_cpu_ms_p50, m.frame_cpu_ms_max, m.tiles_cpu_ms_per_s,
                m.frame_to_tile_ms_mean, m.frame_to_tile_ms_max, m.rss_peak_mib);
  return buf;
}

RunResult run_closed_loop(const ClosedLoopOptions& options) {
  return InProcessLoop(options).run();
}

}  // namespace dozer::closedloop
