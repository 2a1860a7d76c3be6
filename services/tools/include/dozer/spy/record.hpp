#pragma once
// `dozer-spy record` and `dozer-spy play` (docs/spy.md "Record", "Play").
//
// record: subscribes to every discovered topic (or the ones named) with raw readers and writes
// each sample's serialized CDR bytes, untouched, as an MCAP message (dozer::mcap), with a
// ros2idl schema made from the type information its writers announce. log_time is the
// reception time, publish_time the writer's source timestamp (ns since the Unix epoch).
// play: republishes a recording's messages with their log-time spacing divided by `rate`, under
// the recorded DDS type names, with the QoS of each topic's data_writer profile.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "dozer/mcap/mcap.hpp"
#include "dozer/spy/session.hpp"

namespace dozer::spy {

struct RecordOptions {
  std::string out = "dozer.mcap";
  std::vector<std::string> topics;           // empty: every topic with a writer, as discovered
  std::chrono::milliseconds duration{0};     // 0: until stop is set (SIGINT / SIGTERM)
  std::chrono::milliseconds type_wait{3000}; // per topic, for its type information
  mcap::WriterOptions writer;
  mcap::SplitOptions split;
};

// Records until `stop` or the duration; prints one JSON line of figures to `out`:
// {"files":[...],"bytes":N,"messages":N,"topics":{"rt/..":{"messages":N,"type":"..."}},...}.
// Returns 0, 1 when nothing could be recorded (no topic found), throws mcap::Error on I/O.
int run_record(Session& session, const RecordOptions& options, const std::atomic<bool>& stop,
               std::ostream& out, std::ostream& err);

struct PlayOptions {
  double rate = 1.0;                      // 2: twice as fast
  std::vector<std::string> topics;        // empty: every channel of the file
  std::chrono::milliseconds match_wait{2000};  // before the first message, for readers to match
};

// The data_writer profile of a dozer topic ("rt/dozer/lidar/points" -> "lidar_points"); other
// topics get "spy_play" if the XML has it, else the writer defaults.
std::string writer_profile_for(const std::string& topic);

int run_play(Session& session, const std::string& file, const PlayOptions& options,
             const std::atomic<bool>& stop, std::ostream& out, std::ostream& err);

}  // namespace dozer::spy
