// The DDS side of dozer-control's inputs, without DDS endpoints: map tiles into the mirror,
// nominal paths bounded and checked against it (map_mirror.hpp). Operator commands have their own
// intake and thread (control_intake::OperatorGate).
// dozer-control's wait-set thread calls it with the samples its readers take (and the writer
// each came from: SampleInfo's publication handle); the in-process closed loop calls it with the
// messages dozer-mapping's pipeline produces (one writer), so both check every tile and path the
// same way. Not real-time: it decodes and allocates (never call it on the 5 ms thread). Frames
// and units: tiles and paths in I [m], stamps Unix [ns] (`now_ns` on the same clock), fit times
// on the loop's clock [s]. Bad input is refused and counted, never thrown (only allocation
// failure throws).
//
// The mapping peer (docs/control.md "Map mirror"): the first writer whose tile passes the
// mirror's checks is pinned. Tiles from another writer are refused while the pinned one is
// alive (`writer_alive`, from the reader's matched-publication events); once it is not (a
// restarted dozer-mapping: the old writer's liveliness lost), the next writer with a good tile
// takes over. A different map_epoch from the pinned writer resets the mirror (any direction: a
// restarted mapping may count from 1 again). Paths must come from the pinned writer's
// participant (same GUID prefix) once a writer is pinned.
#pragma once

#include <array>
#include <cstdint>
#include <functional>

#include "dozer/control_intake/node.hpp"
#include "dozer/control_rt/map_mirror.hpp"
#include "dozer_msgs/msg/MapTile.h"
#include "dozer_msgs/msg/NominalPath.h"

namespace dozer::control_rt {

// A DDS writer's GUID (prefix: 12 bytes of the participant, then 4 of the entity), as
// SampleInfo::publication_handle carries it.
struct WriterId {
  std::array<std::uint8_t, 16> guid{};
  bool operator==(const WriterId&) const = default;
  bool same_participant(const WriterId& o) const {
    return std::equal(guid.begin(), guid.begin() + 12, o.guid.begin());
  }
};

struct DdsIntakeCounters {
  std::uint64_t tiles_received = 0;  // MapTile samples taken
  std::uint64_t tiles_rejected = 0;  // refused, any reason (the sum of the next six)
  std::uint64_t tiles_rejected_geometry = 0, tiles_rejected_far = 0, tiles_rejected_stamp = 0,
                tiles_rejected_writer = 0, tiles_rejected_full = 0, tiles_rejected_decode = 0;
  std::uint64_t map_writer_changes = 0;   // pinned writer taken over (the first pin included)
  std::uint64_t map_epoch_resets = 0;     // mirror reset by a new epoch from the pinned writer
  std::uint64_t tile_wakes_deferred = 0;  // wake-ups that left tiles for the next (budget)
  std::uint64_t paths = 0;                // NominalPath samples taken
  std::uint64_t paths_rejected = 0;       // refused, any reason (the sum of the next six)
  std::uint64_t paths_rejected_stamp = 0, paths_rejected_shape = 0, paths_rejected_values = 0,
                paths_rejected_far = 0, paths_rejected_writer = 0;
  std::uint64_t paths_rejected_by_map = 0;  // failed the map check
  std::uint64_t paths_repeated = 0;         // repeats of the last path taken (t_fit kept)
};

// What on_path decided: the buffer for the loop (nullptr: nothing — the loop keeps its last
// good path until it ages out) and why.
struct PathResult {
  const PathBuffer* path = nullptr;
  PathVerdict verdict;
  PathCheck check;
};

class DdsIntake {
 public:
  explicit DdsIntake(const MapCheckParams& map_check) : mirror_(map_check) {}

  // Tells whether a writer is still matched and alive (default: always).
  void set_writer_alive(std::function<bool(const WriterId&)> alive) { alive_ = std::move(alive); }
  // The machine's position (x, y) [m] in I, once localization knows it.
  void set_machine(double x, double y) { mirror_.set_machine(x, y); }

  // A tile from `writer` into the mirror; the verdict (a refused tile leaves the mirror as it was).
  TileVerdict on_tile(const dozer_msgs::msg::MapTile& msg,
                      std::int64_t now_ns,
                      const WriterId& writer = {});
  // A path as the loop takes it: bounded (PathLimits), converted, fit time `t_fit` [s] on the
  // loop's clock, checked against the mirror. A path that fails the bounds or comes from
  // another participant gives no buffer; one the map check rejects gives a buffer marked
  // rejected when it comes from the mapping peer (the loop drops the feedforward, and says so),
  // none otherwise. The buffer is valid until the next call. A path that repeats the last one
  // taken (the same header stamp, start, heading and segments: the mapping's confirmation of
  // the path in use, docs/mapping.md "Confirmed paths") keeps that path's t_fit, so the blade
  // law sees the same path (no handover) while its lidar stamp moves on.
  PathResult on_path(const dozer_msgs::msg::NominalPath& msg,
                     double t_fit,
                     std::int64_t now_ns,
                     const WriterId& writer = {});
  // The caller stopped taking tiles at its per-wake-up budget (counted).
  void note_tiles_deferred() { ++counters_.tile_wakes_deferred; }
  // Drops mirrored tiles far from the machine at (x, y) [m] in I.
  void evict_far(double x, double y) { mirror_.evict_far(x, y); }

  // Whether `writer` belongs to the mapping participant: the pinned tile writer's participant,
  // or anyone while none is pinned or it is gone (the rule for paths and designs).
  bool from_mapping(const WriterId& writer) const;

  const MapMirror& mirror() const { return mirror_; }
  const DdsIntakeCounters& counters() const { return counters_; }
  bool writer_pinned() const { return pinned_; }

 private:
  void count(TileReject r);
  void count(PathReject r);

  MapMirror mirror_;
  PathBuffer path_;
  // The last valid path given to the loop and its header stamp [ns, Unix] (a repeat of it keeps
  // its t_fit).
  PathBuffer last_;
  std::int64_t last_stamp_ns_ = 0;
  DdsIntakeCounters counters_;
  std::function<bool(const WriterId&)> alive_;
  bool pinned_ = false;
  WriterId writer_;
};

}  // namespace dozer::control_rt
