// Parity of the in-process mapper and dozer-mapping (issue 11, deliverable 6): the same recorded
// input gives the same tiles and the same nominal paths.
//
// 1. Record: the gentle scenario for kRecordS in-process (sim::Runner, LidarMode::kInline, fixed
//    seed), each lidar frame packed as dozer-sim packs it (pack_point_cloud, stamp
//    runner.stamp_ns(t0), no-return beams left out), and a VehicleState from the plant's true
//    state every 10 ms (LOC_OK, a small fixed covariance). Stamps are rebased to the wall clock:
//    RunnerOptions::epoch_ns is "now" once dozer-mapping has started. The service's map clock
//    starts at its start time (MappingPipeline::start), cells keep float seconds since then, and
//    stamps far from it (the runner's default epoch is 2023) would lose their sub-second part.
// 2. Feed: a real dozer-mapping (build/bin, config/mapping.yaml + parity_overlay.yaml, loopback
//    profile, a DDS domain of this process's own) gets the recording through real Fast DDS
//    writers, in stamp order, the states covering a frame before the frame, at most kWindow
//    frames ahead of its frames_integrated counter (its queue holds 32: none is dropped). The
//    service fits a path every 0.25 s of its own wall clock; each NominalPath says which input
//    it was fitted on (header.stamp = newest state, newest_lidar_stamp = newest frame).
// 3. Replay and compare: a MappingPipeline in this process, same config, same messages in the
//    same order, fits a path at each point where the service fitted one (so the clamp to the
//    previous path sees the same previous paths), and every path must agree; after all input,
//    its tiles (take_tiles, the service's encoder options) must agree cell by cell with the last
//    tile per key the service published.
//
// Why not bit-identical: both sides run the same code on the same bytes, but the map clocks
// start at different instants (the service's start, unknown to the test to the nanosecond, and
// the replay's kOrigin). Cell times are float seconds since that origin, so they differ by up to
// one float ulp (≈ 2–4 µs at 16–32 s), and so do forgetting (rate 1e-4 m²/s · 4 µs = 4e-10 m²),
// the Kalman gains after it, and ages. Geometry, filtering and every discrete choice are the
// same. What reaches the wire is quantized (maptile codec: z to 1 mm, variance to 8 codes per
// octave, age to 0.1 s), so a cell's codes are equal unless its value lies within that tiny
// difference of a code boundary: a cell may differ by one code, and only a few may — z and
// variance in ≤ 0.5 % of the observed cells, age in ≤ 1 % (ages sit near code boundaries more
// often: frames are 0.05 s apart, half an age step). Measured: z and variance codes all equal,
// age codes in 2–6 of ≈ 3450 cells. One frame fewer on the replay's side moves z codes in 2.7 %
// of the cells (by up to 3 mm) and variance codes in 3.1 % (by up to 5 codes). Paths are fitted
// in double from the unquantized cells: kPathZTol and kPathSlopeTol bound what the cells' tiny
// differences can do to them (measured 2e-9 m and 6e-9; one frame fewer: 2.6e-4 m, 1.5e-3).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <map>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "dozer/config/config.hpp"
#include "dozer/dds/endpoint.hpp"
#include "dozer/dds/participant.hpp"
#include "dozer/dds/test_support.hpp"
#include "dozer/dds/time.hpp"
#include "dozer/mapping/machine_model.hpp"
#include "dozer/mapping/pipeline.hpp"
#include "dozer/mapping/service_config.hpp"
#include "dozer/maptile/codec.hpp"
#include "dozer/maptile/msg.hpp"
#include "dozer/service/machine.hpp"
#include "dozer/sim/runner.hpp"
#include "dozer/sim/sensors/lidar_msg.hpp"
#include "dozer/spline/msg.hpp"
#include "dozer/spline/piecewise_cubic.hpp"
#include "dozer_itest.hpp"
#include "dozer_msgs/msg/HealthPubSubTypes.h"
#include "dozer_msgs/msg/MapTilePubSubTypes.h"
#include "dozer_msgs/msg/NominalPathPubSubTypes.h"
#include "dozer_msgs/msg/VehicleStatePubSubTypes.h"
#include "sensor_msgs/msg/PointCloud2PubSubTypes.h"

namespace dozer::itest {
namespace {

using namespace std::chrono_literals;
using dds::testing::wait_until;
using dozer_msgs::msg::MapTile;
using dozer_msgs::msg::NominalPath;
using dozer_msgs::msg::VehicleState;
using sensor_msgs::msg::PointCloud2;

constexpr double kRecordS = 8.0;      // [s] of the gentle scenario (parked 1 s, then 0.45 m/s)
constexpr std::uint64_t kSeed = 2;    // the scenario's own seed, fixed here
constexpr double kSigmaPos = 0.01;    // [m] pose covariance of the recorded states, per axis
constexpr double kSigmaAtt = 0.001;   // [rad]
constexpr int kWindow = 8;            // frames sent and not yet integrated, < intake.queue_depth
constexpr double kStateLead = 0.02;   // [s] states sent beyond a frame's end before the frame
constexpr double kStampTol = 1e-6;    // [s] a stamp through double seconds and back (ulp 2.4e-7)
// Tile stamps: origin + float map time on both sides, each within half an ulp (≤ 1.9 µs below
// 32 s) of the newest update's true time.
constexpr double kTileStampTol = 1e-5;  // [s]
// Paths: cells differ by ≪ 1 µm (see the header); a point is a mean of cells, and a cubic
// spline through points moves by at most a small multiple of the points' change (z), over a
// knot spacing of 0.2 m (dz/ds). Both bounds are ≥ 10× that and 100× below the codec's 1 mm.
constexpr double kPathZTol = 1e-5;      // [m]
constexpr double kPathSlopeTol = 1e-4;  // [1]
constexpr double kConfidenceTol = 1e-5;

const std::string kLoopback = source_path("deploy/fastdds/loopback.xml");
const std::string kOverlay = source_path("tests/integration_mapping/parity_overlay.yaml");

double stamp_of(const PointCloud2& m) { return dozer::dds::to_seconds(m.header().stamp()); }
double stamp_of(const VehicleState& m) { return dozer::dds::to_seconds(m.header().stamp()); }

struct Recording {
  std::vector<VehicleState> states;  // every 10 ms
  std::vector<PointCloud2> frames;   // 20 Hz, each covered by states on both sides
};

class LidarTap : public sim::SimSink {
 public:
  explicit LidarTap(std::vector<PointCloud2>& out) : out_(out) { pack_.frame_id = "s"; }
  const sim::Runner* runner = nullptr;
  void on_lidar_frame(const sim::sensors::LidarFrame& f) override {
    out_.emplace_back();
    sim::sensors::pack_point_cloud(f, runner->stamp_ns(f.t0), pack_, out_.back());
  }

 private:
  std::vector<PointCloud2>& out_;
  sim::sensors::PackOptions pack_;  // dozer-sim's: no-return beams left out
};

void set_point(geometry_msgs::msg::Point& p, const Eigen::Vector3d& v) {
  p.x(v.x());
  p.y(v.y());
  p.z(v.z());
}
void set_vector(geometry_msgs::msg::Vector3& p, const Eigen::Vector3d& v) {
  p.x(v.x());
  p.y(v.y());
  p.z(v.z());
}
// Quaternion (x, y, z, w) as in ROS geometry messages.
void set_pose(geometry_msgs::msg::Pose& p, const Eigen::Vector3d& t, const Eigen::Quaterniond& q) {
  set_point(p.position(), t);
  p.orientation().x(q.x());
  p.orientation().y(q.y());
  p.orientation().z(q.z());
  p.orientation().w(q.w());
}

VehicleState state_msg(const sim::PlantState& s, std::int64_t stamp_ns, std::uint64_t seq) {
  VehicleState m;
  m.header().stamp(dds::to_msg(stamp_ns));
  m.header().frame_id("I");
  m.seq(seq);
  set_pose(m.pose_IV(), s.p_IV_I, s.q_IV);
  set_vector(m.v_IV_I(), s.v_IV_I);
  set_vector(m.w_IV_V(), s.w_IV_V);
  set_vector(m.a_IV_V(), s.a_IV_V);
  std::array<double, 36> cov{};
  for (int i = 0; i < 6; ++i) cov[static_cast<std::size_t>(7 * i)] = i < 3 ? kSigmaPos * kSigmaPos : kSigmaAtt * kSigmaAtt;
  m.pose_covariance(cov);
  set_pose(m.pose_IE(), s.p_IE_I, s.q_IE);
  m.speed_V((s.q_IV.conjugate() * s.v_IV_I).x());
  m.gnss_quality(dozer_msgs::msg::VehicleState_Constants::GNSS_RTK_FIXED);
  m.localization_status(dozer_msgs::msg::VehicleState_Constants::LOC_OK);
  return m;
}

// The recording, with plant time 0 at `epoch_ns`. Frames not covered by states on both sides
// (the first, starting before the first state) are left out: both mappers would refuse them.
Recording record(std::int64_t epoch_ns) {
  const sim::RunnerInputs in = sim::load_runner_inputs(source_path("config/scenarios/gentle.yaml"));
  sim::RunnerOptions o;
  o.seed = kSeed;
  o.duration = kRecordS;
  o.epoch_ns = epoch_ns;
  o.lidar = sim::LidarMode::kInline;
  Recording rec;
  std::vector<PointCloud2> frames;
  LidarTap tap(frames);
  sim::Runner runner(in, o, &tap);
  tap.runner = &runner;
  for (long step = 0; !runner.finished(); ++step) {
    runner.step();
    if (step % 2 == 1) {
      rec.states.push_back(state_msg(runner.plant().state(), runner.stamp_ns(runner.time()), rec.states.size() + 1));
    }
  }
  const double first = stamp_of(rec.states.front());
  const double last = stamp_of(rec.states.back());
  for (auto& f : frames) {
    if (stamp_of(f) >= first && stamp_of(f) + mapping::MappingPipeline::kFrameSpan <= last) {
      rec.frames.push_back(std::move(f));
    }
  }
  return rec;
}

std::optional<std::int64_t> counter(const dozer_msgs::msg::Health& h, const std::string& name) {
  for (const auto& c : h.counters()) {
    if (c.name() == name) return c.value();
  }
  return std::nullopt;
}

// The test's side of the DDS domain: writers of dozer-mapping's inputs, readers of its outputs.
struct Link {
  Link()
      : participant(dds::testing::loopback_options("mapper_parity_test", kLoopback)),
        lidar(participant, "rt/dozer/lidar/points", "lidar_points"),
        state(participant, "rt/dozer/state/vehicle", "vehicle_state"),
        tiles(participant, "rt/dozer/map/tiles", "map_tiles"),
        paths(participant, "rt/dozer/reference/nominal_path", "nominal_path"),
        health(participant, "rt/dozer/health", "health") {}

  template <class R>
  static int matched(R& r) {
    eprosima::fastdds::dds::SubscriptionMatchedStatus s;
    r.get().get_subscription_matched_status(s);
    return s.current_count;
  }
  bool all_matched() {
    return lidar.matched() == 1 && state.matched() == 1 && matched(tiles) == 1 && matched(paths) == 1 &&
           matched(health) == 1;
  }
  void drain() {
    MapTile t;
    while (tiles.take(t)) latest_tile[mapping::TileKey{t.tile_ix(), t.tile_iy()}] = t;
    NominalPath p;
    while (paths.take(p)) received_paths.push_back(p);
    dozer_msgs::msg::Health h;
    while (health.take(h)) {
      if (h.service() == "dozer-mapping") last_health = h;
    }
  }
  std::int64_t count(const std::string& name) const {
    return last_health ? counter(*last_health, name).value_or(-1) : -1;
  }

  dds::Participant participant;
  dds::Writer<sensor_msgs::msg::PointCloud2PubSubType> lidar;
  dds::Writer<dozer_msgs::msg::VehicleStatePubSubType> state;
  dds::Reader<dozer_msgs::msg::MapTilePubSubType> tiles;
  dds::Reader<dozer_msgs::msg::NominalPathPubSubType> paths;
  dds::Reader<dozer_msgs::msg::HealthPubSubType> health;
  std::map<mapping::TileKey, MapTile> latest_tile;
  std::vector<NominalPath> received_paths;
  std::optional<dozer_msgs::msg::Health> last_health;
};

struct PathDiff {
  double z = 0.0, slope = 0.0, confidence = 0.0;
  void max_with(const PathDiff& d) {
    z = std::max(z, d.z);
    slope = std::max(slope, d.slope);
    confidence = std::max(confidence, d.confidence);
  }
};

// The service's path `got` against the replay's `want` for the same fit.
PathDiff compare_paths(const NominalPath& got, const NominalPath& want) {
  PathDiff d;
  const std::string what = "path seq " + std::to_string(want.seq());
  EXPECT_EQ(got.seq(), want.seq()) << what;
  EXPECT_EQ(got.valid(), want.valid()) << what;
  EXPECT_EQ(got.invalid_reason(), want.invalid_reason()) << what;
  EXPECT_EQ(got.start_constraint(), want.start_constraint()) << what;
  // From the same state message through the same code: exactly equal.
  EXPECT_EQ(dds::to_ns(got.header().stamp()), dds::to_ns(want.header().stamp())) << what;
  EXPECT_EQ(dds::to_ns(got.newest_lidar_stamp()), dds::to_ns(want.newest_lidar_stamp())) << what;
  EXPECT_EQ(got.start().x(), want.start().x()) << what;
  EXPECT_EQ(got.start().y(), want.start().y()) << what;
  EXPECT_EQ(got.start().z(), want.start().z()) << what;
  EXPECT_EQ(got.heading(), want.heading()) << what;
  // From the map: within the tolerances.
  d.z = std::fabs(got.start_z() - want.start_z());
  d.slope = std::fabs(got.start_dzds() - want.start_dzds());
  d.confidence = std::fabs(static_cast<double>(got.confidence()) - static_cast<double>(want.confidence()));
  EXPECT_LE(d.confidence, kConfidenceTol) << what;
  EXPECT_EQ(got.s_end(), want.s_end()) << what;
  EXPECT_EQ(got.segments().size(), want.segments().size()) << what;
  if (got.segments().size() != want.segments().size()) return d;
  for (std::size_t i = 0; i < got.segments().size(); ++i) {
    EXPECT_EQ(got.segments()[i].s0(), want.segments()[i].s0()) << what << " knot " << i;
  }
  if (!want.valid()) return d;
  spline::PiecewiseCubic a, b;
  EXPECT_TRUE(spline::from_msg(got, a)) << what;
  EXPECT_TRUE(spline::from_msg(want, b)) << what;
  // A cubic on one segment is fixed by z and dz/ds at its two ends: the knots (and the end)
  // bound the whole curve; the midpoints are checked too.
  std::vector<double> s;
  for (std::size_t i = 0; i < want.segments().size(); ++i) {
    const double s0 = want.segments()[i].s0();
    const double s1 = i + 1 < want.segments().size() ? want.segments()[i + 1].s0() : want.s_end();
    s.push_back(s0);
    s.push_back(0.5 * (s0 + s1));
  }
  s.push_back(want.s_end());
  for (double si : s) {
    const spline::Sample va = a.evaluate(si);
    const spline::Sample vb = b.evaluate(si);
    d.z = std::max(d.z, std::fabs(va.z - vb.z));
    d.slope = std::max(d.slope, std::fabs(va.dzds - vb.dzds));
  }
  EXPECT_LE(d.z, kPathZTol) << what;
  EXPECT_LE(d.slope, kPathSlopeTol) << what;
  return d;
}

struct TileDiff {
  std::size_t observed = 0;        // cells observed (on the replay's side)
  std::size_t mask_differs = 0;    // observed on one side only
  std::size_t z_differs = 0, var_differs = 0, age_differs = 0;  // cells whose code differs
  long z_codes = 0, var_codes = 0, age_codes = 0;               // largest code difference
  double z_max = 0.0;              // [m] largest |Δz|
  double var_rel_max = 0.0;        // largest |Δvariance| / variance
};

// Decoded layers of the service's tile `got` against the replay's `want`, cell by cell.
void compare_tiles(const MapTile& got, const MapTile& want, unsigned codes_per_octave, TileDiff& d) {
  const std::string what = "tile " + std::to_string(want.tile_ix()) + "," + std::to_string(want.tile_iy());
  maptile::TileLayers a, b;
  ASSERT_TRUE(maptile::from_msg(got, a)) << what;
  ASSERT_TRUE(maptile::from_msg(want, b)) << what;
  ASSERT_EQ(a.cells(), b.cells()) << what;
  EXPECT_EQ(got.origin_x(), want.origin_x()) << what;
  EXPECT_EQ(got.origin_y(), want.origin_y()) << what;
  EXPECT_EQ(got.resolution(), want.resolution()) << what;
  EXPECT_EQ(got.map_epoch(), want.map_epoch()) << what;
  EXPECT_NEAR(dozer::dds::to_seconds(got.stamp()), dozer::dds::to_seconds(want.stamp()), kTileStampTol) << what;
  for (std::size_t i = 0; i < b.cells(); ++i) {
    const bool ga = !std::isnan(a.z[i]);
    const bool gb = !std::isnan(b.z[i]);
    if (ga != gb) ++d.mask_differs;
    if (!ga || !gb) continue;
    ++d.observed;
    const auto za = static_cast<double>(a.z[i]), zb = static_cast<double>(b.z[i]);
    const auto va = static_cast<double>(a.variance[i]), vb = static_cast<double>(b.variance[i]);
    const long dz = std::labs(std::lround(1000.0 * za) - std::lround(1000.0 * zb));
    const long dv = std::labs(static_cast<long>(maptile::variance_code(va, codes_per_octave)) -
                              static_cast<long>(maptile::variance_code(vb, codes_per_octave)));
    const long da = std::labs(static_cast<long>(maptile::age_code(static_cast<double>(a.age[i]))) -
                              static_cast<long>(maptile::age_code(static_cast<double>(b.age[i]))));
    d.z_differs += dz != 0 ? 1U : 0U;
    d.var_differs += dv != 0 ? 1U : 0U;
    d.age_differs += da != 0 ? 1U : 0U;
    d.z_codes = std::max(d.z_codes, dz);
    d.var_codes = std::max(d.var_codes, dv);
    d.age_codes = std::max(d.age_codes, da);
    d.z_max = std::max(d.z_max, std::fabs(za - zb));
    d.var_rel_max = std::max(d.var_rel_max, std::fabs(va - vb) / vb);
  }
}

TEST(MapperParity, InProcessPipelineAndDozerMappingGiveTheSameTilesAndPaths) {
  auto cfg = config::load_file<mapping::ServiceConfig>(source_path("config/mapping.yaml"),
                                                       config::Overrides{{kOverlay}, {}});
  // The machine description, as dozer-mapping's main() applies it (lidar mount, self filter).
  mapping::apply(service::load_machine(source_path(cfg.machine), cfg.machine_override, source_path("config/mapping.yaml")),
                 cfg.mapping);
  const auto backend = cfg.intake.filter == "fast" ? mapping::FilterBackend::kFast : mapping::FilterBackend::kPcl;
  maptile::EncodeOptions encode;
  encode.var_codes_per_octave = static_cast<std::uint8_t>(cfg.publish.variance_codes_per_octave);

  // The replay's map clock starts just before the service's (which starts at its own start).
  const double origin = static_cast<double>(dds::now_ns()) * 1e-9;
  Process service("dozer-mapping",
                  {binary("dozer-mapping"), "--config", source_path("config/mapping.yaml"), "--overlay", kOverlay,
                   "--profile-file", kLoopback, "--domain", std::to_string(dds::testing::test_domain())},
                  [] {
                    SpawnOptions o;
                    o.env = minimal_environment();
                    o.working_directory = DOZER_SOURCE_DIR;
                    return o;
                  }());
  ASSERT_TRUE(service.wait_for_line(std::regex("started"), 10000ms));

  const auto t_record = Clock::now();
  const Recording rec = record(dds::now_ns());
  const std::size_t n_frames = rec.frames.size();
  const std::size_t n_states = rec.states.size();
  std::cout << "recorded " << n_frames << " frames, " << n_states << " states in "
            << seconds(Clock::now() - t_record) << " s\n";
  ASSERT_GT(n_frames, 100U);

  Link link;
  ASSERT_TRUE(wait_until(
      [&] {
        link.drain();
        return link.all_matched() && link.last_health.has_value();
      },
      10000ms))
      << "dozer-mapping not matched on the loopback profile";

  // Feed, paced on the service's frames_integrated. As on the machine, vehicle states come first:
  // the service holds states and no frame for 3 path periods, and no fit may count (the first
  // published path is seq 1, as in-process, where the loop fits only once a frame is in).
  const auto t_feed = Clock::now();
  std::size_t si = 0;
  {
    const double end = stamp_of(rec.frames.front()) + mapping::MappingPipeline::kFrameSpan + kStateLead;
    for (; si < n_states && stamp_of(rec.states[si]) <= end; ++si) ASSERT_TRUE(link.state.write(rec.states[si]));
    ASSERT_TRUE(wait_until(
        [&] {
          link.drain();
          return link.count("states_in") == static_cast<std::int64_t>(si);
        },
        10000ms));
    std::this_thread::sleep_for(std::chrono::duration<double>(3.0 * cfg.mapping.path.period));
  }
  for (std::size_t f = 0; f < n_frames; ++f) {
    const double end = stamp_of(rec.frames[f]) + mapping::MappingPipeline::kFrameSpan + kStateLead;
    for (; si < n_states && stamp_of(rec.states[si]) <= end; ++si) ASSERT_TRUE(link.state.write(rec.states[si]));
    ASSERT_TRUE(wait_until(
        [&] {
          link.drain();
          return link.count("frames_integrated") + kWindow > static_cast<std::int64_t>(f);
        },
        20000ms))
        << "dozer-mapping integrated " << link.count("frames_integrated") << " frames of " << f << " sent";
    ASSERT_TRUE(link.lidar.write(rec.frames[f]));
    // The lidar reader keeps 5 frames (best effort): one every 20 ms leaves its wait-set thread
    // the time to take each into the service's queue.
    std::this_thread::sleep_for(20ms);
  }
  for (; si < n_states; ++si) ASSERT_TRUE(link.state.write(rec.states[si]));
  const double last_state = stamp_of(rec.states.back());
  const double last_frame = stamp_of(rec.frames.back());
  // All input integrated, and two fits on the final state (the second with the first as its
  // previous path).
  auto fits_on_final = [&] {
    return std::count_if(link.received_paths.begin(), link.received_paths.end(), [&](const NominalPath& p) {
      return std::fabs(dozer::dds::to_seconds(p.header().stamp()) - last_state) < kStampTol &&
             std::fabs(dozer::dds::to_seconds(p.newest_lidar_stamp()) - last_frame) < kStampTol;
    });
  };
  ASSERT_TRUE(wait_until(
      [&] {
        link.drain();
        return link.count("frames_integrated") == static_cast<std::int64_t>(n_frames) &&
               link.count("states_in") == static_cast<std::int64_t>(n_states) && fits_on_final() >= 2;
      },
      20000ms))
      << "frames_in " << link.count("frames_in") << ", integrated " << link.count("frames_integrated") << " of "
      << n_frames << ", states_in " << link.count("states_in") << " of " << n_states << ", " << fits_on_final()
      << " paths on the final state";
  std::cout << "fed in " << seconds(Clock::now() - t_feed) << " s\n";
  EXPECT_EQ(link.count("frames_in"), static_cast<std::int64_t>(n_frames));
  EXPECT_EQ(link.count("frames_dropped"), 0);
  EXPECT_EQ(link.count("frames_refused"), 0);
  EXPECT_EQ(link.count("rejected_no_pose"), 0);
  EXPECT_EQ(link.count("tiles_write_failed"), 0);
  const std::vector<NominalPath> paths = link.received_paths;  // the fits to replay, in order

  // Replay: the same messages into a MappingPipeline, a fit wherever the service fitted.
  mapping::MappingPipeline replay(cfg.mapping, backend, nullptr);
  replay.start(origin);
  std::size_t ri = 0, rf = 0;
  auto add_states_to = [&](double t) {
    for (; ri < n_states && stamp_of(rec.states[ri]) <= t + kStampTol; ++ri) {
      replay.add_state(mapping::from_msg(rec.states[ri]));
    }
  };
  PathDiff path_max;
  int valid_paths = 0, clamped_paths = 0;
  NominalPath want;
  for (std::size_t k = 0; k < paths.size(); ++k) {
    const NominalPath& got = paths[k];
    ASSERT_EQ(got.seq(), k + 1) << "a path was not received, or a fit that was not published took a sequence number";
    const double t_state = dozer::dds::to_seconds(got.header().stamp());
    const double t_frame = dozer::dds::to_seconds(got.newest_lidar_stamp());
    for (; rf < n_frames && stamp_of(rec.frames[rf]) <= t_frame + kStampTol; ++rf) {
      add_states_to(std::min(t_state, stamp_of(rec.frames[rf]) + mapping::MappingPipeline::kFrameSpan + kStateLead));
      ASSERT_TRUE(replay.covers(stamp_of(rec.frames[rf]))) << "frame " << rf;
      ASSERT_EQ(replay.integrate(rec.frames[rf]), "") << "frame " << rf;
    }
    add_states_to(t_state);
    ASSERT_TRUE(replay.history().newest_t().has_value());
    ASSERT_NEAR(*replay.history().newest_t(), t_state, kStampTol) << "path " << got.seq() << ": no such state";
    const mapping::NominalPath* p = replay.fit_path();
    ASSERT_NE(p, nullptr);
    replay.to_msg(*p, want);
    path_max.max_with(compare_paths(got, want));
    valid_paths += want.valid() ? 1 : 0;
    clamped_paths +=
        want.valid() && want.start_constraint() == dozer_msgs::msg::NominalPath_Constants::START_CLAMPED ? 1 : 0;
  }
  ASSERT_EQ(rf, n_frames);
  ASSERT_EQ(ri, n_states);
  EXPECT_EQ(replay.counters().frames, n_frames);
  std::cout << paths.size() << " paths compared (" << valid_paths << " valid, " << clamped_paths
            << " clamped): max |Δz_G| " << path_max.z << " m, |Δdz/ds| " << path_max.slope << ", |Δconfidence| "
            << path_max.confidence << "\n";
  EXPECT_GT(valid_paths, 0) << "no valid path: the comparison of curves is empty";

  // Tiles: the replay's after all input against the service's last per key, once the service's
  // carry the newest update the replay has (its final version: nothing changes after the input).
  std::vector<MapTile> mine;
  replay.take_tiles(mine, encode);
  ASSERT_FALSE(mine.empty());
  wait_until(
      [&] {
        link.drain();
        return std::all_of(mine.begin(), mine.end(), [&](const MapTile& m) {
          const auto it = link.latest_tile.find(mapping::TileKey{m.tile_ix(), m.tile_iy()});
          return it != link.latest_tile.end() &&
                 std::fabs(dozer::dds::to_seconds(it->second.stamp()) - dozer::dds::to_seconds(m.stamp())) < 1e-3;
        });
      },
      10000ms);
  EXPECT_EQ(link.latest_tile.size(), mine.size()) << "the same set of tiles";
  TileDiff d;
  for (const MapTile& m : mine) {
    const auto it = link.latest_tile.find(mapping::TileKey{m.tile_ix(), m.tile_iy()});
    if (it == link.latest_tile.end()) {
      ADD_FAILURE() << "tile " << m.tile_ix() << "," << m.tile_iy() << " not published by dozer-mapping";
      continue;
    }
    compare_tiles(it->second, m, encode.var_codes_per_octave, d);
  }
  std::cout << mine.size() << " tiles, " << d.observed << " observed cells: mask differs in " << d.mask_differs
            << "; codes differ: z " << d.z_differs << " (max " << d.z_codes << ", |Δz| " << d.z_max << " m), variance "
            << d.var_differs << " (max " << d.var_codes << ", rel " << d.var_rel_max << "), age " << d.age_differs
            << " (max " << d.age_codes << ")\n";
  ASSERT_GT(d.observed, 1000U);
  EXPECT_EQ(d.mask_differs, 0U);
  EXPECT_LE(d.z_codes, 1);
  EXPECT_LE(d.var_codes, 1);
  EXPECT_LE(d.age_codes, 1);
  EXPECT_LE(d.z_differs, d.observed / 200);
  EXPECT_LE(d.var_differs, d.observed / 200);
  EXPECT_LE(d.age_differs, d.observed / 100);

  const auto end = service.stop(3000ms);
  EXPECT_TRUE(end.exited && end.exit_code == 0) << end.describe();
}

}  // namespace
}  // namespace dozer::itest
