#include "dozer/control_rt/reference_readers.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "dozer/dds/time.hpp"
#include "dozer/log/rate_limit.hpp"
#include "dozer/rt/periodic.hpp"

namespace dozer::control_rt {

namespace {

using eprosima::fastdds::dds::SampleInfo;
using eprosima::fastdds::dds::StatusMask;

}  // namespace

ReferenceReaders::ReferenceReaders(dds::Participant& participant,
                                   const MapCheckParams& map_check,
                                   dds::WaitLoop& loop,
                                   RtLoop::PathQueue& paths,
                                   const StatusPublisher& publisher)
    : map_check_(map_check),
      paths_(paths),
      publisher_(publisher),
      intake_(map_check),
      path_reader_(participant, "rt/dozer/reference/nominal_path", "nominal_path"),
      tile_reader_(participant, "rt/dozer/map/tiles", "map_tiles", &tile_writers_,
                   StatusMask::subscription_matched()) {
  loop.add(path_reader_.condition(StatusMask::data_available()), [this] { on_path(); });
  loop.add(tile_reader_.condition(StatusMask::data_available()), [this] { on_tile(); });
  loop.add(more_tiles_, [this] { on_tile(); });
  // The mapping writer's liveliness (DdsIntake pins one writer of tiles): matched-publication
  // events (tile_writers_, attached when the reader was created) read on the wait-set thread.
  intake_.set_writer_alive([this](const WriterId& w) { return tile_writers_.alive(w); });
}

ReferenceReaders::~ReferenceReaders() { tile_reader_.get().set_listener(nullptr); }

void ReferenceReaders::on_path() {
  dozer_msgs::msg::NominalPath m;
  SampleInfo info;
  while (path_reader_.take(m, &info)) {
    const std::int64_t now_ns = dds::now_ns();
    const std::int64_t age_ns = std::max<std::int64_t>(0, now_ns - dds::to_ns(m.header().stamp()));
    const double t_fit = static_cast<double>(rt::monotonic_ns() - age_ns) * 1e-9;
    const auto r = intake_.on_path(m, t_fit, now_ns, writer_id(info));
    if (!r.verdict) {
      path_warn_.warn("nominal path {} rejected ({}): {} [{} paths rejected so far]",
                   m.seq(), to_string(r.verdict.reason), r.verdict.detail,
                   intake_.counters().paths_rejected);
    }
    if (r.path != nullptr && !paths_.try_push(*r.path)) ++queue_full_;
  }
}

void ReferenceReaders::on_tile() {
  more_tiles_.set_trigger_value(false);
  const Snapshot s = publisher_.health().snapshot;
  if (s.localization != 0) intake_.set_machine(s.p_IV[0], s.p_IV[1]);
  dozer_msgs::msg::MapTile m;
  SampleInfo info;
  int taken = 0;
  const std::uint64_t pins = intake_.counters().map_writer_changes;
  while (taken < map_check_.max_tiles_per_wake && tile_reader_.take(m, &info)) {
    ++taken;
    const auto v = intake_.on_tile(m, dds::now_ns(), writer_id(info));
    if (!v) {
      tile_warn_.warn("map tile ({}, {}) rejected ({}): {} [{} tiles rejected so far]",
                   m.tile_ix(), m.tile_iy(), to_string(v.reason), v.detail,
                   intake_.counters().tiles_rejected);
    }
  }
  if (intake_.counters().map_writer_changes != pins) {
    spdlog::info("map tiles: mapping writer pinned ({} so far)", intake_.counters().map_writer_changes);
  }
  if (taken >= map_check_.max_tiles_per_wake) {
    intake_.note_tiles_deferred();
    more_tiles_.set_trigger_value(true);
  }
  if (s.localization != 0) intake_.evict_far(s.p_IV[0], s.p_IV[1]);
}

}  // namespace dozer::control_rt
