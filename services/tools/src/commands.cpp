#include "dozer/spy/commands.hpp"

#include <cstdio>
#include <iomanip>
#include <map>
#include <memory>
#include <thread>

namespace dozer::spy {

using clock = std::chrono::steady_clock;

int run_list(Session& session, std::chrono::milliseconds wait, bool json, std::ostream& out) {
  std::this_thread::sleep_for(wait);
  const auto participants = session.participants();
  const auto topics = session.topics();
  if (json) {
    out << "{\"participants\":[";
    for (std::size_t i = 0; i < participants.size(); ++i) {
      const auto& p = participants[i];
      out << (i ? "," : "") << "{\"name\":" << json_escape(p.name)
          << ",\"guid_prefix\":" << json_escape(p.guid_prefix) << ",\"host\":" << json_escape(p.host)
          << ",\"pid\":" << json_escape(p.pid) << ",\"user\":" << json_escape(p.user) << "}";
    }
    out << "],\"topics\":[";
    for (std::size_t i = 0; i < topics.size(); ++i) {
      const auto& t = topics[i];
      out << (i ? "," : "") << "{\"name\":" << json_escape(t.name)
          << ",\"type\":" << json_escape(t.type_name) << ",\"writers\":" << t.writers
          << ",\"readers\":" << t.readers
          << ",\"type_announced\":" << (t.type_announced ? "true" : "false") << "}";
    }
    out << "]}\n";
    return 0;
  }
  out << "participants (" << participants.size() << "):\n";
  for (const auto& p : participants) {
    out << "  " << std::left << std::setw(20) << (p.name.empty() ? "(unnamed)" : p.name) << " "
        << p.guid_prefix;
    if (!p.pid.empty()) out << "  pid " << p.pid;
    if (!p.user.empty()) out << "  user " << p.user;
    if (!p.host.empty()) out << "  host " << p.host;
    out << "\n";
  }
  out << "topics (" << topics.size() << "):\n";
  for (const auto& t : topics) {
    out << "  " << std::left << std::setw(34) << t.name << " " << std::setw(40) << t.type_name
        << " writers " << t.writers << "  readers " << t.readers
        << (t.type_announced ? "  type announced" : "  no type information") << "\n";
  }
  return 0;
}

std::string sample_line(const std::string& topic, const std::string& type_name,
                        const RawSample& sample, const std::string& data_json) {
  std::string line = "{\"_topic\":" + json_escape(topic) + ",\"_type\":" + json_escape(type_name) +
                     ",\"_stamp_ns\":" + std::to_string(sample.source_stamp_ns) +
                     ",\"_writer\":" + json_escape(sample.writer_guid) +
                     ",\"_seq\":" + std::to_string(sample.sequence) + ",\"data\":" + data_json + "}";
  return line;
}

int run_echo(Session& session, const std::string& topic, const EchoOptions& options,
             std::ostream& out, std::ostream& err) {
  const auto deadline = clock::now() + options.timeout;
  std::string error;
  const auto resolved = session.resolve(topic, deadline, error);
  if (!resolved) {
    err << "dozer-spy: " << error << "\n";
    return 1;
  }
  auto reader = session.subscribe(topic, resolved->type_name, resolved->keyed, options.max_sample_bytes);
  uint64_t printed = 0;
  uint64_t rejected = 0;
  std::vector<RawSample> samples;
  while (clock::now() < deadline && (!options.count || printed < *options.count)) {
    samples.clear();
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - clock::now());
    reader->take(samples, std::min(left, std::chrono::milliseconds(200)));
    for (const RawSample& s : samples) {
      if (options.count && printed >= *options.count) break;
      const DecodeResult decoded = decode_to_json(*resolved->graph->root(), s.payload, options.json);
      if (!decoded.ok) {
        ++rejected;
        err << "dozer-spy: sample " << s.sequence << " from " << s.writer_guid << " rejected: "
            << decoded.error << "\n";
        continue;
      }
      out << sample_line(topic, resolved->type_name, s, decoded.json) << "\n";
      out.flush();
      ++printed;
    }
  }
  const uint64_t oversized = reader->oversized();
  if (rejected + oversized > 0) {
    err << "dozer-spy: " << rejected << " undecodable and " << oversized
        << " oversized samples dropped\n";
  }
  if (options.count && printed < *options.count) {
    err << "dozer-spy: " << printed << " of " << *options.count << " samples of " << topic
        << " within " << options.timeout.count() / 1000.0 << " s\n";
    return 1;
  }
  return 0;
}

int run_rate(Session& session, std::vector<std::string> topics, std::chrono::milliseconds window,
             std::ostream& out, std::ostream& err) {
  // Discovery first (1 s), so "all topics" has something to list.
  const auto discovery_deadline = clock::now() + std::chrono::seconds(1);
  if (topics.empty()) {
    std::this_thread::sleep_for(std::chrono::seconds(1));
    for (const auto& t : session.topics()) {
      if (t.writers > 0) topics.push_back(t.name);
    }
  }
  std::map<std::string, std::unique_ptr<RawReader>> readers;
  std::map<std::string, uint64_t> counts;
  for (const auto& name : topics) {
    if (!session.wait_for_writer(name, discovery_deadline)) {
      err << "dozer-spy: no writer of " << name << " discovered\n";
      counts[name] = 0;
      continue;
    }
    // Counting needs no type information: a raw reader with the writers' type name and key kind.
    for (const auto& t : session.topics()) {
      if (t.name == name) readers[name] = session.subscribe(name, t.type_name, t.keyed);
    }
    counts[name] = 0;
  }
  const auto start = clock::now();
  const auto end = start + window;
  std::vector<RawSample> samples;
  while (clock::now() < end) {
    for (auto& [name, reader] : readers) {
      samples.clear();
      reader->take(samples, std::chrono::milliseconds(readers.size() > 1 ? 5 : 100));
      counts[name] += samples.size();
    }
  }
  const double seconds = std::chrono::duration<double>(clock::now() - start).count();
  for (const auto& [name, n] : counts) {
    char rate[32];
    std::snprintf(rate, sizeof rate, "%.2f", static_cast<double>(n) / seconds);
    out << std::left << std::setw(34) << name << " " << std::right << std::setw(9) << rate
        << " Hz  " << n << " samples\n";
  }
  return 0;
}

}  // namespace dozer::spy
