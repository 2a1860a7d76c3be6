#include <algorithm>
#include <map>
#include <thread>

#include "dozer/dds/profile.hpp"
#include "dozer/spy/cdr_json.hpp"
#include "dozer/spy/record.hpp"
#include "dozer/spy/ros2idl.hpp"

namespace dozer::spy {

std::string writer_profile_for(const std::string& topic) {
  static const std::map<std::string, std::string> profiles = {
      {"rt/dozer/lidar/points", "lidar_points"},
      {"rt/dozer/state/vehicle", "vehicle_state"},
      {"rt/dozer/map/tiles", "map_tiles"},
      {"rt/dozer/reference/nominal_path", "nominal_path"},
      {"rt/dozer/control/status", "control_status"},
      {"rt/dozer/operator/command", "operator_command"},
      {"rt/dozer/health", "health"},
  };
  const auto it = profiles.find(topic);
  return it == profiles.end() ? std::string() : it->second;
}

namespace {

using clock = std::chrono::steady_clock;

struct Played {
  std::unique_ptr<RawWriter> writer;
  std::string topic;
  uint64_t sent = 0;
  uint64_t refused = 0;
};

std::string meta(const mcap::Channel& c, const std::string& key) {
  const auto it = c.metadata.find(key);
  return it == c.metadata.end() ? std::string() : it->second;
}

}  // namespace

int run_play(Session& session, const std::string& file, const PlayOptions& options,
             const std::atomic<bool>& stop, std::ostream& out, std::ostream& err) {
  if (!(options.rate > 0.0)) {
    err << "dozer-spy: --rate must be > 0\n";
    return 2;
  }
  std::map<uint16_t, std::string> schema_names;
  std::map<uint16_t, Played> channels;  // only the channels played
  bool first = true;
  uint64_t t0 = 0;
  clock::time_point w0;
  bool stopped = false;

  mcap::ReadVisitor visitor;
  visitor.schema = [&](const mcap::Schema& s) { schema_names[s.id] = s.name; };
  visitor.channel = [&](const mcap::Channel& c) {
    if (channels.count(c.id) || stopped) return;
    const std::string topic = meta(c, "dds_topic").empty() ? dds_topic(c.topic) : meta(c, "dds_topic");
    // --topics in either form: "/dozer/lidar/points" or "rt/dozer/lidar/points".
    if (!options.topics.empty() &&
        std::find(options.topics.begin(), options.topics.end(), c.topic) == options.topics.end() &&
        std::find(options.topics.begin(), options.topics.end(), topic) == options.topics.end()) {
      return;
    }
    std::string type = meta(c, "dds_type");
    if (type.empty() && schema_names.count(c.schema_id)) type = dds_type_name(schema_names[c.schema_id]);
    if (type.empty()) {
      err << "dozer-spy: channel " << c.topic << " has no type name; not played\n";
      return;
    }
    Played p;
    p.topic = topic;
    p.writer = session.publish(topic, type, meta(c, "keyed") == "true", writer_profile_for(topic),
                               meta(c, "reliability") == "reliable",
                               meta(c, "durability") == "transient_local");
    channels.emplace(c.id, std::move(p));
  };
  visitor.message = [&](const mcap::Message& m) {
    if (stopped) return;
    auto it = channels.find(m.channel_id);
    if (it == channels.end()) return;
    if (first) {
      // Give the readers of the played topics a moment to match before the first sample.
      const auto match_deadline = clock::now() + options.match_wait;
      while (clock::now() < match_deadline && !stop.load()) {
        const bool all = std::all_of(channels.begin(), channels.end(),
                                     [](const auto& c) { return c.second.writer->matched() > 0; });
        if (all) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      first = false;
      t0 = m.log_time;
      w0 = clock::now();
    }
    // Log-time spacing / rate; a message older than the previous one goes out at once.
    const double offset_ns = static_cast<double>(m.log_time > t0 ? m.log_time - t0 : 0) / options.rate;
    const auto due = w0 + std::chrono::nanoseconds(static_cast<int64_t>(offset_ns));
    while (!stop.load() && clock::now() < due) {
      std::this_thread::sleep_for(std::min<clock::duration>(due - clock::now(), std::chrono::milliseconds(50)));
    }
    if (stop.load()) {
      stopped = true;
      return;
    }
    const std::vector<uint8_t> bytes(m.data.begin(), m.data.end());
    if (it->second.writer->write(bytes)) {
      ++it->second.sent;
    } else {
      ++it->second.refused;
    }
  };
  mcap::ReadResult r;
  try {
    r = mcap::read_file(file, visitor);
  } catch (const dds::ProfileError& e) {
    err << "dozer-spy: " << e.what() << "\n";
    return 2;
  }
  if (!r.ok) {
    err << "dozer-spy: " << file << ": " << r.error << "\n";
    return 1;
  }
  if (r.truncated) err << "dozer-spy: " << file << " ends early (no summary): played what it holds\n";
  // Reliable topics: give the last samples time to be acknowledged before the writers go.
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  out << "{\"file\":" << json_escape(file) << ",\"topics\":{";
  bool comma = false;
  for (const auto& [id, p] : channels) {
    out << (comma ? "," : "") << json_escape(p.topic) << ":{\"sent\":" << p.sent
        << ",\"refused\":" << p.refused << "}";
    comma = true;
  }
  out << "}}\n";
  return channels.empty() ? 1 : 0;
}

}  // namespace dozer::spy
