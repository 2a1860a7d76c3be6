// dozer-sim: the simulated machine as a real-time process (DESIGN §9). A thin shell around
// dozer::sim::Runner: it steps the runner on absolute deadlines, sends the encoded sensor frames
// on the CAN tunnel and the NMEA sentences over UDP (127.0.0.1, ports in config/sim.yaml),
// publishes lidar frames and the operator's command over DDS, feeds valve command frames from
// the tunnel back to the runner's valve driver, and reports counters in its Health.
//
// Threads: the plant thread (deadlines, runner, CAN/NMEA I/O; no DDS calls, no logging), the
// runner's lidar thread (ray casting, PointCloud2 packing and publication), and the shell's
// wait-loop thread (Health, OperatorCommand publication, log lines), woken by a guard condition.
//
// --in-process: no shell, no DDS; simulator, mapping core and control core in this process,
// faster than real time (dozer::closedloop), writing the run folder with summary.json.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fastdds/dds/core/condition/GuardCondition.hpp>
#include <iostream>
#include <mutex>
#include <spdlog/spdlog.h>
#include <system_error>
#include <thread>

#include "dozer/can/messages.hpp"
#include "dozer/closedloop/closed_loop.hpp"
#include "dozer/service/paths.hpp"
#include "dozer/can/udp_tunnel.hpp"
#include "dozer/dds/endpoint.hpp"
#include "dozer/dds/time.hpp"
#include "dozer/rt/periodic.hpp"
#include "dozer/rt/realtime.hpp"
#include "dozer/service/shell.hpp"
#include "dozer/sim/runner.hpp"
#include "dozer/sim/sensors/lidar_msg.hpp"
#include "dozer/sim/operator_msg.hpp"
#include "dozer_msgs/msg/OperatorCommandPubSubTypes.h"
#include "sensor_msgs/msg/PointCloud2PubSubTypes.h"

namespace {

namespace sim = dozer::sim;
namespace config = dozer::config;
namespace can = dozer::can;
namespace closedloop = dozer::closedloop;

// ---- config/sim.yaml ----------------------------------------------------------------------

struct CanSection {
  int bind_port = 29510;  // dozer-sim's tunnel end (127.0.0.1)
  int peer_port = 29511;  // dozer-control's tunnel end
};
struct NmeaSection {
  int port = 29520;                // dozer-control's NMEA UDP port (127.0.0.1)
  int bind_port = 29519;           // dozer-sim sends from 127.0.0.1:bind_port (control's rt.nmea FROM_PORT)
  double geoid_separation = 18.0;  // [m] written in GGA
};
struct LidarSection {
  std::string frame_id = "s";
  bool keep_no_return = false;  // true: beams without a return stay in the cloud as NaN
};
struct RealtimeSection {
  bool lock_memory = false;  // mlockall (needs CAP_IPC_LOCK)
  int fifo_priority = 0;     // SCHED_FIFO priority of the plant thread, 0: normal scheduling
};
// The simulated operator station (HMI) on rt/dozer/operator/command.
struct OperatorSection {
  bool publish = true;   // false: no OperatorCommand at all (a test plays the HMI)
  double rate_hz = 10.0;  // [Hz] heartbeat: the command re-published with seq + 1 and a new stamp
};
struct SimSection {
  double step = 0.005;               // [s] plant time per cycle (the plant steps 1 ms inside)
  double truth_rate_hz = 50.0;       // [Hz] truth.csv rows
  double hst_charge_pressure = 2.5e6;  // [Pa] HST low side in HST_PRESSURE
  double valve_frame_timeout = 0.05;   // [s] LIFT_VALVE_CMD older than this is stale
  CanSection can;
  NmeaSection nmea;
  LidarSection lidar;
  RealtimeSection realtime;
  OperatorSection operator_station;
};
struct SimConfig : dozer::service::CommonConfig {
  SimSection sim;
};

void read(const config::Node& n, CanSection& c) {
  n.get("bind_port", c.bind_port, config::Range{1, 65535});
  n.get("peer_port", c.peer_port, config::Range{1, 65535});
}
void read(const config::Node& n, NmeaSection& c) {
  n.get("port", c.port, config::Range{1, 65535});
  n.get("bind_port", c.bind_port, config::Range{1, 65535});
  n.expect(c.bind_port != c.port, "bind_port", "equals port: dozer-sim would send the sentences to itself");
  n.get("geoid_separation", c.geoid_separation, config::Range{-120.0, 120.0});
}
void read(const config::Node& n, LidarSection& c) {
  n.get("frame_id", c.frame_id, config::non_empty());
  n.get("keep_no_return", c.keep_no_return);
}
void read(const config::Node& n, RealtimeSection& c) {
  n.get("lock_memory", c.lock_memory);
  n.get("fifo_priority", c.fifo_priority, config::Range{0, 99});
}
void read(const config::Node& n, OperatorSection& c) {
  n.get("publish", c.publish);
  n.get("rate_hz", c.rate_hz, config::Range{1.0, 100.0});
}
void read(const config::Node& n, SimSection& c) {
  n.get("step", c.step, config::Range{0.001, 0.02});
  n.get("truth_rate_hz", c.truth_rate_hz, config::Range{1.0, 1000.0});
  n.get("hst_charge_pressure", c.hst_charge_pressure, config::Range{0.0, 10e6});
  n.get("valve_frame_timeout", c.valve_frame_timeout, config::Range{0.005, 1.0});
  n.get("can", c.can);
  n.get("nmea", c.nmea);
  n.get("lidar", c.lidar);
  n.get("realtime", c.realtime);
  n.get("operator", c.operator_station);
}
void read(const config::Node& n, SimConfig& c) {
  dozer::service::read_common(n, c);
  n.get("sim", c.sim);
}

// ---- command line (the run; the shell parses the rest) ------------------------------------

struct RunArgs {
  std::string scenario = "config/scenarios/flat.yaml";
  std::string machine;  // empty: the scenario's machine
  std::optional<std::uint64_t> seed;
  std::string out;      // run folder; empty: no ground-truth files
  double speed = 1.0;
  std::optional<double> duration;
  std::string open_loop;
  // --in-process: simulator, mapping core and control core in this process, faster than real
  // time (dozer::closedloop); no DDS, the service shell is not started.
  bool in_process = false;
  std::string feedforward = "on";
  std::optional<double> pass_length;
  std::string control_config = "config/control.yaml";
  std::string mapping_config = "config/mapping.yaml";
  std::string candump;  // candump log of the CAN bus; empty: none
  // --control-set / --mapping-set / --scenario-set KEY=VALUE (in-process): assignments on top of
  // the control config, the mapping config and the scenario (dozer::config::Overrides).
  std::vector<std::string> control_set, mapping_set, scenario_set;
  std::string lidar_thread = "on";  // in-process: lidar on its own thread (same run either way)
};

// The in-process closed loop: runs the pass, writes the run folder, prints the summary.
int run_in_process(const RunArgs& a) {
  closedloop::ClosedLoopOptions o;
  o.scenario = dozer::service::find_data_file(a.scenario);
  o.machine = a.machine;
  o.out = a.out;
  o.feedforward = a.feedforward == "on";
  o.seed = a.seed;
  o.duration = a.duration;
  o.pass_length = a.pass_length;
  o.candump = a.candump;
  o.lidar_thread = a.lidar_thread == "on";
  o.control_config = dozer::service::find_data_file(a.control_config);
  o.mapping_config = dozer::service::find_data_file(a.mapping_config);
  o.control_set = a.control_set;
  o.mapping_set = a.mapping_set;
  o.scenario_set = a.scenario_set;
  o.progress = [](double t, double d, int mode, double c_L) {
    std::fprintf(stderr, "\rt %6.1f s  distance %5.1f m  mode %d  c_L %.3f ", t, d, mode, c_L);
  };
  try {
    const closedloop::RunResult r = closedloop::run_closed_loop(o);
    const closedloop::MappingLoad& m = r.mapping_load;
    std::fprintf(stderr,
                 "\nmapping: %.1f ms CPU per simulated s (%.2f %% of one core at real time), %llu frames, "
                 "frame CPU p50 %.2f ms max %.2f ms, frame -> tile %.0f ms mean %.0f ms max (plant time), "
                 "peak RSS %.0f MiB\n",
                 m.cpu_ms_per_s, 0.1 * m.cpu_ms_per_s, static_cast<unsigned long long>(m.frames), m.frame_cpu_ms_p50,
                 m.frame_cpu_ms_max, m.frame_to_tile_ms_mean, m.frame_to_tile_ms_max, m.rss_peak_mib);
    std::cout << closedloop::to_json(r.summary);
    if (!a.out.empty()) std::cout << "run folder: " << a.out << "\n";
  } catch (const std::exception& e) {
    std::fprintf(stderr, "\ndozer-sim: error: %s\n", e.what());
    return 2;
  }
  return 0;
}

// Index of each CAN message kind in the sent-frame counters.
struct KindCounter {
  const can::MessageSpec* spec;
  const char* counter;
};
const std::array<KindCounter, 7> kKinds{{
    {&can::spec::kAngularRate, "can_sent_angular_rate"},
    {&can::spec::kAcceleration, "can_sent_acceleration"},
    {&can::spec::kBladeJoint, "can_sent_blade_joint"},
    {&can::spec::kTrackSpeed, "can_sent_track_speed"},
    {&can::spec::kHstPressure, "can_sent_hst_pressure"},
    {&can::spec::kOperatorJoystick, "can_sent_joystick"},
    {&can::spec::kLiftValveStatus, "can_sent_valve_status"},
}};

// What the plant thread shares with the loop thread (under a mutex, copied at 4 Hz).
struct Snapshot {
  sim::RunnerCounters runner;
  std::array<std::uint64_t, kKinds.size()> can_sent{};
  std::uint64_t can_send_failures = 0;
  std::uint64_t nmea_datagrams = 0;
  std::uint64_t nmea_send_failures = 0;
  can::TransportStats tunnel;
  std::uint64_t cycles = 0, overruns = 0, skipped = 0;
  std::int64_t jitter_p99_ns = 0, compute_p99_ns = 0, compute_max_ns = 0;
  double t = 0.0, distance = 0.0;
  bool finished = false;
};

class SimApp final : public sim::SimSink {
 public:
  SimApp(dozer::service::Context<SimConfig>& ctx, const sim::RunnerInputs& inputs, const RunArgs& args)
      : cfg_(ctx.config.sim),
        speed_(args.speed),
        out_(args.out),
        health_(ctx.health),
        lidar_writer_(ctx.participant, "rt/dozer/lidar/points", "lidar_points"),
        operator_writer_(ctx.participant, "rt/dozer/operator/command", "operator_command"),
        tunnel_(tunnel_options(cfg_)) {
    open_nmea_socket();
    pack_.frame_id = cfg_.lidar.frame_id;
    pack_.keep_no_return = cfg_.lidar.keep_no_return;
    batch_.reserve(64);
    nmea_buffer_.reserve(1024);

    sim::RunnerOptions o;
    o.seed = args.seed;
    o.step = cfg_.step;
    o.duration = args.duration;
    o.epoch_ns = dozer::dds::now_ns();
    o.encode = true;
    o.lidar = sim::LidarMode::kWorker;
    if (!args.open_loop.empty()) o.open_loop = sim::load_open_loop(args.open_loop);
    o.run_dir = args.out;
    o.truth_rate_hz = cfg_.truth_rate_hz;
    o.hst_charge_pressure = cfg_.hst_charge_pressure;
    o.geoid_separation = cfg_.nmea.geoid_separation;
    o.valve_frame_timeout = cfg_.valve_frame_timeout;
    runner_ = std::make_unique<sim::Runner>(inputs, o, this);

    ctx.loop.add(wake_, [this] { on_wake(); });
    spdlog::info("scenario {} (seed {}), machine {}, speed {}x, step {} ms{}{}",
                 inputs.scenario.scenario.name, runner_->seed(), inputs.machine.name, speed_,
                 cfg_.step * 1e3, args.open_loop.empty() ? "" : ", open loop from " + args.open_loop,
                 args.out.empty() ? "" : ", run folder " + args.out);
    if (inputs.design) {
      // The plant does not follow the design: dozer-mapping publishes it to dozer-control, as on
      // a machine, from its own `design:` (tests/demo/run-demo.sh passes the scenario's).
      spdlog::info("scenario design '{}' from {} ({} vertices, {} faces): start dozer-mapping with "
                   "--set design.file={} (and the scenario's other design: keys)",
                   inputs.design->name, inputs.scenario.design.file, inputs.design->p_I.size(),
                   inputs.design->faces.size(), inputs.scenario.design.file);
    }
    spdlog::info("CAN tunnel 127.0.0.1:{} -> :{}, NMEA 127.0.0.1:{} -> :{}", tunnel_.local_port(),
                 cfg_.can.peer_port, cfg_.nmea.bind_port, cfg_.nmea.port);
    if (cfg_.realtime.lock_memory) spdlog::info("mlockall: {}", dozer::rt::lock_memory().message);
    thread_ = std::thread([this] { plant_loop(); });
  }

  ~SimApp() override {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    // The lidar thread calls on_lidar_frame, which uses runner_: it must end while runner_ is
    // whole (unique_ptr::reset nulls the pointer before the destructor joins the thread).
    runner_->stop_lidar();
    const Snapshot s = snapshot();
    spdlog::info("loop: {} cycles, {} overruns, {} skipped deadlines, jitter p99 {} us, compute p99 {} us "
                 "(max {} us), {} backlog resets",
                 s.cycles, s.overruns, s.skipped, s.jitter_p99_ns / 1000, s.compute_p99_ns / 1000,
                 s.compute_max_ns / 1000, backlog_resets_);
    try {
      runner_->finish({{"loop_cycles", static_cast<double>(s.cycles)},
                       {"loop_overruns", static_cast<double>(s.overruns)},
                       {"loop_skipped", static_cast<double>(s.skipped)},
                       {"loop_jitter_p99_us", static_cast<double>(s.jitter_p99_ns) * 1e-3},
                       {"loop_compute_p99_us", static_cast<double>(s.compute_p99_ns) * 1e-3},
                       {"lidar_published", static_cast<double>(lidar_published_.load())},
                       {"can_send_failures", static_cast<double>(s.can_send_failures)},
                       {"speed", speed_}});
      if (!out_.empty()) spdlog::info("run folder {}", out_);
    } catch (const std::exception& e) {
      spdlog::error("writing the run folder failed: {}", e.what());
    }
    runner_.reset();
    if (nmea_fd_ >= 0) ::close(nmea_fd_);
  }

  // ---- SimSink (plant thread, except on_lidar_frame) ----
  void on_can_frame(const can::Frame& f) override { batch_.push_back(f); }
  void on_nmea(std::string_view s) override { nmea_buffer_.append(s); }
  void on_operator(const sim::OperatorEvent& e) override {
    {
      std::lock_guard<std::mutex> lk(operator_mutex_);
      pending_operator_ = e;
    }
    wake_.set_trigger_value(true);
  }
  void on_lidar_frame(const dozer::sim::sensors::LidarFrame& frame) override {
    dozer::sim::sensors::pack_point_cloud(frame, runner_->stamp_ns(frame.t0), pack_, cloud_);
    if (lidar_writer_.write(cloud_)) {
      lidar_published_.fetch_add(1, std::memory_order_relaxed);
    } else {
      lidar_failed_.fetch_add(1, std::memory_order_relaxed);
    }
  }

 private:
  static can::UdpTunnelOptions tunnel_options(const SimSection& c) {
    can::UdpTunnelOptions o;
    o.bind_port = static_cast<std::uint16_t>(c.can.bind_port);
    o.peer_port = static_cast<std::uint16_t>(c.can.peer_port);
    o.keep_sender_stamp = true;  // the valve checker judges the controller's own stamps
    o.only_from_peer = true;
    return o;
  }

  void open_nmea_socket() {
    nmea_fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (nmea_fd_ < 0) throw std::system_error(errno, std::generic_category(), "NMEA socket");
    sockaddr_in local{};
    local.sin_family = AF_INET;
    local.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    // A fixed source port: dozer-control takes NMEA from 127.0.0.1:bind_port only.
    local.sin_port = htons(static_cast<std::uint16_t>(cfg_.nmea.bind_port));
    if (::bind(nmea_fd_, reinterpret_cast<const sockaddr*>(&local), sizeof(local)) != 0) {
      throw std::system_error(errno, std::generic_category(),
                              "NMEA socket bind 127.0.0.1:" + std::to_string(cfg_.nmea.bind_port));
    }
    nmea_peer_.sin_family = AF_INET;
    nmea_peer_.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    nmea_peer_.sin_port = htons(static_cast<std::uint16_t>(cfg_.nmea.port));
  }

  // Sends what the last step produced: the CAN frames as one datagram, the NMEA sentences of
  // each GNSS epoch as one datagram.
  void flush() {
    if (!batch_.empty()) {
      if (tunnel_.send_batch(batch_) == can::SendStatus::kOk) {
        for (const auto& f : batch_) {
          for (std::size_t k = 0; k < kKinds.size(); ++k) {
            if (f.id == kKinds[k].spec->id) ++can_sent_[k];
          }
        }
      } else {
        can_send_failures_ += batch_.size();
      }
      batch_.clear();
    }
    if (!nmea_buffer_.empty()) {
      const ssize_t n = ::sendto(nmea_fd_, nmea_buffer_.data(), nmea_buffer_.size(), 0,
                                 reinterpret_cast<const sockaddr*>(&nmea_peer_), sizeof(nmea_peer_));
      if (n == static_cast<ssize_t>(nmea_buffer_.size())) {
        ++nmea_datagrams_;
      } else {
        ++nmea_send_failures_;
      }
      nmea_buffer_.clear();
    }
  }

  void plant_loop() {
    if (cfg_.realtime.fifo_priority > 0) {
      fifo_message_ = dozer::rt::set_fifo_priority(cfg_.realtime.fifo_priority).message;
    }
    dozer::rt::prefault_stack();
    sim::Runner& r = *runner_;
    const double step = cfg_.step;
    const auto period_ns = static_cast<std::int64_t>(std::llround(step / speed_ * 1e9));
    // Plant time t is wall time epoch + t/speed: align the monotonic origin with the epoch.
    std::int64_t mono0 =
        dozer::rt::monotonic_ns() - (dozer::dds::now_ns() - r.options().epoch_ns);
    // A sim that fell more than this behind wall time (slow start-up, a stall) does not sprint
    // to catch up: the backlog is dropped and plant time resumes at 1x from where it is, so the
    // services always see sensor data at its real rate (stamps then trail the wall clock).
    constexpr double kMaxBacklog = 0.25;  // [s] of plant time
    dozer::rt::PeriodicTimer timer(period_ns);
    timer.start();
    std::int64_t next_snapshot = 0;
    std::int64_t next_heartbeat = 0;  // the loop thread re-publishes the operator's command
    const auto heartbeat_ns = static_cast<std::int64_t>(std::llround(0.5e9 / cfg_.operator_station.rate_hz));
    constexpr int kMaxCatchUp = 20;  // steps per cycle after a stall (then the sim falls behind)
    while (!stop_.load(std::memory_order_relaxed)) {
      const std::int64_t wake = timer.wait();
      can::Frame f;
      while (tunnel_.receive(f)) r.receive_can_frame(f, dozer::dds::now_ns());
      double target = static_cast<double>(wake - mono0) * 1e-9 * speed_;
      if (target - r.time() > kMaxBacklog) {
        mono0 = wake - static_cast<std::int64_t>(std::llround(r.time() / speed_ * 1e9));
        target = r.time() + step;
        ++backlog_resets_;
      }
      for (int n = 0; n < kMaxCatchUp && r.time() + 0.5 * step <= target && !r.finished(); ++n) {
        r.step();
        flush();
      }
      timer.end_cycle();
      const bool done = r.finished();
      if (wake >= next_snapshot || done) {
        publish_snapshot(timer.stats(), done);
        next_snapshot = wake + 250'000'000;
        wake_.set_trigger_value(true);
      }
      if (wake >= next_heartbeat) {  // twice the heartbeat rate: on_wake writes when one is due
        next_heartbeat = wake + heartbeat_ns;
        wake_.set_trigger_value(true);
      }
      if (done) break;
    }
    publish_snapshot(timer.stats(), r.finished());
  }

  void publish_snapshot(const dozer::rt::LoopStats& st, bool finished) {
    std::unique_lock<std::mutex> lk(snapshot_mutex_, std::try_to_lock);
    if (!lk.owns_lock() && !finished) return;  // the loop thread is reading: next time
    if (!lk.owns_lock()) lk.lock();
    Snapshot& s = snapshot_;
    s.runner = runner_->counters();
    s.can_sent = can_sent_;
    s.can_send_failures = can_send_failures_;
    s.nmea_datagrams = nmea_datagrams_;
    s.nmea_send_failures = nmea_send_failures_;
    s.tunnel = tunnel_.stats();
    s.cycles = st.cycles;
    s.overruns = st.overruns;
    s.skipped = st.skipped;
    s.jitter_p99_ns = st.jitter.quantile_ns(0.99);
    s.compute_p99_ns = st.compute.quantile_ns(0.99);
    s.compute_max_ns = st.compute.max_ns();
    s.t = runner_->time();
    s.distance = runner_->plant().state().distance;
    s.finished = finished;
  }

  Snapshot snapshot() {
    std::lock_guard<std::mutex> lk(snapshot_mutex_);
    return snapshot_;
  }

  // Loop thread: Health, OperatorCommand, log lines, the end of the run.
  void on_wake() {
    wake_.set_trigger_value(false);
    if (!fifo_message_.empty() && !fifo_logged_) {
      spdlog::info("plant thread: {}", fifo_message_);
      fifo_logged_ = true;
    }
    std::optional<sim::OperatorEvent> e;
    {
      std::lock_guard<std::mutex> lk(operator_mutex_);
      e.swap(pending_operator_);
    }
    const auto now = std::chrono::steady_clock::now();
    if (e) {
      sim::to_msg(*e, dozer::dds::now_ns(), operator_msg_);
      have_operator_ = true;
      spdlog::info("operator: {} at t={:.2f} s (target c_Ld {:.2f}, feedforward {})",
                   e->engage ? "engage" : "disengage", e->t, e->target_c_ld, e->feedforward ? "on" : "off");
    }
    // The HMI's heartbeat (docs/control.md "Operator contract"): the command is state, written on
    // every change and again every 1/rate_hz, each time with the next seq and a new stamp, so
    // dozer-control can tell a live operator station from a silent one.
    const auto heartbeat = std::chrono::duration<double>(1.0 / cfg_.operator_station.rate_hz);
    if (have_operator_ && cfg_.operator_station.publish &&
        (e || now - last_operator_write_ >= heartbeat * 0.95)) {
      operator_msg_.seq(++operator_seq_);
      operator_msg_.stamp(dozer::dds::to_msg(dozer::dds::now_ns()));
      operator_writer_.write(operator_msg_);
      last_operator_write_ = now;
    }
    const Snapshot s = snapshot();
    const auto& c = s.runner;
    for (std::size_t k = 0; k < kKinds.size(); ++k) {
      health_.set_counter(kKinds[k].counter, static_cast<std::int64_t>(s.can_sent[k]));
    }
    auto set = [&](const char* name, std::uint64_t v) { health_.set_counter(name, static_cast<std::int64_t>(v)); };
    set("can_send_failures", s.can_send_failures);
    set("nmea_datagrams", s.nmea_datagrams);
    set("nmea_send_failures", s.nmea_send_failures);
    set("gnss_epochs", c.gnss_epochs);
    set("lidar_published", lidar_published_.load());
    set("lidar_publish_failures", lidar_failed_.load());
    set("lidar_states_dropped", c.lidar_states_dropped);
    set("valve_accepted", c.valve_checker.accepted);
    set("valve_rejected_corrupt", c.valve_checker.corrupt);
    set("valve_rejected_stale", c.valve_checker.stale);
    set("valve_rejected_repeated", c.valve_checker.repeated);
    set("valve_rejected_skipped", c.valve_checker.skipped);
    set("valve_rejected_wrong_frame", c.valve_checker.wrong_frame);
    set("valve_decode_errors", c.valve_decode_errors);
    set("valve_disabled", c.valve_disabled);
    set("valve_ignored", c.valve_ignored);
    set("can_other_frames", c.other_frames);
    set("tunnel_rejected_datagrams", s.tunnel.rejected_datagrams);
    set("loop_cycles", s.cycles);
    set("loop_overruns", s.overruns);
    set("loop_skipped", s.skipped);
    health_.set_gauge("sim_time_s", s.t);
    health_.set_gauge("distance_m", s.distance);
    health_.set_gauge("loop_jitter_p99_us", static_cast<double>(s.jitter_p99_ns) * 1e-3);
    health_.set_gauge("loop_compute_p99_us", static_cast<double>(s.compute_p99_ns) * 1e-3);

    const auto& v = c.valve_checker;
    const std::uint64_t rejected = v.corrupt + v.stale + v.repeated + v.skipped + v.wrong_frame + c.valve_decode_errors;
    if (rejected != logged_rejected_) {
      spdlog::warn("valve frames rejected: corrupt={} stale={} repeated={} skipped={} wrong_frame={} "
                   "decode={} (accepted {})",
                   v.corrupt, v.stale, v.repeated, v.skipped, v.wrong_frame, c.valve_decode_errors, v.accepted);
      logged_rejected_ = rejected;
    }
    if (s.finished && !finish_reported_) {
      finish_reported_ = true;
      spdlog::info("run finished at t={:.3f} s, distance {:.2f} m", s.t, s.distance);
      ::kill(::getpid(), SIGTERM);  // the shell's clean stop (exit 0)
    }
  }

  const SimSection cfg_;
  const double speed_;
  std::uint64_t backlog_resets_ = 0;  // plant-loop thread only
  const std::string out_;
  dozer::service::HealthPublisher& health_;
  dozer::dds::Writer<sensor_msgs::msg::PointCloud2PubSubType> lidar_writer_;
  dozer::dds::Writer<dozer_msgs::msg::OperatorCommandPubSubType> operator_writer_;
  can::UdpTunnel tunnel_;
  int nmea_fd_ = -1;
  sockaddr_in nmea_peer_{};
  eprosima::fastdds::dds::GuardCondition wake_;
  // Plant thread.
  std::vector<can::Frame> batch_;
  std::string nmea_buffer_;
  std::array<std::uint64_t, kKinds.size()> can_sent_{};
  std::uint64_t can_send_failures_ = 0, nmea_datagrams_ = 0, nmea_send_failures_ = 0;
  std::string fifo_message_;
  // Lidar thread.
  dozer::sim::sensors::PackOptions pack_;
  sensor_msgs::msg::PointCloud2 cloud_;
  std::atomic<std::uint64_t> lidar_published_{0}, lidar_failed_{0};
  // Shared.
  std::mutex snapshot_mutex_;
  Snapshot snapshot_;
  std::mutex operator_mutex_;
  std::optional<sim::OperatorEvent> pending_operator_;
  // Loop thread only: the operator's command, its heartbeat seq and when it was last written.
  dozer_msgs::msg::OperatorCommand operator_msg_;
  bool have_operator_ = false;
  std::uint64_t operator_seq_ = 0;
  std::chrono::steady_clock::time_point last_operator_write_{};
  std::atomic<bool> stop_{false};
  // Loop thread.
  std::uint64_t logged_rejected_ = 0;
  bool finish_reported_ = false;
  bool fifo_logged_ = false;
  std::unique_ptr<sim::Runner> runner_;
  std::thread thread_;
};

}  // namespace

int main(int argc, char** argv) {
  const dozer::service::Spec spec{"dozer-sim", "config/sim.yaml",
                                  "dozer-sim: the simulated dozer (plant, sensors, CAN/NMEA/DDS)"};
  // The run's own options; everything else goes to the service shell (--config, --domain, ...).
  RunArgs args;
  CLI::App app{spec.description, spec.service};
  app.set_help_flag();
  app.allow_extras();
  app.add_option("--scenario", args.scenario, "scenario YAML")->capture_default_str();
  app.add_option("--machine", args.machine, "machine YAML (default: the scenario's machine)");
  app.add_option("--seed", args.seed, "random seed (default: the scenario's seed)");
  app.add_option("--out", args.out, "run folder for the ground-truth log (default: none)");
  app.add_option("--speed", args.speed, "real-time factor")->check(CLI::Range(0.01, 100.0))->capture_default_str();
  app.add_option("--duration", args.duration, "stop after this much plant time [s]")->check(CLI::PositiveNumber);
  app.add_option("--open-loop", args.open_loop, "drive the valve from a CSV script (t,u or distance,u)");
  app.add_option("--candump", args.candump,
                 "in-process: write every CAN frame (sensors and valve) as a candump log to FILE");
  app.add_flag("--in-process", args.in_process,
               "run simulator, mapping and control cores in this process, faster than real time");
  app.add_option("--feedforward", args.feedforward, "in-process: nominal-path feedforward (off: reactive only)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  app.add_option("--lidar-thread", args.lidar_thread,
                 "in-process: cast the lidar on its own thread (off: on the stepping thread; the "
                 "run is the same)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  app.add_option("--pass-length", args.pass_length, "override the scenario's pass length [m]")
      ->check(CLI::PositiveNumber);
  app.add_option("--control-config", args.control_config, "in-process: dozer-control config (its control: and machine_override: sections; the machine is the plant's)")
      ->capture_default_str();
  app.add_option("--mapping-config", args.mapping_config, "in-process: dozer-mapping config (its mapping: and machine_override: sections)")
      ->capture_default_str();
  app.add_option("--control-set", args.control_set,
                 "in-process: KEY=VALUE on top of the control config, e.g. control.blade.k_f=0.4 (repeatable)")
      ->take_all()->allow_extra_args(false);
  app.add_option("--mapping-set", args.mapping_set,
                 "in-process: KEY=VALUE on top of the mapping config, e.g. mapping.path.d_L=6 (repeatable)")
      ->take_all()->allow_extra_args(false);
  app.add_option("--scenario-set", args.scenario_set,
                 "in-process: KEY=VALUE on top of the scenario, e.g. driver.speed=0.3 (repeatable)")
      ->take_all()->allow_extra_args(false);
  bool help = false;
  app.add_flag("-h,--help", help);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "dozer-sim: error: %s (see --help)\n", e.what());
    return 2;
  }
  std::vector<std::string> rest = app.remaining();
  if (args.in_process && !help) {
    if (!args.open_loop.empty()) {
      std::fprintf(stderr, "dozer-sim: error: --open-loop does not combine with --in-process\n");
      return 2;
    }
    if (!rest.empty()) {
      std::fprintf(stderr, "dozer-sim: error: --in-process takes no service option (%s)\n", rest.front().c_str());
      return 2;
    }
    return run_in_process(args);
  }
  if (!help && !(args.control_set.empty() && args.mapping_set.empty() && args.scenario_set.empty())) {
    // The real-time mode reads no control or mapping config (those are the services' own, with
    // their --set); its scenario takes --pass-length only.
    std::fprintf(stderr, "dozer-sim: error: --control-set, --mapping-set and --scenario-set are for --in-process runs\n");
    return 2;
  }
  if (!args.candump.empty() && !help) {
    // The real-time tunnel is not a bus a file tap belongs on (its loop is real-time); on a
    // machine, candump the SocketCAN interface itself (can-utils: candump -l can0).
    std::fprintf(stderr, "dozer-sim: error: --candump is for --in-process runs\n");
    return 2;
  }
  if (help) {
    std::cout << app.help("", CLI::AppFormatMode::Normal) << "\nService options:\n";
    rest.insert(rest.begin(), "--help");
  }
  sim::RunnerInputs inputs;
  if (!help) {
    try {
      inputs = sim::load_runner_inputs(dozer::service::find_data_file(args.scenario), args.machine);
      if (args.pass_length) inputs.scenario.scenario.pass_length = *args.pass_length;
      if (!args.open_loop.empty()) sim::load_open_loop(args.open_loop);  // fail before starting
    } catch (const std::exception& e) {
      std::fprintf(stderr, "dozer-sim: error: %s\n", e.what());
      return 2;
    }
  }
  std::vector<char*> shell_argv{argv[0]};
  for (auto& a : rest) shell_argv.push_back(a.data());
  shell_argv.push_back(nullptr);
  return dozer::service::run<SimConfig>(
      static_cast<int>(shell_argv.size() - 1), shell_argv.data(), spec,
      [&](dozer::service::Context<SimConfig>& ctx) -> std::shared_ptr<void> {
        try {
          return std::make_shared<SimApp>(ctx, inputs, args);
        } catch (const config::Error&) {
          throw;
        } catch (const std::exception& e) {
          // The shell reports config::Error as bad input (exit 2) with one line.
          throw config::Error(ctx.config_path, 0, 0, "", e.what());
        }
      });
}
