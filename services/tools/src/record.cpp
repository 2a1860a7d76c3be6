#include "dozer/spy/record.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <map>
#include <memory>
#include <optional>
#include <thread>

#include "dozer/dds/profile.hpp"
#include "dozer/spy/cdr_json.hpp"
#include "dozer/spy/ros2idl.hpp"

namespace dozer::spy {

namespace {

using clock = std::chrono::steady_clock;

int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec) * 1e-6;
}

struct Recorded {
  std::unique_ptr<RawReader> reader;
  uint16_t channel = 0;
  std::string topic;  // the channel's (ROS 2) topic name
  std::string type_name;
  std::string schema_name;  // empty: no type information, recorded without a schema
  uint64_t messages = 0;
  uint32_t sequence = 0;
};

}  // namespace

int run_record(Session& session, const RecordOptions& options, const std::atomic<bool>& stop,
               std::ostream& out, std::ostream& err) {
  const auto start = clock::now();
  const auto end = options.duration.count() > 0 ? start + options.duration : clock::time_point::max();
  mcap::SplitWriter writer(options.out, options.writer, options.split);
  std::map<std::string, uint16_t> schemas;  // by schema name
  std::map<std::string, Recorded> topics;
  std::map<std::string, int> unresolved;    // topic -> attempts
  auto wanted = [&](const std::string& name) {
    return options.topics.empty() ||
           std::find(options.topics.begin(), options.topics.end(), name) != options.topics.end() ||
           std::find(options.topics.begin(), options.topics.end(), ros2_topic(name)) != options.topics.end();
  };

  // Adds every newly discovered topic: its type from the writers' type information (ros2idl
  // schema), then a raw reader. A topic whose type stays unknown is recorded without a schema.
  auto discover = [&] {
    for (const TopicInfo& t : session.topics()) {
      if (t.writers == 0 || topics.count(t.name) || !wanted(t.name)) continue;
      if (t.name.rfind("ros_discovery_info", 0) == 0) continue;
      std::string error = "the writers announce no type information";
      // Writers that announce no type information (dozer's own, Cyclone and ROS 2 peers,
      // dozer-spy play's raw writers) get the compiled-in type of their type name at once
      // (Session::resolve), or are recorded without a schema; the others get type_wait per attempt.
      std::optional<ResolvedTopic> resolved =
          session.resolve(t.name, t.type_announced ? clock::now() + options.type_wait : clock::now(), error);
      if (!resolved && !t.type_announced) unresolved[t.name] = 2;
      Recorded r;
      r.type_name = t.type_name;
      std::string schema_text;
      if (resolved) {
        try {
          schema_text = ros2idl_schema(*resolved->graph->root(), t.type_name);
          r.schema_name = ros2_name(t.type_name);
        } catch (const std::exception& e) {
          error = e.what();
        }
      }
      if (r.schema_name.empty() && ++unresolved[t.name] < 3) continue;  // ask again later
      if (r.schema_name.empty()) {
        err << "dozer-spy: recording " << t.name << " without a schema: " << error << "\n";
      }
      uint16_t schema_id = 0;
      if (!r.schema_name.empty()) {
        auto it = schemas.find(r.schema_name);
        if (it == schemas.end()) {
          it = schemas.emplace(r.schema_name, writer.add_schema(r.schema_name, "ros2idl", schema_text)).first;
        }
        schema_id = it->second;
      }
      const std::map<std::string, std::string> metadata = {
          {"dds_type", t.type_name},
          {"reliability", t.reliable ? "reliable" : "best_effort"},
          {"durability", t.transient_local ? "transient_local" : "volatile"},
          {"keyed", t.keyed ? "true" : "false"},
          {"qos_profile", writer_profile_for(t.name)},
          {"dds_topic", t.name},
          {"offered_qos_profiles", offered_qos_yaml(t.reliable, t.transient_local)},
      };
      // Channels carry the ROS 2 topic name ("/dozer/lidar/points"), as rosbag2 writes them.
      r.topic = ros2_topic(t.name);
      r.channel = writer.add_channel(schema_id, r.topic, "cdr", metadata);
      r.reader = session.subscribe(t.name, t.type_name, t.keyed);
      topics.emplace(t.name, std::move(r));
    }
  };

  std::this_thread::sleep_for(std::chrono::milliseconds(1000));  // discovery
  auto next_discovery = clock::now();
  std::vector<RawSample> samples;
  while (!stop.load() && clock::now() < end) {
    if (clock::now() >= next_discovery) {
      discover();
      next_discovery = clock::now() + std::chrono::milliseconds(500);
    }
    if (topics.empty()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      continue;
    }
    for (auto& [name, r] : topics) {
      samples.clear();
      r.reader->take(samples, std::chrono::milliseconds(topics.size() > 1 ? 1 : 50));
      for (const RawSample& s : samples) {
        mcap::Message m;
        m.channel_id = r.channel;
        m.sequence = r.sequence++;
        m.log_time = static_cast<uint64_t>(s.reception_stamp_ns > 0 ? s.reception_stamp_ns : now_ns());
        m.publish_time = static_cast<uint64_t>(std::max<int64_t>(s.source_stamp_ns, 0));
        m.data = s.payload;
        writer.write(m);
        ++r.messages;
      }
    }
    writer.flush_if_older(static_cast<uint64_t>(now_ns()));
  }
  std::map<std::string, std::pair<uint64_t, std::string>> counts;
  for (const auto& [name, r] : topics) counts[r.topic] = {r.messages, r.schema_name};
  topics.clear();  // readers first
  writer.close();

  out << "{\"files\":[";
  for (std::size_t i = 0; i < writer.files().size(); ++i) {
    out << (i ? "," : "") << json_escape(writer.files()[i]);
  }
  out << "],\"bytes\":" << writer.bytes() << ",\"messages\":" << writer.messages()
      << ",\"seconds\":" << std::chrono::duration<double>(clock::now() - start).count()
      << ",\"cpu_seconds\":" << cpu_seconds() << ",\"topics\":{";
  bool first = true;
  for (const auto& [name, c] : counts) {
    out << (first ? "" : ",") << json_escape(name) << ":{\"messages\":" << c.first
        << ",\"schema\":" << json_escape(c.second) << "}";
    first = false;
  }
  out << "}}\n";
  out.flush();
  if (counts.empty()) {
    err << "dozer-spy: no topic to record was discovered\n";
    return 1;
  }
  return 0;
}

}  // namespace dozer::spy
