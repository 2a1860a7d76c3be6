#include "dozer/sim/runner.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <mutex>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "dozer/can/messages.hpp"
#include "dozer/nmea/nmea.hpp"
#include "dozer/sim/sensors/sensors_config.hpp"

namespace dozer::sim {

namespace fs = std::filesystem;

const char* to_string(OperatorMode m) {
  switch (m) {
    case OperatorMode::kWaiting: return "waiting";
    case OperatorMode::kDriving: return "driving";
    case OperatorMode::kEngaged: return "engaged";
    case OperatorMode::kFinished: return "finished";
  }
  return "?";
}

// ---- open-loop script ---------------------------------------------------------------------

std::optional<double> OpenLoopScript::command(double t, double distance) const {
  const double k = key == Key::kTime ? t : distance;
  if (rows.empty() || k < rows.front()[0]) return std::nullopt;
  auto it = std::upper_bound(rows.begin(), rows.end(), k,
                             [](double v, const std::array<double, 2>& r) { return v < r[0]; });
  return (*(it - 1))[1];
}

namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

double parse_number(std::string_view s, const std::string& where) {
  s = trim(s);
  double v = 0.0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc{} || end != s.data() + s.size() || !std::isfinite(v)) {
    throw std::invalid_argument(where + ": '" + std::string(s) + "' is not a number");
  }
  return v;
}

}  // namespace

OpenLoopScript parse_open_loop(std::string_view csv, const std::string& name) {
  OpenLoopScript script;
  bool have_header = false;
  int line_no = 0;
  while (!csv.empty()) {
    const auto nl = csv.find('\n');
    std::string_view line = trim(csv.substr(0, nl));
    csv = nl == std::string_view::npos ? std::string_view{} : csv.substr(nl + 1);
    ++line_no;
    if (line.empty() || line.front() == '#') continue;
    const std::string where = name + ":" + std::to_string(line_no);
    const auto comma = line.find(',');
    if (comma == std::string_view::npos || line.find(',', comma + 1) != std::string_view::npos) {
      throw std::invalid_argument(where + ": expected two comma-separated columns");
    }
    const std::string_view a = trim(line.substr(0, comma));
    const std::string_view b = trim(line.substr(comma + 1));
    if (!have_header) {
      if (a == "t" && b == "u") {
        script.key = OpenLoopScript::Key::kTime;
      } else if (a == "distance" && b == "u") {
        script.key = OpenLoopScript::Key::kDistance;
      } else {
        throw std::invalid_argument(where + ": header must be 't,u' or 'distance,u', got '" +
                                    std::string(line) + "'");
      }
      have_header = true;
      continue;
    }
    const double k = parse_number(a, where);
    const double u = parse_number(b, where);
    if (u < -1.0 || u > 1.0) {
      throw std::invalid_argument(where + ": u = " + std::string(b) + " out of range [-1, 1]");
    }
    if (k < 0.0) throw std::invalid_argument(where + ": key " + std::string(a) + " must be >= 0");
    if (!script.rows.empty() && k <= script.rows.back()[0]) {
      throw std::invalid_argument(where + ": key " + std::string(a) + " must increase");
    }
    script.rows.push_back({k, u});
  }
  if (!have_header) throw std::invalid_argument(name + ": empty open-loop script (no header)");
  if (script.rows.empty()) throw std::invalid_argument(name + ": open-loop script has no rows");
  return script;
}

OpenLoopScript load_open_loop(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw std::invalid_argument(file.string() + ": cannot open the open-loop script");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_open_loop(ss.str(), file.string());
}

RunnerInputs load_runner_inputs(const fs::path& scenario, const fs::path& machine) {
  RunnerInputs in;
  in.scenario_path = scenario;
  in.scenario = load_scenario(scenario);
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
  return in;
}

// ---- ground-truth log ---------------------------------------------------------------------

namespace {

struct ProfileLine {
  Eigen::Vector2d a_I;  // start of the pass line [m]
  Eigen::Vector2d u_I;  // unit direction
  double length;        // [m]
};

void write_profile(const fs::path& file, const Terrain& terrain, const ProfileLine& line, double step) {
  std::FILE* f = std::fopen(file.c_str(), "w");
  if (f == nullptr) throw std::runtime_error(file.string() + ": cannot write");
  std::fputs("s,x,y,z_surface,z_frozen\n", f);
  const int n = static_cast<int>(std::floor(line.length / step + 1e-9));
  for (int i = 0; i <= n; ++i) {
    const double s = step * i;
    const Eigen::Vector2d p = line.a_I + s * line.u_I;
    std::fprintf(f, "%.3f,%.4f,%.4f,%.5f,%.5f\n", s, p.x(), p.y(), terrain.surface_height(p.x(), p.y()),
                 terrain.frozen_height(p.x(), p.y()));
  }
  std::fclose(f);
}

std::string iso_utc(std::int64_t ns) {
  const std::time_t secs = static_cast<std::time_t>(ns / 1'000'000'000);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string json_escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    if (c == '"' || c == '\\') out.push_back('\\');
    if (static_cast<unsigned char>(c) >= 0x20) out.push_back(c);
  }
  return out;
}

}  // namespace

class Runner::TruthLog {
 public:
  TruthLog(const fs::path& dir, double rate_hz) : dir_(dir), clock_(rate_hz) {
    fs::create_directories(dir);
    file_ = std::fopen((dir / "truth.csv").c_str(), "w");
    if (file_ == nullptr) throw std::runtime_error((dir / "truth.csv").string() + ": cannot write");
    std::setvbuf(file_, nullptr, _IOFBF, 1 << 20);
    std::fputs(
        "t,distance,x,y,z,roll,pitch,yaw,edge_x,edge_y,edge_z,beta,load_force,c_l,slip_l,slip_r,"
        "pile_volume,soil_moved,spool,spool_command,valve_timed_out,mode\n",
        file_);
  }
  ~TruthLog() { close(); }
  TruthLog(const TruthLog&) = delete;
  TruthLog& operator=(const TruthLog&) = delete;

  // A row for every truth instant up to the state's time (the state of the step that reached
  // it). soil_moved (O(grid)) is re-evaluated at most every kSoilEvery seconds.
  void update(const Plant& plant, OperatorMode mode, bool force = false) {
    const PlantState& s = plant.state();
    bool due = force;
    while (clock_.due(s.t)) due = true;
    if (!due || file_ == nullptr) return;
    if (s.t >= next_soil_t_ || force) {
      soil_moved_ = plant.soil_moved_bank();
      next_soil_t_ = s.t + kSoilEvery;
    }
    std::fprintf(file_,
                 "%.3f,%.4f,%.4f,%.4f,%.4f,%.5f,%.5f,%.5f,%.4f,%.4f,%.4f,%.5f,%.1f,%.4f,%.4f,%.4f,"
                 "%.4f,%.4f,%.4f,%.4f,%d,%d\n",
                 s.t, s.distance, s.p_IV_I.x(), s.p_IV_I.y(), s.p_IV_I.z(), s.roll, s.pitch, s.yaw,
                 s.p_IE_I.x(), s.p_IE_I.y(), s.p_IE_I.z(), s.beta, s.load_force,
                 s.load_force / plant.machine().weight(), s.slip[0], s.slip[1], s.pile_volume,
                 soil_moved_, s.spool, s.spool_command, s.valve_timed_out ? 1 : 0,
                 static_cast<int>(mode));
    ++rows_;
  }
  void close() {
    if (file_ != nullptr) {
      std::fclose(file_);
      file_ = nullptr;
    }
  }
  std::uint64_t rows() const { return rows_; }
  const fs::path& dir() const { return dir_; }

 private:
  static constexpr double kSoilEvery = 0.5;  // [s]
  fs::path dir_;
  sensors::RateClock clock_;
  std::FILE* file_ = nullptr;
  double soil_moved_ = 0.0;
  double next_soil_t_ = 0.0;
  std::uint64_t rows_ = 0;
};

// ---- lidar worker -------------------------------------------------------------------------

// Casts the lidar on its own thread. The stepping thread hands over each step's state; the
// worker casts the beams that fell due with it against its own copy of the terrain, which it
// refreshes around the blade (where the soil changes) after each frame, under terrain_mutex()
// (held by the stepping thread while the plant steps).
class Runner::LidarWorker {
 public:
  LidarWorker(Runner& owner, const sensors::LidarParams& params, const MachineParams& machine,
              std::uint64_t seed, const Plant& plant)
      : owner_(owner),
        plant_(plant),
        lidar_(params, machine,
               sensors::make_rng(seed, static_cast<std::uint64_t>(sensors::Stream::kLidar))),
        terrain_(plant.terrain()),
        ring_(kCapacity) {
    thread_ = std::thread([this] { run(); });
  }
  ~LidarWorker() {
    {
      std::lock_guard<std::mutex> lk(mutex_);
      stop_ = true;
    }
    cv_.notify_one();
    thread_.join();
  }
  LidarWorker(const LidarWorker&) = delete;
  LidarWorker& operator=(const LidarWorker&) = delete;

  // False when the worker is kCapacity states behind (the state is dropped).
  bool push(const PlantState& s) {
    {
      std::lock_guard<std::mutex> lk(mutex_);
      if (count_ == kCapacity) return false;
      ring_[(head_ + count_) % kCapacity] = s;
      ++count_;
    }
    cv_.notify_one();
    return true;
  }
  std::mutex& terrain_mutex() { return terrain_mutex_; }

 private:
  static constexpr std::size_t kCapacity = 512;
  static constexpr double kRefreshHalfWidth = 6.0;  // [m] square around the edge

  void run() {
    PlantState s;
    for (;;) {
      {
        std::unique_lock<std::mutex> lk(mutex_);
        cv_.wait(lk, [this] { return stop_ || count_ > 0; });
        if (stop_) return;
        s = ring_[head_];
        head_ = (head_ + 1) % kCapacity;
        --count_;
      }
      if (lidar_.step(s, terrain_, frame_)) {
        owner_.deliver_lidar(frame_);
        refresh(s);
      }
    }
  }

  void refresh(const PlantState& s) {
    std::lock_guard<std::mutex> lk(terrain_mutex_);
    const Terrain& src = plant_.terrain();
    const double x = s.p_IE_I.x();
    const double y = s.p_IE_I.y();
    const NodeIndex lo = src.nearest(x - kRefreshHalfWidth, y - kRefreshHalfWidth);
    const NodeIndex hi = src.nearest(x + kRefreshHalfWidth, y + kRefreshHalfWidth);
    for (int iy = lo.iy; iy <= hi.iy; ++iy) {
      for (int ix = lo.ix; ix <= hi.ix; ++ix) {
        const NodeIndex n{ix, iy};
        const double z = src.surface_at(n);
        if (z != terrain_.surface_at(n)) terrain_.set_node(n, z, src.frozen_at(n));
      }
    }
    terrain_.refresh_block_bounds();  // lowered cells: keep ray casting fast over the cut
  }

  Runner& owner_;
  const Plant& plant_;
  sensors::Lidar lidar_;
  Terrain terrain_;
  sensors::LidarFrame frame_;
  std::mutex terrain_mutex_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<PlantState> ring_;
  std::size_t head_ = 0;
  std::size_t count_ = 0;
  bool stop_ = false;
  std::thread thread_;
};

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
  auto fail = [](const std::string& what) { throw std::invalid_argument("RunnerOptions: " + what); };
  if (!(o.step > 0.0 && o.step <= 0.1)) fail("step = " + std::to_string(o.step) + ": expected (0, 0.1] s");
  if (o.duration && !(*o.duration > 0.0)) fail("duration = " + std::to_string(*o.duration) + ": must be > 0");
  if (!(o.truth_rate_hz > 0.0 && o.truth_rate_hz <= 1000.0)) fail("truth_rate_hz out of (0, 1000]");
  if (!(o.profile_step > 0.0)) fail("profile_step must be > 0");
  if (!(o.valve_status_rate_hz > 0.0)) fail("valve_status_rate_hz must be > 0");
  if (!(o.valve_frame_timeout > 0.0)) fail("valve_frame_timeout must be > 0");
}

constexpr double kRpmToRadPerS = 2.0 * std::numbers::pi / 60.0;

}  // namespace

Runner::Runner(const RunnerInputs& inputs, const RunnerOptions& options, SimSink* sink)
    : options_(options),
      sink_(sink),
      seed_(options.seed.value_or(inputs.scenario.scenario.seed)),
      scenario_name_(inputs.scenario.scenario.name),
      machine_name_(inputs.machine.name),
      valve_checker_(valve_checker_config(options)),
      valve_status_clock_(options.valve_status_rate_hz) {
  validate(options_);
  plant_ = std::make_unique<Plant>(inputs.machine, inputs.scenario.scenario, seed_);
  suite_ = std::make_unique<sensors::SensorSuite>(suite_config(inputs.sensors, options_.lidar),
                                                  inputs.machine, seed_);
  if (!options_.run_dir.empty()) {
    truth_ = std::make_unique<TruthLog>(options_.run_dir, options_.truth_rate_hz);
    const Scenario& sc = plant_->scenario();
    const ProfileLine line{sc.start_I.head<2>(), {std::cos(sc.start_yaw), std::sin(sc.start_yaw)},
                           sc.pass_length + options_.profile_margin};
    write_profile(options_.run_dir / "profile_before.csv", plant_->initial_terrain(), line,
                  options_.profile_step);
    if (!inputs.scenario_path.empty()) {
      fs::copy_file(inputs.scenario_path, options_.run_dir / "scenario.yaml",
                    fs::copy_options::overwrite_existing);
    }
    truth_->update(*plant_, mode_, true);
  }
  if (options_.lidar == LidarMode::kWorker && inputs.sensors.lidar_enabled) {
    lidar_worker_ = std::make_unique<LidarWorker>(*this, inputs.sensors.lidar, inputs.machine, seed_,
                                                  *plant_);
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

void Runner::stop_lidar() { lidar_worker_.reset(); }

bool Runner::finished() const {
  return plant_->finished() || (options_.duration && time() >= *options_.duration - 1e-9);
}

std::int64_t Runner::stamp_ns(double t) const {
  return options_.epoch_ns + static_cast<std::int64_t>(std::llround(t * 1e9));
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
  suite_->step(s, plant_->terrain(), sensors::scripted_operator(s, plant_->scenario()), outputs_);
  emit(outputs_);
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
    can::Frame f;
    auto send = [&](double t) {
      f.stamp_ns = stamp_ns(t);
      ++counters_.can_frames;
      sink_->on_can_frame(f);
    };
    for (const auto& x : out.imu) {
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
    for (const auto& x : out.lift_joint) {
      can::encode(can::BladeJoint{x.beta, x.beta_rate}, f);
      send(x.t);
    }
    for (const auto& x : out.track_rpm) {
      can::encode(can::TrackSpeed{x.rpm[0] * kRpmToRadPerS, x.rpm[1] * kRpmToRadPerS}, f);
      send(x.t);
    }
    for (const auto& x : out.hst_pressure) {
      // Δp_m = p_A − p_B (docs/protocols.md): the low side sits at the charge pressure.
      const double pc = options_.hst_charge_pressure;
      can::encode(can::HstPressure{pc + std::max(x.dp[0], 0.0), pc + std::max(-x.dp[0], 0.0),
                                   pc + std::max(x.dp[1], 0.0), pc + std::max(-x.dp[1], 0.0)},
                  f);
      send(x.t);
    }
    for (const auto& x : out.joystick) {
      can::OperatorJoystick j;
      j.blade_lever = x.lever;
      j.auto_engage = x.engage;
      j.lever_neutral = std::abs(x.lever) < 0.02;
      j.counter = joystick_counter_;
      joystick_counter_ = static_cast<std::uint8_t>((joystick_counter_ + 1u) & 0x0Fu);
      can::encode(j, f);
      send(x.t);
    }
    char buf[nmea::kMaxSentenceLength + 8];
    auto put = [&](std::size_t n) {
      if (n == 0) return;
      ++counters_.nmea_sentences;
      sink_->on_nmea(std::string_view(buf, n));
    };
    for (const auto& g : out.gnss) {
      const std::int64_t ns = stamp_ns(g.t);
      const double tod = static_cast<double>(ns % 86'400'000'000'000) * 1e-9;
      nmea::Gga gga;
      gga.time_of_day_s = tod;
      gga.satellites = static_cast<std::uint8_t>(std::clamp(g.satellites, 0, 99));
      switch (g.quality) {
        case sensors::FixQuality::kFixed: gga.quality = nmea::FixQuality::kRtkFixed; break;
        case sensors::FixQuality::kFloat: gga.quality = nmea::FixQuality::kRtkFloat; break;
        case sensors::FixQuality::kLost: gga.quality = nmea::FixQuality::kInvalid; break;
      }
      if (g.has_position && gga.quality != nmea::FixQuality::kInvalid) {
        gga.has_position = true;
        gga.lat_deg = g.lat_deg;
        gga.lon_deg = g.lon_deg;
        gga.hdop = g.hdop;
        gga.altitude_msl_m = g.h - options_.geoid_separation;
        gga.geoid_separation_m = options_.geoid_separation;
        gga.age_of_differential_s = g.age_of_corrections;
      }
      put(nmea::write(gga, buf));
      nmea::Hdt hdt;
      if (g.has_heading) hdt.heading_rad = g.heading;
      put(nmea::write(hdt, buf));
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
        put(nmea::write(gst, buf));
      }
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
  can::LiftValveStatus st;
  st.spool_position = s.spool;
  // Solenoid currents: a 0.2 A threshold plus 0.6 A at full stroke (estimate, typical of 24 V
  // proportional coils); the raise coil is A.
  const double i = std::abs(s.spool) > 0.01 ? 0.2 + 0.6 * std::abs(s.spool) : 0.0;
  st.current_a = s.spool > 0.0 ? i : 0.0;
  st.current_b = s.spool < 0.0 ? i : 0.0;
  if (valve_rejecting_) {
    st.state = can::ValveDriverState::kNeutralRejected;
  } else if (s.valve_timed_out) {
    st.state = can::ValveDriverState::kNeutralTimeout;
  } else {
    st.state = can::ValveDriverState::kActive;
  }
  st.last_command_counter = last_valve_counter_;
  const auto& c = valve_checker_.counters();
  st.rejected_commands =
      static_cast<std::uint8_t>((c.wrong_frame + c.corrupt + c.stale + c.repeated + c.skipped) & 0xFFu);
  can::Frame f;
  can::encode(st, f);
  f.stamp_ns = stamp_ns(s.t);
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
  const Scenario& sc = plant_->scenario();
  const ProfileLine line{sc.start_I.head<2>(), {std::cos(sc.start_yaw), std::sin(sc.start_yaw)},
                         sc.pass_length + options_.profile_margin};
  write_profile(dir / "profile_after.csv", plant_->terrain(), line, options_.profile_step);

  std::FILE* f = std::fopen((dir / "meta.json").c_str(), "w");
  if (f == nullptr) throw std::runtime_error((dir / "meta.json").string() + ": cannot write");
  const PlantState& s = plant_->state();
  const RunnerCounters& c = counters_;
  std::fprintf(f, "{\n");
  std::fprintf(f, "  \"seed\": %llu,\n", static_cast<unsigned long long>(seed_));
  std::fprintf(f, "  \"scenario\": \"%s\",\n", json_escape(scenario_name_).c_str());
  std::fprintf(f, "  \"machine\": \"%s\",\n", json_escape(machine_name_).c_str());
  std::fprintf(f, "  \"start_time\": \"%s\",\n", iso_utc(options_.epoch_ns).c_str());
  std::fprintf(f, "  \"epoch_ns\": %lld,\n", static_cast<long long>(options_.epoch_ns));
  std::fprintf(f, "  \"step_s\": %.6f,\n", options_.step);
  std::fprintf(f, "  \"open_loop\": %s,\n", options_.open_loop ? "true" : "false");
  std::fprintf(f, "  \"end_t_s\": %.3f,\n", s.t);
  std::fprintf(f, "  \"distance_m\": %.4f,\n", s.distance);
  std::fprintf(f, "  \"soil_moved_m3\": %.5f,\n", plant_->soil_moved_bank());
  std::fprintf(f, "  \"mode\": \"%s\",\n", to_string(mode_));
  std::fprintf(f, "  \"counters\": {\n");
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
  bool first = true;
  for (const auto& [name, value] : rows) {
    std::fprintf(f, "%s    \"%s\": %llu", first ? "" : ",\n", name, static_cast<unsigned long long>(value));
    first = false;
  }
  for (const auto& [name, value] : extra) {
    std::fprintf(f, ",\n    \"%s\": %.17g", json_escape(name).c_str(), value);
  }
  std::fprintf(f, "\n  }\n}\n");
  std::fclose(f);
}

}  // namespace dozer::sim
