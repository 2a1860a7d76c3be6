#pragma once
// The three dozer-spy commands over a Session, writing to streams (so tests run them in-process).
// Each returns the process exit code: 0 ok, 1 when the command could not finish (no writer, type
// not received, fewer samples than asked before the timeout).

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "dozer/spy/cdr_json.hpp"
#include "dozer/spy/session.hpp"

namespace dozer::spy {

// Waits `wait`, then prints the participants and topics seen.
int run_list(Session& session, std::chrono::milliseconds wait, bool json, std::ostream& out);

struct EchoOptions {
  std::optional<uint64_t> count;              // stop after this many samples (none: until timeout)
  std::chrono::milliseconds timeout{10000};   // for discovery, type resolution and samples
  JsonOptions json;
  std::size_t max_sample_bytes = 64u << 20;   // larger samples are dropped and counted
};

// One JSON line per sample:
// {"_topic":..,"_type":..,"_stamp_ns":<source timestamp>,"_writer":<GUID>,"_seq":..,"data":{..}}
int run_echo(Session& session, const std::string& topic, const EchoOptions& options,
             std::ostream& out, std::ostream& err);

// Samples per second of each topic (all discovered topics when `topics` is empty), measured over
// `window`; one line per topic: "<topic> <rate> Hz <samples> samples".
int run_rate(Session& session, std::vector<std::string> topics, std::chrono::milliseconds window,
             std::ostream& out, std::ostream& err);

// The JSON line of one decoded sample (without the newline).
std::string sample_line(const std::string& topic, const std::string& type_name,
                        const RawSample& sample, const std::string& data_json);

}  // namespace dozer::spy
