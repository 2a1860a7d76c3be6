#include "dozer/sim/runner.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "dozer/can/messages.hpp"
#include "dozer/nmea/nmea.hpp"

namespace dozer::sim {
namespace {

namespace fs = std::filesystem;

const RunnerInputs& flat() {
  static const RunnerInputs in = load_runner_inputs("config/scenarios/flat.yaml");
  return in;
}

// Records everything the runner hands out.
struct Recorder : SimSink {
  std::vector<sensors::ImuSample> imu;
  std::vector<sensors::GnssSample> gnss;
  std::vector<can::Frame> frames;
  std::vector<std::string> nmea;
  std::vector<OperatorEvent> ops;
  std::vector<sensors::LidarFrame> lidar;
  void on_imu(const sensors::ImuSample& s) override { imu.push_back(s); }
  void on_gnss(const sensors::GnssSample& s) override { gnss.push_back(s); }
  void on_can_frame(const can::Frame& f) override { frames.push_back(f); }
  void on_nmea(std::string_view s) override { nmea.emplace_back(s); }
  void on_operator(const OperatorEvent& e) override { ops.push_back(e); }
  void on_lidar_frame(const sensors::LidarFrame& f) override { lidar.push_back(f); }
  std::size_t count(const can::MessageSpec& spec) const {
    std::size_t n = 0;
    for (const auto& f : frames) n += f.id == spec.id ? 1 : 0;
    return n;
  }
};

RunnerOptions no_lidar() {
  RunnerOptions o;
  o.lidar = LidarMode::kOff;
  o.encode = true;
  return o;
}

void run_for(Runner& r, double seconds) {
  while (r.time() < seconds - 1e-9 && !r.finished()) r.step();
}

// A LIFT_VALVE_CMD as dozer-control sends it.
can::Frame valve_frame(double spool, std::uint8_t counter, std::int64_t stamp_ns, bool enable = true) {
  can::LiftValveCommand c;
  c.spool = spool;
  c.enable = enable;
  c.mode = can::ControlMode::kAutoLoading;
  c.counter = counter;
  can::Frame f;
  can::encode(c, f);
  f.stamp_ns = stamp_ns;
  return f;
}

TEST(OpenLoopScript, ParsesTimeAndDistanceKeysAndHoldsEachValueUntilTheNextRow) {
  const auto s = parse_open_loop("# dig then lift\nt,u\n0.5,-0.4\n2.0, 0.6\n");
  EXPECT_EQ(s.key, OpenLoopScript::Key::kTime);
  ASSERT_EQ(s.rows.size(), 2U);
  EXPECT_FALSE(s.command(0.4, 100.0).has_value());  // before the first row: no command
  EXPECT_DOUBLE_EQ(*s.command(0.5, 0.0), -0.4);
  EXPECT_DOUBLE_EQ(*s.command(1.99, 0.0), -0.4);
  EXPECT_DOUBLE_EQ(*s.command(2.0, 0.0), 0.6);
  EXPECT_DOUBLE_EQ(*s.command(50.0, 0.0), 0.6);

  const auto d = parse_open_loop("distance,u\n3,-1\n");
  EXPECT_EQ(d.key, OpenLoopScript::Key::kDistance);
  EXPECT_FALSE(d.command(100.0, 2.9).has_value());
  EXPECT_DOUBLE_EQ(*d.command(0.0, 3.0), -1.0);
}

TEST(OpenLoopScript, RejectsBadInputNamingTheLine) {
  auto message = [](const std::string& csv) {
    try {
      parse_open_loop(csv, "f.csv");
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message("time,u\n"), "f.csv:1: header must be 't,u' or 'distance,u', got 'time,u'");
  EXPECT_EQ(message("t,u\n1,0.5\n1,0.2\n"), "f.csv:3: key 1 must increase");
  EXPECT_EQ(message("t,u\n1,1.5\n"), "f.csv:2: u = 1.5 out of range [-1, 1]");
  EXPECT_EQ(message("t,u\n1,x\n"), "f.csv:2: 'x' is not a number");
  EXPECT_EQ(message("t,u\n"), "f.csv: open-loop script has no rows");
}

TEST(Runner, SameSeedGivesTheSameFramesAndAnotherSeedDoesNot) {
  auto frames = [](std::optional<std::uint64_t> seed) {
    Recorder rec;
    RunnerOptions o = no_lidar();
    o.seed = seed;
    Runner r(flat(), o, &rec);
    run_for(r, 1.0);
    return rec.frames;
  };
  const auto a = frames(std::nullopt);
  const auto b = frames(std::nullopt);
  const auto c = frames(7);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.size(), c.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].id, b[i].id);
    EXPECT_EQ(a[i].data, b[i].data) << "frame " << i;
    EXPECT_EQ(a[i].stamp_ns, b[i].stamp_ns);
    differ += a[i].data != c[i].data ? 1 : 0;
  }
  EXPECT_GT(differ, a.size() / 4) << "seed 7 should change the sensor noise";
}

TEST(Runner, EncodesEverySensorAtItsRateAndTheFramesDecodeToTheSamples) {
  Recorder rec;
  Runner r(flat(), no_lidar(), &rec);
  run_for(r, 2.0);
  // 2 s of plant time: IMU 200 Hz (ARI + ACCS), 100 Hz lift joint / tracks / HST / valve
  // status, 50 Hz joystick; the first instant is t = 0, taken at the first step.
  EXPECT_NEAR(static_cast<double>(rec.count(can::spec::kAngularRate)), 400.0, 1.0);
  EXPECT_NEAR(static_cast<double>(rec.count(can::spec::kAcceleration)), 400.0, 1.0);
  EXPECT_NEAR(static_cast<double>(rec.count(can::spec::kBladeJoint)), 200.0, 1.0);
  EXPECT_NEAR(static_cast<double>(rec.count(can::spec::kTrackSpeed)), 200.0, 1.0);
  EXPECT_NEAR(static_cast<double>(rec.count(can::spec::kHstPressure)), 200.0, 1.0);
  EXPECT_NEAR(static_cast<double>(rec.count(can::spec::kLiftValveStatus)), 200.0, 1.0);
  EXPECT_NEAR(static_cast<double>(rec.count(can::spec::kOperatorJoystick)), 100.0, 1.0);
  EXPECT_EQ(r.counters().can_frames, rec.frames.size());

  // ARI/ACCS carry the IMU samples within the DBC resolution (1/128 deg/s, 0.01 m/s²).
  std::size_t k = 0;
  can::SafetyRxChecker joystick({can::spec::kOperatorJoystick.id, 50'000'000, 3});
  for (const auto& f : rec.frames) {
    if (f.id == can::spec::kAngularRate.id) {
      const auto m = can::decode_as<can::AngularRate>(f);
      ASSERT_TRUE(m.has_value());
      ASSERT_LT(k, rec.imu.size());
      EXPECT_NEAR(m->w_y, rec.imu[k].w_IV_V.y(), 0.5 / 128.0 * std::numbers::pi / 180.0 + 1e-9);
      EXPECT_EQ(f.stamp_ns, r.stamp_ns(rec.imu[k].t));
    } else if (f.id == can::spec::kAcceleration.id) {
      const auto m = can::decode_as<can::Acceleration>(f);
      ASSERT_TRUE(m.has_value());
      EXPECT_NEAR(m->f_z, rec.imu[k].f_V.z(), 0.005 + 1e-9);
      ++k;
    } else if (f.id == can::spec::kOperatorJoystick.id) {
      // The rolling counter and CRC are what the control side's checker expects.
      EXPECT_EQ(joystick.check(f, f.stamp_ns), can::SafetyVerdict::kAccepted);
    } else if (f.id == can::spec::kHstPressure.id) {
      const auto m = can::decode_as<can::HstPressure>(f);
      ASSERT_TRUE(m.has_value());
      EXPECT_GE(std::min({m->p_left_a, m->p_left_b, m->p_right_a, m->p_right_b}), 2.5e6 - 1.0);
    }
  }
  EXPECT_EQ(k, rec.imu.size());
  // Standing still on level ground before the start delay: the accelerometer reads +g on z.
  EXPECT_NEAR(rec.imu[50].f_V.z(), 9.81, 0.6);

  // GNSS: 10 Hz, each epoch GGA + HDT + GST that common/nmea parses back.
  ASSERT_GE(rec.gnss.size(), 19U);
  ASSERT_EQ(rec.nmea.size(), 3 * rec.gnss.size());
  for (std::size_t i = 0; i < rec.nmea.size(); ++i) {
    nmea::Sentence s;
    ASSERT_EQ(nmea::parse(rec.nmea[i], s), nmea::ParseError::kOk) << rec.nmea[i];
    const auto& g = rec.gnss[i / 3];
    if (i % 3 == 0) {
      const auto& gga = std::get<nmea::Gga>(s);
      EXPECT_EQ(gga.quality, nmea::FixQuality::kRtkFixed);
      EXPECT_NEAR(gga.lat_deg, g.lat_deg, 1e-8);
      EXPECT_NEAR(*gga.altitude_msl_m + *gga.geoid_separation_m, g.h, 2e-3);
    } else if (i % 3 == 1) {
      EXPECT_NEAR(*std::get<nmea::Hdt>(s).heading_rad, g.heading, 1e-4);
    } else {
      EXPECT_NEAR(*std::get<nmea::Gst>(s).sigma_lat_m, g.sigma_north, 1e-3);
    }
  }
}

TEST(Runner, AppliesCheckedValveFramesAndRejectsCorruptRepeatedAndStaleOnes) {
  Runner r(flat(), no_lidar(), nullptr);
  std::uint8_t counter = 0;
  // 0.5 s of full raise at 200 Hz: the spool follows through its lag (80 ms).
  while (r.time() < 0.5) {
    const std::int64_t now = r.stamp_ns(r.time());
    EXPECT_EQ(r.receive_can_frame(valve_frame(1.0, counter, now), now), can::SafetyVerdict::kAccepted);
    counter = static_cast<std::uint8_t>((counter + 1) & 0x0F);
    r.step();
  }
  EXPECT_GT(r.plant().state().spool, 0.9);
  EXPECT_FALSE(r.plant().state().valve_timed_out);

  const std::int64_t now = r.stamp_ns(r.time());
  can::Frame corrupt = valve_frame(-1.0, counter, now);
  corrupt.data[0] ^= 0x01;  // one flipped bit: the CRC no longer matches
  EXPECT_EQ(r.receive_can_frame(corrupt, now), can::SafetyVerdict::kCorrupt);
  const std::uint8_t last = static_cast<std::uint8_t>((counter + 15) & 0x0F);
  EXPECT_EQ(r.receive_can_frame(valve_frame(-1.0, last, now), now), can::SafetyVerdict::kRepeated);
  EXPECT_EQ(r.receive_can_frame(valve_frame(-1.0, counter, now - 200'000'000), now),
            can::SafetyVerdict::kStale);
  EXPECT_EQ(r.plant().state().spool_command, 1.0) << "no rejected frame may reach the valve";
  const auto& c = r.counters().valve_checker;
  EXPECT_EQ(c.corrupt, 1U);
  EXPECT_EQ(c.repeated, 1U);
  EXPECT_EQ(c.stale, 1U);
  EXPECT_EQ(c.accepted, r.counters().steps);

  // Accepted but enable = 0: the driver holds neutral.
  EXPECT_EQ(r.receive_can_frame(valve_frame(1.0, counter, now, false), now), can::SafetyVerdict::kAccepted);
  r.step();
  EXPECT_EQ(r.plant().state().spool_command, 0.0);
  EXPECT_EQ(r.counters().valve_disabled, 1U);

  // Commands stop: the plant's timeout (0.1 s) puts the valve at neutral.
  run_for(r, r.time() + 0.2);
  EXPECT_TRUE(r.plant().state().valve_timed_out);
  // Other frames on the bus are ignored.
  can::Frame imu;
  can::encode(can::AngularRate{}, imu);
  EXPECT_EQ(r.receive_can_frame(imu, now), can::SafetyVerdict::kWrongFrame);
  EXPECT_EQ(r.counters().other_frames, 1U);
}

TEST(Runner, OpenLoopScriptDrivesTheValveAndOtherCommandsAreIgnored) {
  RunnerOptions o = no_lidar();
  o.open_loop = parse_open_loop("t,u\n0.2,-0.6\n0.6,0.8\n");
  Runner r(flat(), o, nullptr);
  run_for(r, 0.1);
  EXPECT_TRUE(r.plant().state().valve_timed_out) << "no command before the first row";
  run_for(r, 0.4);
  EXPECT_DOUBLE_EQ(r.plant().state().spool_command, -0.6);
  r.set_valve_command(1.0);
  EXPECT_EQ(r.counters().valve_ignored, 1U);
  run_for(r, 1.0);
  EXPECT_DOUBLE_EQ(r.plant().state().spool_command, 0.8);
  EXPECT_GT(r.plant().state().spool, 0.75);  // 0.4 s = 5 lags after the step
}

TEST(Runner, OperatorEngagesAtTheEngageDistanceAndDisengagesAtTheEnd) {
  Recorder rec;
  RunnerOptions o = no_lidar();
  o.encode = false;
  o.duration = 12.0;
  Runner r(flat(), o, &rec);
  while (!r.finished()) r.step();
  ASSERT_EQ(rec.ops.size(), 3U);
  EXPECT_FALSE(rec.ops[0].engage);
  EXPECT_EQ(rec.ops[0].seq, 1U);
  EXPECT_TRUE(rec.ops[1].engage);
  EXPECT_DOUBLE_EQ(rec.ops[1].target_c_ld, 0.55);  // flat.yaml driver.target_c_ld
  EXPECT_TRUE(rec.ops[1].feedforward);
  EXPECT_FALSE(rec.ops[2].engage);
  EXPECT_EQ(rec.ops[2].seq, 3U);
  EXPECT_NEAR(rec.ops[2].t, 12.0, 1e-9);
  EXPECT_EQ(r.mode(), OperatorMode::kFinished);
  // Engaged at 2 m: 1 s start delay plus ≈ 5 s at 0.40 m/s (plus the track speed lag).
  EXPECT_GT(rec.ops[1].t, 6.0);
  EXPECT_LT(rec.ops[1].t, 7.5);
}

std::vector<std::string> read_lines(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

TEST(Runner, WritesTheGroundTruthFolder) {
  const fs::path dir = fs::temp_directory_path() / ("dozer_runner_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  {
    RunnerOptions o = no_lidar();
    o.run_dir = dir;
    o.duration = 2.0;
    Runner r(flat(), o, nullptr);
    while (!r.finished()) r.step();
    r.finish({{"loop_overruns", 3.0}});
  }
  const auto truth = read_lines(dir / "truth.csv");
  ASSERT_FALSE(truth.empty());
  EXPECT_EQ(truth[0],
            "t,distance,x,y,z,roll,pitch,yaw,edge_x,edge_y,edge_z,beta,load_force,c_l,slip_l,slip_r,"
            "pile_volume,soil_moved,spool,spool_command,valve_timed_out,mode");
  // Header, t = 0, 50 Hz over 2 s (100 rows), and the final row written by finish().
  EXPECT_EQ(truth.size(), 1U + 1U + 100U + 1U);
  EXPECT_EQ(truth[1].substr(0, 6), "0.000,");
  // flat: pass 35 m + 8 m margin every 0.05 m → 861 rows plus the header.
  EXPECT_EQ(read_lines(dir / "profile_before.csv").size(), 862U);
  const auto after = read_lines(dir / "profile_after.csv");
  ASSERT_EQ(after.size(), 862U);
  EXPECT_EQ(after[0], "s,x,y,z_surface,z_frozen");
  EXPECT_TRUE(fs::exists(dir / "scenario.yaml"));
  std::ifstream meta(dir / "meta.json");
  std::stringstream ss;
  ss << meta.rdbuf();
  EXPECT_NE(ss.str().find("\"seed\": 1,"), std::string::npos) << ss.str();
  EXPECT_NE(ss.str().find("\"scenario\": \"flat\""), std::string::npos);
  EXPECT_NE(ss.str().find("\"loop_overruns\": 3"), std::string::npos);
  fs::remove_all(dir);
}

TEST(Runner, LidarOnTheWorkerThreadGivesTheInlineFramesAt20Hz) {
  // Counted on plant time, not wall time: after 0.5 s of steps the worker is waited for until it
  // has cast every state it was handed (wait_lidar), so a slow build (Debug + ASan) or a loaded
  // machine gives the same frames as a fast one. The limit only guards against a hang.
  constexpr auto kHangGuard = std::chrono::seconds(60);
  struct Run {
    std::vector<sensors::LidarFrame> frames;
    std::uint64_t counted = 0;
    std::uint64_t dropped = 0;
  };
  auto frames = [&](LidarMode mode) {
    Recorder rec;
    RunnerOptions o;
    o.lidar = mode;
    Run out;
    {
      Runner r(flat(), o, &rec);
      run_for(r, 0.5);
      EXPECT_TRUE(r.wait_lidar(kHangGuard));
      out.counted = r.lidar_frames();
      out.dropped = r.counters().lidar_states_dropped;
    }
    out.frames = rec.lidar;
    return out;
  };
  const Run inline_run = frames(LidarMode::kInline);
  const Run worker_run = frames(LidarMode::kWorker);
  // 20 Hz: frames complete at 0.05, 0.10, ... ; whether the one ending at 0.5 s is in depends on
  // the last step's rounding, the same in both modes.
  EXPECT_GE(inline_run.frames.size(), 9U);
  EXPECT_LE(inline_run.frames.size(), 10U);
  EXPECT_EQ(inline_run.counted, inline_run.frames.size());
  // The worker took every state (100 steps, ring of 512) and cast exactly the inline frames.
  EXPECT_EQ(worker_run.dropped, 0U);
  EXPECT_EQ(worker_run.counted, worker_run.frames.size());
  ASSERT_EQ(worker_run.frames.size(), inline_run.frames.size());
  // Same random stream and (before any soil moved) the same terrain: the same points.
  for (std::size_t i = 0; i < inline_run.frames.size(); ++i) {
    const auto& w = worker_run.frames[i];
    const auto& in = inline_run.frames[i];
    EXPECT_EQ(w.index, in.index);
    EXPECT_DOUBLE_EQ(w.t0, in.t0);
    ASSERT_EQ(w.points.size(), 2590U);
    EXPECT_EQ(w.returns, in.returns);
    EXPECT_EQ(w.points[1000].p_s, in.points[1000].p_s);
  }
}

// The in-process mode: the lidar cast on the runner's lidar thread from a snapshot of the terrain
// that the blade is cutting gives bit for bit the frames of the stepping thread, in the same steps.
TEST(Runner, ThreadedLidarGivesTheInlineFramesInTheSameStepsWhileTheBladeCuts) {
  static const RunnerInputs gentle = [] {
    RunnerInputs in = load_runner_inputs("config/scenarios/gentle.yaml");
    in.scenario.scenario.driver.initial_beta = 0.0;
    return in;
  }();
  struct StepRecorder : SimSink {
    const Runner* runner = nullptr;
    std::vector<sensors::LidarFrame> frames;
    std::vector<std::uint64_t> steps;  // runner step count when each frame came
    void on_lidar_frame(const sensors::LidarFrame& f) override {
      frames.push_back(f);
      steps.push_back(runner->counters().steps);
    }
  };
  struct Run {
    StepRecorder rec;
    double cut_m3 = 0.0;
  };
  auto run = [&](LidarMode mode, Run& out) {
    RunnerOptions o;
    o.lidar = mode;
    Runner r(gentle, o, &out.rec);
    out.rec.runner = &r;
    // DigDriver's law (6 cm below the initial surface) through the runner's valve.
    while (r.time() < 8.0 - 1e-9) {
      const PlantState& s = r.plant().state();
      const double ground = r.plant().initial_terrain().surface_height(s.p_IE_I.x(), s.p_IE_I.y());
      r.set_valve_command(std::clamp(3.0 * (ground - 0.06 - s.p_IE_I.z()), -1.0, 1.0));
      r.step();
    }
    out.cut_m3 = r.plant().state().cut_bank_volume;
  };
  Run in, th;
  run(LidarMode::kInline, in);
  run(LidarMode::kThreaded, th);
  EXPECT_GT(in.cut_m3, 0.2);  // the terrain changed under the lidar
  EXPECT_EQ(th.cut_m3, in.cut_m3);
  ASSERT_GE(in.rec.frames.size(), 159U);  // 20 Hz over 8 s
  ASSERT_EQ(th.rec.frames.size(), in.rec.frames.size());
  EXPECT_EQ(th.rec.steps, in.rec.steps);
  std::size_t differing = 0, returns = 0;
  for (std::size_t i = 0; i < in.rec.frames.size(); ++i) {
    const auto& a = in.rec.frames[i];
    const auto& b = th.rec.frames[i];
    ASSERT_EQ(a.points.size(), b.points.size());
    EXPECT_EQ(a.index, b.index);
    EXPECT_EQ(a.t0, b.t0);
    EXPECT_EQ(a.returns, b.returns);
    returns += static_cast<std::size_t>(a.returns);
    for (std::size_t k = 0; k < a.points.size(); ++k) {
      const auto& p = a.points[k];
      const auto& q = b.points[k];
      // Bit patterns: NaN coordinates (no return) compare equal too.
      if (std::memcmp(p.p_s.data(), q.p_s.data(), sizeof(float) * 3) != 0 ||
          p.intensity != q.intensity || p.t != q.t || p.label != q.label) {
        ++differing;
      }
    }
  }
  EXPECT_EQ(differing, 0U);
  EXPECT_GT(returns, in.rec.frames.size() * 500);
}

TEST(Runner, AfterStopLidarNoFrameComesFromTheWorkerThread) {
  // dozer-sim's shell tears down what on_lidar_frame uses after stop_lidar(); a frame from the
  // worker after it had crashed the shell on SIGTERM.
  Recorder rec;
  RunnerOptions o;
  o.lidar = LidarMode::kWorker;
  Runner r(flat(), o, &rec);
  run_for(r, 0.3);
  ASSERT_TRUE(r.wait_lidar(std::chrono::seconds(60)));  // the worker caught up (guard: a hang)
  r.stop_lidar();
  const std::size_t at_stop = rec.lidar.size();  // the worker is joined: safe to read
  EXPECT_GE(at_stop, 1U);
  run_for(r, 0.8);  // 10 more frames would fall due
  r.stop_lidar();   // idempotent
  EXPECT_EQ(rec.lidar.size(), at_stop);
  EXPECT_GT(r.time(), 0.79);
}

}  // namespace
}  // namespace dozer::sim

namespace dozer::sim {
namespace {

TEST(RunnerInputs, TheScenariosMachineIsFoundBesideTheScenarioFromAnyDirectory) {
  // As installed (/usr/share/dozer/config/{scenarios,machine}) or run from elsewhere: the
  // scenario's "config/machine/dh13k.yaml" is not under the working directory.
  const std::filesystem::path cwd = std::filesystem::current_path();
  const std::filesystem::path scenario =
      std::filesystem::absolute("config/scenarios/flat.yaml");  // tests run in the source tree
  ASSERT_TRUE(std::filesystem::exists(scenario)) << scenario;
  const std::filesystem::path elsewhere = std::filesystem::temp_directory_path();
  std::filesystem::current_path(elsewhere);
  RunnerInputs in;
  std::string error;
  try {
    in = load_runner_inputs(scenario);
  } catch (const std::exception& e) {
    error = e.what();
  }
  std::filesystem::current_path(cwd);
  ASSERT_TRUE(error.empty()) << error;
  EXPECT_EQ(in.machine.name, "dh13k");
  EXPECT_TRUE(in.machine_path.is_absolute()) << in.machine_path;
  EXPECT_TRUE(std::filesystem::exists(in.machine_path));
}

// The scenario's `design:` (docs/design.md "Design scenarios"): the keys of mapping.yaml's.
TEST(RunnerInputs, TheScenariosDesignIsLoadedIntoTheWorksiteFrame) {
  const RunnerInputs pad = load_runner_inputs("config/scenarios/design_pad_gentle.yaml");
  ASSERT_TRUE(pad.design.has_value());
  EXPECT_EQ(pad.design->faces.size(), 2U);  // a plane: two faces
  for (const Eigen::Vector3d& p : pad.design->p_I) EXPECT_NEAR(p.z(), -0.06, 1e-9);
  // A LandXML TIN in a local grid: E = x + 1000, N = y + 2000, Z = z + 100.
  const RunnerInputs slope = load_runner_inputs("config/scenarios/design_slope_undulating.yaml");
  ASSERT_TRUE(slope.design.has_value());
  EXPECT_EQ(slope.design->faces.size(), 20U);
  for (const Eigen::Vector3d& p : slope.design->p_I) EXPECT_NEAR(p.z(), 0.02 * (p.x() - 4.0) - 0.03, 1e-9);
  EXPECT_FALSE(load_runner_inputs("config/scenarios/multipass.yaml").design.has_value());
}

TEST(RunnerInputs, ABadDesignNamesTheScenarioTheKeyAndTheValue) {
  const fs::path dir = fs::temp_directory_path() / "dozer_runner_design_test";
  fs::create_directories(dir);
  std::ifstream in("config/scenarios/design_pad_gentle.yaml");
  std::stringstream text;
  text << in.rdbuf();
  std::string base = text.str();
  base = base.substr(0, base.rfind("\ndesign:") + 1);
  auto error = [&](const std::string& design_yaml, const std::string& plane_yaml = {}) {
    if (!plane_yaml.empty()) std::ofstream(dir / "bad_plane.yaml") << plane_yaml;
    const fs::path file = dir / "scenario.yaml";
    std::ofstream(file) << base << design_yaml;
    try {
      load_runner_inputs(file);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  // A missing file: the scenario, the key and the value.
  std::string e = error("design:\n  file: config/designs/no_such_pad.yaml\n");
  EXPECT_NE(e.find("scenario.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("design.file = config/designs/no_such_pad.yaml"), std::string::npos) << e;
  // An extension that is neither LandXML nor a plane: the scenario's line.
  e = error("design:\n  file: pad.txt\n");
  EXPECT_NE(e.find("scenario.yaml:"), std::string::npos) << e;
  EXPECT_NE(e.find("design.file"), std::string::npos) << e;
  EXPECT_NE(e.find("pad.txt"), std::string::npos) << e;
  // A bad value inside the plane file: that file, its key and value, under the scenario's key.
  const std::string plane = "plane:\n  point_I: [0.0, 0.0, 0.0]\n  mainfall: steep\n";
  e = error("design:\n  file: " + (dir / "bad_plane.yaml").string() + "\n", plane);
  EXPECT_NE(e.find("design.file = "), std::string::npos) << e;
  EXPECT_NE(e.find("bad_plane.yaml:3"), std::string::npos) << e;
  EXPECT_NE(e.find("mainfall"), std::string::npos) << e;
  EXPECT_NE(e.find("steep"), std::string::npos) << e;
  // An unknown key under design:.
  e = error("design:\n  file: config/designs/pad_gentle.yaml\n  coordinate: local\n");
  EXPECT_NE(e.find("design.coordinate"), std::string::npos) << e;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dozer::sim
