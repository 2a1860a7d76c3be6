// dozer-control's map and path inputs on the shell's wait-set thread (docs/control.md "Map
// mirror"): the NominalPath and MapTile readers, the DdsIntake that bounds and checks every
// sample (the mapping writer pinned by its GUID, tiles into the mirror, paths checked against it),
// and the hand-over of accepted paths to the RT loop's path queue.
//   - Paths: the fit stamp (Unix [ns]) becomes a fit time on the loop's monotonic clock [s]; a
//     stamp ahead of now (within the tolerance the intake allows) counts as fitted now.
//   - Tiles: at most map_check.max_tiles_per_wake samples per wake-up (each decoded at most once);
//     the rest waits in the reader's history and a guard condition brings the wait-set back after
//     it has served the other conditions. Tiles far from the machine (its position in I [m], from
//     the publisher's newest snapshot) are evicted after each wake-up.
// Refusals are counted (intake().counters()) and logged at most once a second per kind. Not
// real-time: it decodes and allocates; only the wait-set thread calls its handlers.
#pragma once

#include <chrono>
#include <cstdint>

#include <fastdds/dds/core/condition/GuardCondition.hpp>

#include "dozer/control_rt/dds_intake.hpp"
#include "dozer/control_rt/map_mirror.hpp"
#include "dozer/control_rt/publisher.hpp"
#include "dozer/control_rt/rt_loop.hpp"
#include "dozer/control_rt/writers.hpp"
#include "dozer/dds/endpoint.hpp"
#include "dozer/dds/participant.hpp"
#include "dozer/dds/wait_loop.hpp"
#include "dozer/log/rate_limit.hpp"
#include "dozer_msgs/msg/MapTilePubSubTypes.h"
#include "dozer_msgs/msg/NominalPathPubSubTypes.h"

namespace dozer::control_rt {

class ReferenceReaders {
 public:
  // Creates both readers on `participant` and adds their conditions to `loop` (the shell's
  // wait-set, run after set-up). Accepted paths go to `paths`; `publisher` gives the machine's
  // position for the tile keep radius.
  ReferenceReaders(dds::Participant& participant,
                   const MapCheckParams& map_check,
                   dds::WaitLoop& loop,
                   RtLoop::PathQueue& paths,
                   const StatusPublisher& publisher);
  ~ReferenceReaders();  // detaches the tile reader's listener before the readers go
  ReferenceReaders(const ReferenceReaders&) = delete;
  ReferenceReaders& operator=(const ReferenceReaders&) = delete;

  const DdsIntake& intake() const { return intake_; }  // wait-set thread (Health is filled there)
  std::uint64_t queue_full() const { return queue_full_; }  // paths the full queue refused

 private:
  void on_path();
  void on_tile();

  MapCheckParams map_check_;
  RtLoop::PathQueue& paths_;
  const StatusPublisher& publisher_;
  DdsIntake intake_;
  dds::Reader<dozer_msgs::msg::NominalPathPubSubType> path_reader_;
  MatchedWriters tile_writers_{"map tiles"};  // before tile_reader_: outlives it
  dds::Reader<dozer_msgs::msg::MapTilePubSubType> tile_reader_;
  eprosima::fastdds::dds::GuardCondition more_tiles_;  // samples left after a wake-up's budget
  log::RateLimit tile_warn_, path_warn_;  // one line a second per kind; Health counts them all
  std::uint64_t queue_full_ = 0;
};

}  // namespace dozer::control_rt
