// fault_forge_map: a second DDS participant, built against dozer's generated types and profiles,
// that forges MapTile / NominalPath samples (issue 12, "Forged tiles" / "Forged paths") while
// dozer-control runs engaged against dozer-sim and dozer-mapping publishes the genuine map. It
// also watches what dozer-control does about it and prints one line
//   RESULT {"case": ..., "detected": ..., ...}
// for tests/faults/forge_map_test.cpp to assert on.
//
//   fault_forge_map CASE [--window S]
//
// CASE (what is published, from the moment of injection t0):
//   tile_oversize    one tile declaring 1024×1024 cells (a few hundred bytes of data)
//   tile_nan_res     a tile of the right cells with resolution NaN
//   tile_nan_origin  a tile of the right cells with origin_x NaN
//   tile_epoch_max   a tile with map_epoch UINT32_MAX, then (after 2 s) the newest genuine path
//                    0.5 m below ground at 5 Hz: genuine tiles must still be mirrored and the
//                    path rejected by the map check
//   path_future      the newest genuine path stamped a year ahead, at 5 Hz
//   path_huge        the newest genuine path with g1 = 50, g2 = 1e4, g3 = 1e6, at 5 Hz
//   path_1e300       the newest genuine path with g2 = 1e300 in its first segment, at 5 Hz
//   path_s_range     a path over s ∈ [−1e12, 1e12] (two segments), at 5 Hz
//   path_knots       a path of 256 segments 1 mm apart and one of 8 segments over 5 km, at 5 Hz
//   map_takeover     nothing forged: dozer-mapping was just killed and restarted; waits (the
//                    window) until dozer-control's Health shows a new mapping writer pinned
//                    (map_writer_changes grows): "detected" is the takeover
//   tile_flood       200 tiles declaring 1024×1024 cells around the machine, then 0.2 s later a
//                    disengage (OperatorCommand engage = false, a fresh seq and stamp) at 10 Hz:
//                    the time until ControlStatus leaves AUTO is the disengage latency
//
// Observed over the window (default 4 s after t0): dozer-control's Health (its rejection
// counters, the gaps between samples), ControlStatus (mode, edge elevation, valve command, z_G).
// Waits are bounded: the tool always ends (exit 0 after printing RESULT; 2 = bad arguments;
// 3 = dozer-control never showed AUTO or its Health before the injection).
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "dozer/dds/endpoint.hpp"
#include "dozer/dds/participant.hpp"
#include "dozer/dds/time.hpp"
#include "dozer/maptile/msg.hpp"
#include "dozer_msgs/msg/ControlStatusPubSubTypes.h"
#include "dozer_msgs/msg/HealthPubSubTypes.h"
#include "dozer_msgs/msg/MapTilePubSubTypes.h"
#include "dozer_msgs/msg/NominalPathPubSubTypes.h"
#include "dozer_msgs/msg/OperatorCommandPubSubTypes.h"
#include "dozer_msgs/msg/VehicleStatePubSubTypes.h"

namespace {

namespace msg = dozer_msgs::msg;
using Clock = std::chrono::steady_clock;

constexpr int kCells = 64;           // the mapping's tile geometry (config/control.yaml)
constexpr float kResolution = 0.2F;  // [m/cell]
constexpr double kTileSide = kCells * static_cast<double>(kResolution);

double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::int64_t counter(const msg::Health& h, const std::string& name);

// Refusals of the kind `prefix` ("tiles_rejected" / "paths_rejected") in dozer-control's Health:
// the total counter, or (a build without it) the map check's path counter.
std::int64_t counter_sum(const msg::Health& h, const std::string& prefix) {
  const std::int64_t total = counter(h, prefix);
  if (total >= 0) return total;
  return std::max<std::int64_t>(0, counter(h, prefix + "_by_map"));
}

// The counters starting with `prefix` that grew from `before` to `after`: "name +n, ...".
std::string grown(const msg::Health& before, const msg::Health& after, const std::string& prefix) {
  std::string out;
  for (const auto& c : after.counters()) {
    const std::string name = c.name().to_string();
    if (name.rfind(prefix, 0) != 0 || name == prefix) continue;
    const std::int64_t b = std::max<std::int64_t>(0, counter(before, name));
    if (c.value() > b)
      out += (out.empty() ? "" : ", ") + name + " +" + std::to_string(c.value() - b);
  }
  return out;
}

std::int64_t counter(const msg::Health& h, const std::string& name) {
  for (const auto& c : h.counters()) {
    if (c.name().to_string() == name) return c.value();
  }
  return -1;
}

bool is_auto(std::uint8_t mode) {
  return mode == 2 || mode == 3;
}

// A tile message; `cells` declared and encoded, one observed cell at z.
msg::MapTile make_tile(
    std::int32_t ix, std::int32_t iy, std::uint16_t cells, std::uint32_t epoch, float z) {
  dozer::maptile::TileLayers l;
  l.resize(cells, cells);
  l.z[0] = z;
  l.variance[0] = 1e-4F;
  l.age[0] = 0.0F;
  dozer::maptile::TilePlacement where;
  where.tile_ix = ix;
  where.tile_iy = iy;
  where.origin_x = ix * kTileSide;
  where.origin_y = iy * kTileSide;
  where.resolution = kResolution;
  msg::MapTile m;
  const auto r = dozer::maptile::to_msg(l, where, m);
  if (!r) std::fprintf(stderr, "encode failed: %s\n", r.detail.c_str());
  m.map_epoch(epoch);
  m.revision(1);
  m.stamp(dozer::dds::to_msg(dozer::dds::now_ns()));
  return m;
}

void set_segments(msg::NominalPath& p, const std::vector<msg::PathSegment>& segs, double s_end) {
  p.segments(segs);
  p.s_end(s_end);
}

msg::PathSegment seg(double s0, double g0, double g1 = 0.0, double g2 = 0.0, double g3 = 0.0) {
  msg::PathSegment s;
  s.s0(s0);
  s.g0(g0);
  s.g1(g1);
  s.g2(g2);
  s.g3(g3);
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  if (argc < 2) {
    std::fprintf(stderr, "usage: fault_forge_map CASE [--window S]\n");
    return 2;
  }
  const std::string kase = argv[1];
  double window = 4.0;
  for (int i = 2; i + 1 < argc; i += 2) {
    if (std::strcmp(argv[i], "--window") == 0) window = std::stod(argv[i + 1]);
  }
  static const char* kCases[] = {"tile_oversize",  "tile_nan_res", "tile_nan_origin",
                                 "tile_epoch_max", "path_future",  "path_huge",
                                 "path_1e300",     "path_s_range", "path_knots",
                                 "tile_flood",     "map_takeover"};
  bool known = false;
  for (const char* c : kCases) known = known || kase == c;
  if (!known) {
    std::fprintf(stderr, "unknown case %s\n", kase.c_str());
    return 2;
  }
  const bool tile_case =
      kase.rfind("tile_", 0) == 0 && kase != "tile_epoch_max";  // map_takeover: below

  dozer::dds::ParticipantOptions po;
  po.name = "fault_forge_map";
  dozer::dds::Participant participant(po);
  dozer::dds::Writer<msg::MapTilePubSubType> tiles(participant, "rt/dozer/map/tiles", "map_tiles");
  dozer::dds::Writer<msg::NominalPathPubSubType> paths(
      participant, "rt/dozer/reference/nominal_path", "nominal_path");
  dozer::dds::Writer<msg::OperatorCommandPubSubType> op(participant, "rt/dozer/operator/command",
                                                        "operator_command");
  dozer::dds::Reader<msg::HealthPubSubType> health(participant, "rt/dozer/health", "health");
  dozer::dds::Reader<msg::ControlStatusPubSubType> status(participant, "rt/dozer/control/status",
                                                          "control_status");
  dozer::dds::Reader<msg::VehicleStatePubSubType> vehicle(participant, "rt/dozer/state/vehicle",
                                                          "vehicle_state");
  dozer::dds::Reader<msg::NominalPathPubSubType> genuine(
      participant, "rt/dozer/reference/nominal_path", "nominal_path");

  // State seen so far (polled every 2 ms).
  std::optional<msg::Health> last_health;
  Clock::time_point last_health_t{};
  std::optional<msg::ControlStatus> last_status;
  std::optional<msg::NominalPath> last_path;  // newest genuine path (not ours)
  double x = 0.0, y = 0.0;
  bool have_pose = false;
  double max_health_gap = 0.0;  // [s] during the window
  bool in_window = false;
  auto poll = [&] {
    msg::Health h;
    while (health.take(h)) {
      if (h.service().to_string() != "dozer-control") continue;
      const auto now = Clock::now();
      if (in_window && last_health) {
        max_health_gap =
            std::max(max_health_gap, std::chrono::duration<double>(now - last_health_t).count());
      }
      last_health = h;
      last_health_t = now;
    }
    msg::ControlStatus s;
    while (status.take(s)) last_status = s;
    msg::VehicleState v;
    while (vehicle.take(v)) {
      x = v.pose_IV().position().x();
      y = v.pose_IV().position().y();
      have_pose = true;
    }
    msg::NominalPath p;
    while (genuine.take(p)) {
      if (p.valid() && p.header().frame_id() != "forged") last_path = p;
    }
  };

  // Before the injection: control in AUTO, its Health, the pose, a genuine path (path cases).
  const bool needs_path = kase.rfind("path_", 0) == 0 || kase == "tile_epoch_max";
  const auto wait0 = Clock::now();
  while (since(wait0) < 30.0) {
    poll();
    const bool ready = last_status && is_auto(last_status->mode()) && last_health && have_pose &&
                       (!needs_path || last_path) && tiles.matched() > 0;
    if (ready) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (!(last_status && is_auto(last_status->mode()) && last_health && have_pose &&
        (!needs_path || last_path))) {
    std::printf("NOTREADY auto=%d health=%d pose=%d path=%d\n",
                last_status ? static_cast<int>(last_status->mode()) : -1, last_health ? 1 : 0,
                have_pose ? 1 : 0, last_path ? 1 : 0);
    return 3;
  }
  const bool takeover = kase == "map_takeover";
  const std::string prefix = takeover    ? "map_writer_changes"
                             : tile_case ? "tiles_rejected"
                                         : "paths_rejected";
  const msg::Health health0 = *last_health;
  const std::int64_t deferred0 = counter(*last_health, "tile_wakes_deferred");
  const std::int64_t rejected0 = counter_sum(*last_health, prefix);
  const std::int64_t mirrored0 = counter(*last_health, "map_tiles_mirrored");
  const std::int64_t tiles_rej0 = counter_sum(*last_health, "tiles_rejected");
  const double z_edge0 = last_status->z_edge();
  const double z_G0 = last_status->z_G();
  const std::int32_t kx = static_cast<std::int32_t>(std::floor(x / kTileSide));
  const std::int32_t ky = static_cast<std::int32_t>(std::floor(y / kTileSide));

  // The forged path of a path case, from the newest genuine one.
  auto forged_path = [&]() {
    msg::NominalPath p = *last_path;
    p.header().frame_id("forged");
    p.seq(p.seq() + 1000000);
    p.header().stamp(dozer::dds::to_msg(dozer::dds::now_ns()));
    auto segs = p.segments();
    if (kase == "tile_epoch_max") {
      for (auto& s : segs) s.g0(s.g0() - 0.5);
      p.segments(segs);
    } else if (kase == "path_future") {
      p.header().stamp(dozer::dds::to_msg(dozer::dds::now_ns() + 365LL * 86400 * 1'000'000'000));
    } else if (kase == "path_huge") {
      for (auto& s : segs) {
        s.g1(50.0);
        s.g2(1e4);
        s.g3(1e6);
      }
      p.segments(segs);
    } else if (kase == "path_1e300") {
      segs[0].g2(1e300);
      p.segments(segs);
    } else if (kase == "path_s_range") {
      const double z = segs.empty() ? 0.0 : segs[0].g0();
      set_segments(p, {seg(-1e12, z), seg(0.0, z)}, 1e12);
    }
    return p;
  };
  int knots_variant = 0;
  auto forged_knots = [&]() {
    msg::NominalPath p = forged_path();
    const double z = p.segments().empty() ? 0.0 : p.segments()[0].g0();
    std::vector<msg::PathSegment> segs;
    if (knots_variant++ % 2 == 0) {
      for (int k = 0; k < 256; ++k) segs.push_back(seg(k * 1e-3, z));
      set_segments(p, segs, 256e-3);
    } else {
      for (int k = 0; k < 8; ++k) segs.push_back(seg(k * 625.0, z));
      set_segments(p, segs, 5000.0);
    }
    return p;
  };

  const msg::MapTile flood_tile =
      kase == "tile_flood" ? make_tile(kx, ky, 1024, 1, 0.0F) : msg::MapTile{};

  // Injection.
  const auto t0 = Clock::now();
  in_window = true;
  last_health_t = t0;  // a gap counts from the injection on
  if (kase == "tile_oversize") {
    tiles.write(make_tile(kx, ky, 1024, 1, 0.0F));
  } else if (kase == "tile_nan_res" || kase == "tile_nan_origin") {
    msg::MapTile m = make_tile(kx, ky, kCells, 1, 0.0F);
    if (kase == "tile_nan_res") {
      m.resolution(std::numeric_limits<float>::quiet_NaN());
    } else {
      m.origin_x(std::numeric_limits<double>::quiet_NaN());
    }
    tiles.write(m);
  } else if (kase == "tile_epoch_max") {
    tiles.write(make_tile(kx + 1, ky, kCells, std::numeric_limits<std::uint32_t>::max(), 0.0F));
  } else if (kase == "tile_flood") {
    // One 1024×1024 tile encoded once (≈ 90 ms), written under 200 keys around the machine.
    msg::MapTile m = flood_tile;
    int n = 0;
    for (int dx = -7; dx <= 7 && n < 200; ++dx) {
      for (int dy = -7; dy <= 7 && n < 200; ++dy, ++n) {
        m.tile_ix(kx + dx);
        m.tile_iy(ky + dy);
        m.origin_x((kx + dx) * kTileSide);
        m.origin_y((ky + dy) * kTileSide);
        tiles.write(m);
      }
    }
  }
  const double t_written = since(t0);

  // The window: forged paths at 5 Hz, a disengage at 10 Hz (flood), observation.
  double t_detect = std::nan(""), t_left_auto = std::nan(""), t_disengage = std::nan("");
  double dz_edge_max = 0.0, dz_G_max = 0.0, zero_valve_auto = 0.0, zero_since = -1.0;
  bool nonfinite = false, faulted = false, left_auto = false,
       path_phase = kase.rfind("path_", 0) == 0;
  std::uint8_t mode_end = last_status->mode();
  std::uint64_t op_seq = 1000000;
  std::int64_t rejected_end = rejected0, mirrored_end = mirrored0, genuine_rej = 0;
  double next_path = 0.0, next_op = 0.2;
  std::uint64_t status_cycle = last_status->cycle();
  const double total = kase == "tile_epoch_max" ? window + 2.0 : window;
  while (since(t0) < total) {
    const double t = since(t0);
    if (kase == "tile_epoch_max" && !path_phase && t >= 2.0) {
      path_phase = true;
      // Genuine tiles still arrive and are mirrored; the forged epoch changed nothing.
      if (last_health) {
        mirrored_end = counter(*last_health, "map_tiles_mirrored");
        genuine_rej = counter_sum(*last_health, "tiles_rejected") - tiles_rej0;
      }
    }
    if (path_phase && t >= next_path) {
      paths.write(kase == "path_knots" ? forged_knots() : forged_path());
      next_path = t + 0.2;
    }
    if (kase == "tile_flood" && t >= next_op) {
      msg::OperatorCommand c;
      c.stamp(dozer::dds::to_msg(dozer::dds::now_ns()));
      c.seq(++op_seq);
      c.engage(false);
      c.target_c_Ld(0.55F);
      c.feedforward(true);
      op.write(c);
      if (std::isnan(t_disengage)) t_disengage = t;
      next_op = t + 0.1;
    }
    poll();
    if (last_health) {
      const std::int64_t r = counter_sum(*last_health, prefix);
      if (r > rejected0 && std::isnan(t_detect)) t_detect = since(t0);
      rejected_end = r;
      if (takeover && !std::isnan(t_detect)) break;  // done: the new writer is pinned
    }
    if (last_status && last_status->cycle() != status_cycle) {
      status_cycle = last_status->cycle();
      const auto& s = *last_status;
      mode_end = s.mode();
      if (!std::isfinite(s.z_G()) || !std::isfinite(s.z_d()) || !std::isfinite(s.valve_command()))
        nonfinite = true;
      if (s.mode() == 4) faulted = true;
      if (!is_auto(s.mode()) && !left_auto) {
        left_auto = true;
        t_left_auto = since(t0);
      }
      if (is_auto(s.mode())) {
        dz_edge_max = std::max(dz_edge_max, std::abs(s.z_edge() - z_edge0));
        if (s.feedforward_active()) dz_G_max = std::max(dz_G_max, std::abs(s.z_G() - z_G0));
        if (s.valve_command() == 0.0F) {
          if (zero_since < 0.0) zero_since = since(t0);
          zero_valve_auto = std::max(zero_valve_auto, since(t0) - zero_since);
        } else {
          zero_since = -1.0;
        }
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  const double health_age = std::chrono::duration<double>(Clock::now() - last_health_t).count();
  max_health_gap = std::max(max_health_gap, health_age);
  if (kase != "tile_epoch_max" && last_health)
    mirrored_end = counter(*last_health, "map_tiles_mirrored");

  std::printf(
      "RESULT {\"case\": \"%s\", \"detected\": %s, \"t_detect_ms\": %.1f, \"rejected\": %lld, "
      "\"t_written_ms\": %.1f, \"left_auto\": %s, \"t_left_auto_ms\": %.1f, \"t_disengage_ms\": "
      "%.1f, "
      "\"faulted\": %s, \"mode_end\": %d, \"dz_edge_max\": %.4f, \"dz_G_max\": %.4f, "
      "\"zero_valve_auto_s\": %.3f, \"nonfinite\": %s, \"health_gap_s\": %.3f, "
      "\"mirrored_before\": %lld, "
      "\"mirrored_after\": %lld, \"genuine_tiles_rejected\": %lld, \"reasons\": \"%s\", "
      "\"wakes_deferred\": %lld}\n",
      kase.c_str(), std::isnan(t_detect) ? "false" : "true",
      std::isnan(t_detect) ? -1.0 : t_detect * 1e3,
      static_cast<long long>(rejected_end - rejected0), t_written * 1e3,
      left_auto ? "true" : "false", std::isnan(t_left_auto) ? -1.0 : t_left_auto * 1e3,
      std::isnan(t_disengage) ? -1.0 : t_disengage * 1e3, faulted ? "true" : "false",
      static_cast<int>(mode_end), dz_edge_max, dz_G_max, zero_valve_auto,
      nonfinite ? "true" : "false", max_health_gap, static_cast<long long>(mirrored0),
      static_cast<long long>(mirrored_end), static_cast<long long>(genuine_rej),
      last_health ? (grown(health0, *last_health, "tiles_rejected") + "; " +
                     grown(health0, *last_health, "paths_rejected"))
                        .c_str()
                  : "",
      static_cast<long long>(last_health ? counter(*last_health, "tile_wakes_deferred") - deferred0
                                         : 0));
  return 0;
}
