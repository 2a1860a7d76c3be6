// dozer::sim_runner — the simulated machine as one steppable object: plant + sensors + the
// machine's protocol encoders + the valve driver, deterministic for a seed, as fast as the CPU
// allows. It is the in-process harness for closed-loop tests (mapping, control, acceptance) and
// the core of the real-time `dozer-sim` executable, which is a thin shell around it.
//
//   MyCores sink;                                   // implements SimSink
//   RunnerOptions o; o.encode = true;               // also hand out CAN frames / NMEA strings
//   Runner r(load_runner_inputs("config/scenarios/gentle.yaml"), o, &sink);
//   while (!r.finished()) {
//     r.step();                                     // one period (o.step, default 5 ms)
//     r.set_valve_command(sink.u);                  // or r.receive_can_frame(valve_frame, now)
//   }
//   r.finish();                                     // writes profile_after.csv and meta.json
//
// Each step(): operator script → plant (1 ms substeps) → sensors → sink callbacks, in this
// order: decoded samples (on_imu, ..., on_gnss), then their encoded forms (on_can_frame,
// on_nmea: BusEncoder, bus_encoder.hpp) when RunnerOptions::encode, then on_lidar_frame
// (LidarMode::kInline, kThreaded), then the valve driver's LIFT_VALVE_STATUS (on_can_frame, when
// due and encode), then on_operator when the operator changes the command. Callbacks run inside
// step() on the caller's thread, except on_lidar_frame in LidarMode::kWorker (the runner's lidar
// thread; kThreaded casts there too but delivers on the caller's thread).
//
// Frames and units: DESIGN §4 (V body at the IMU, I worksite ENU, SI). Time inside the runner
// is plant time t [s] from 0; interface stamps (CAN Frame::stamp_ns, NMEA UTC time of day) are
// stamp_ns(t) = epoch_ns + t·1e9 [ns since the Unix epoch].
//
// Ground truth (RunnerOptions::run_dir not empty): truth.csv at truth_rate_hz, profile_before.csv
// at construction, profile_after.csv and meta.json in finish(), scenario.yaml copied from
// RunnerInputs::scenario_path. Columns: docs/simulator.md "Running dozer-sim".
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dozer/can/frame.hpp"
#include "dozer/can/safety.hpp"
#include "dozer/sim/bus_encoder.hpp"
#include "dozer/sim/machine.hpp"
#include "dozer/sim/open_loop.hpp"
#include "dozer/sim/plant.hpp"
#include "dozer/sim/sensors/suite.hpp"
#include "dozer/sim/sim_config.hpp"

namespace dozer::sim {

// What the scripted operator is doing (truth.csv column `mode`).
enum class OperatorMode : std::uint8_t {
  kWaiting = 0,  // standing still before the start delay ran out
  kDriving = 1,  // driving, automatic control not yet engaged
  kEngaged = 2,  // engage distance reached: automatic control requested
  kFinished = 3, // pass length, scenario duration or --duration reached: disengaged
  kReturning = 4, // between passes (driver.passes): stopping, lifting, backing up, lowering
};
const char* to_string(OperatorMode m);

// The operator's command to the controller (published as dozer_msgs::msg::OperatorCommand).
struct OperatorEvent {
  double t = 0.0;            // [s] plant time of the change
  std::uint64_t seq = 0;     // 1, 2, ... one per change
  bool engage = false;       // automatic blade control on
  double target_c_ld = 0.0;  // [-] target load coefficient (scenario driver.target_c_ld)
  bool feedforward = true;   // nominal-path feedforward on (scenario driver.feedforward)
};

// Receiver of everything the simulated machine emits. Override what you need; the defaults do
// nothing. Samples are the sensor models' outputs (dozer/sim/sensors/*.hpp, SI units, frame V).
class SimSink {
 public:
  virtual ~SimSink() = default;
  virtual void on_imu(const sensors::ImuSample&) {}
  virtual void on_lift_joint(const sensors::LiftJointSample&) {}
  virtual void on_track_rpm(const sensors::TrackRpmSample&) {}
  virtual void on_hst_pressure(const sensors::HstPressureSample&) {}
  virtual void on_joystick(const sensors::JoystickSample&) {}
  virtual void on_gnss(const sensors::GnssSample&) {}
  virtual void on_lidar_frame(const sensors::LidarFrame&) {}
  virtual void on_operator(const OperatorEvent&) {}
  // Encoded forms (RunnerOptions::encode): one J1939 frame of config/can/dozer.dbc as the
  // machine's nodes would send it (stamp_ns set), and one NMEA sentence ending in CR LF.
  virtual void on_can_frame(const can::Frame&) {}
  virtual void on_nmea(std::string_view) {}
};

enum class LidarMode : std::uint8_t {
  kInline,  // cast in step() (deterministic: the single-threaded reference)
  kThreaded,  // cast on the runner's lidar thread while the caller goes on, from a snapshot of
              // the terrain kept equal to the plant's step by step: the kInline frames, delivered
              // in the same step() on the caller's thread (deterministic: the in-process mode)
  kWorker,  // cast on the runner's lidar thread from the states step() hands it; the terrain it
            // sees is refreshed around the blade once per frame (dozer-sim's real-time mode)
  kOff,     // no lidar
};

struct RunnerOptions {
  std::optional<std::uint64_t> seed;  // default: the scenario's seed
  double step = 0.005;                // [s] plant time per step() (the control period)
  std::optional<double> duration;     // [s] end the run earlier than the scenario does
  std::int64_t epoch_ns = 1'700'000'000'000'000'000;  // Unix time of t = 0 [ns] (fixed default
                                                      // keeps in-process runs reproducible)
  bool encode = false;                // also emit CAN frames and NMEA sentences
  LidarMode lidar = LidarMode::kInline;
  std::optional<OpenLoopScript> open_loop;  // drives the valve (commands from the caller and
                                            // from CAN are then ignored and counted)
  std::filesystem::path run_dir;      // empty: no ground-truth files
  double truth_rate_hz = 50.0;        // [Hz] truth.csv rows
  double profile_step = 0.05;         // [m] spacing of profile_before/after.csv
  double profile_margin = 8.0;        // [m] profiles run over pass_length + margin
  // Encoders.
  double hst_charge_pressure = 2.5e6;  // [Pa] low-side (charge) pressure of the HST loops
  double geoid_separation = 18.0;      // [m] GGA geoid separation (altitude = h − separation)
  double valve_status_rate_hz = 100.0; // [Hz] LIFT_VALVE_STATUS
  // Valve driver: the SafetyRxChecker's timeout for LIFT_VALVE_CMD [s].
  double valve_frame_timeout = 0.05;
};

// Everything a run is made of, read from the repository's YAML files.
struct RunnerInputs {
  MachineParams machine;
  ScenarioFile scenario;        // scenario + machine file name + raw `sensors:` section
  sensors::SensorsConfig sensors;
  std::filesystem::path scenario_path;  // copied into the run folder (may be empty)
  std::filesystem::path machine_path;
  // The scenario's `design:` loaded into I through the machine's geodetic origin (nullopt: the
  // scenario names no design). Its file is found as the machine file is: from the working
  // directory, else from the tree the scenario sits in; scenario.design.file is the path used.
  std::optional<design::Tin> design;
};
// Loads the scenario, its sensors section and the machine (`machine` empty: the scenario's
// `machine:` key, relative to the working directory). `scenario_overrides` apply to the scenario
// document (sim::load_scenario; e.g. {.set = {"driver.speed=0.3"}}). Throws dozer::config::Error
// or std::invalid_argument with the offending file and value (a bad design: the scenario file,
// key design.file, its value and the design reader's message naming the element or key).
RunnerInputs load_runner_inputs(const std::filesystem::path& scenario,
                                const std::filesystem::path& machine = {},
                                const dozer::config::Overrides& scenario_overrides = {});

// Counters of one run (frames per kind, valve driver verdicts). Plain values, read on the
// stepping thread (lidar_frames() is atomic for the worker mode).
struct RunnerCounters {
  std::uint64_t steps = 0;
  std::uint64_t imu = 0, lift_joint = 0, track_rpm = 0, hst_pressure = 0, joystick = 0;
  std::uint64_t gnss_epochs = 0;
  std::uint64_t can_frames = 0;      // encoded frames handed to on_can_frame
  std::uint64_t valve_status = 0;    // LIFT_VALVE_STATUS frames
  std::uint64_t nmea_sentences = 0;
  // Valve commands (receive_can_frame / set_valve_command).
  can::SafetyRxCounters valve_checker;   // accepted / corrupt / stale / repeated / skipped ...
  std::uint64_t valve_decode_errors = 0; // passed the checker but failed the DBC decode
  std::uint64_t valve_disabled = 0;      // accepted with enable = 0 (valve held at neutral)
  std::uint64_t valve_ignored = 0;       // commands ignored because an open-loop script drives
  std::uint64_t other_frames = 0;        // received frames that are not LIFT_VALVE_CMD
  std::uint64_t lidar_states_dropped = 0;  // worker mode: states the lidar thread could not take
};

class TruthLog;

class Runner {
 public:
  // Builds plant and sensors and, with a run folder, writes profile_before.csv, scenario.yaml
  // and the truth.csv header. `sink` may be null and must outlive the runner. Throws
  // std::invalid_argument on invalid options, std::runtime_error when the run folder cannot
  // be written.
  Runner(const RunnerInputs& inputs, const RunnerOptions& options, SimSink* sink);
  ~Runner();  // finish(), stops the lidar thread
  Runner(const Runner&) = delete;
  Runner& operator=(const Runner&) = delete;

  // One period of options.step. Does nothing once finished().
  void step();

  // A spool command u in [-1, 1] (> 0 raises) from an in-process controller, at the current
  // plant time. The plant's valve falls to neutral when none comes for valve.command_timeout.
  void set_valve_command(double u);
  // A frame from the controller side of the bus, as the valve driver receives it: a
  // LIFT_VALVE_CMD is judged by the SafetyRxChecker at now_ns (same clock as f.stamp_ns),
  // decoded and applied (enable = 0 holds neutral); anything else is counted and ignored.
  // Returns the checker's verdict (kWrongFrame for other frames).
  can::SafetyVerdict receive_can_frame(const can::Frame& f, std::int64_t now_ns);

  bool finished() const;
  double time() const { return plant_->state().t; }  // [s] plant time
  std::int64_t stamp_ns(double t) const;              // epoch_ns + t·1e9
  OperatorMode mode() const { return mode_; }

  // Writes profile_after.csv and meta.json and flushes truth.csv (idempotent). `extra` are
  // added to meta.json's counters (e.g. the shell's loop overruns).
  void finish(const std::vector<std::pair<std::string, double>>& extra = {});

  // Worker mode: stops and joins the lidar thread (idempotent); no sink call comes from it
  // afterwards and step() casts no more lidar. A shell calls it once its stepping thread has
  // stopped and before it tears down what on_lidar_frame uses.
  void stop_lidar();
  // Worker mode: blocks until the lidar thread has cast every state step() handed it so far and
  // delivered its frames (true), or `limit` passed (false). Then lidar_frames() and the sink's
  // frames are exactly those of the steps taken, however fast the worker runs. True at once in
  // the other modes.
  bool wait_lidar(std::chrono::milliseconds limit);

  const Plant& plant() const { return *plant_; }
  const RunnerCounters& counters() const { return counters_; }
  std::uint64_t lidar_frames() const { return lidar_frames_.load(std::memory_order_relaxed); }
  std::uint64_t seed() const { return seed_; }
  const RunnerOptions& options() const { return options_; }

 private:
  class LidarWorker;
  class LidarThread;
  void emit(const sensors::SensorOutputs& out);
  void encode_valve_status();
  void update_operator();
  void deliver_lidar(const sensors::LidarFrame& frame);

  RunnerOptions options_;
  SimSink* sink_;
  std::uint64_t seed_;
  std::string scenario_name_, machine_name_;
  std::unique_ptr<Plant> plant_;
  std::unique_ptr<sensors::SensorSuite> suite_;
  sensors::SensorOutputs outputs_;
  std::unique_ptr<LidarWorker> lidar_worker_;
  std::unique_ptr<LidarThread> lidar_thread_;
  std::uint64_t terrain_moves_ = 0;  // Plant::terrain_moves() the lidar snapshot was taken at
  std::unique_ptr<TruthLog> truth_;
  can::SafetyRxChecker valve_checker_;
  RunnerCounters counters_;
  std::atomic<std::uint64_t> lidar_frames_{0};
  OperatorMode mode_ = OperatorMode::kWaiting;
  OperatorEvent operator_;
  bool operator_sent_ = false;
  BusEncoder bus_;
  BusTraffic traffic_;  // one step's frames and sentences (reused)
  sensors::RateClock valve_status_clock_;
  std::uint8_t last_valve_counter_ = 0;
  bool valve_rejecting_ = false;  // the last valve frame failed the checker
  bool finished_written_ = false;
};

}  // namespace dozer::sim
