#pragma once
// Health of a service (rt/dozer/health, DESIGN §5): what this service publishes about itself
// at 2 Hz, and what it sees of the others (first seen, state, liveliness lost).
//
// The monitor is pure bookkeeping (no DDS): the shell feeds it received samples, liveliness
// changes and the clock, and it returns the events to report. Times are [ns] since the epoch.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "dozer_msgs/msg/Health.h"

namespace dozer::service {

// Human-readable name of a Health_Constants state ("OK", "DEGRADED", ...).
const char* state_name(uint8_t state);

struct PeerEvent {
  enum class Kind { kSeen, kStateChanged, kLost };
  Kind kind;
  std::string service;
  uint8_t state;
  std::string reason;  // for kLost: "liveliness lost" or "left the domain"
};

// Tracks the other services' Health by writer.
class PeerMonitor {
 public:
  explicit PeerMonitor(std::string self) : self_(std::move(self)) {}

  // A Health sample from writer `writer_id` (e.g. the publication handle's bytes as text).
  // Samples from ourselves are ignored.
  std::optional<PeerEvent> on_sample(const std::string& writer_id, const dozer_msgs::msg::Health& h,
                                     int64_t now_ns);
  // The writer's liveliness was lost (lease expired) or the writer left (unmatched).
  std::optional<PeerEvent> on_writer_lost(const std::string& writer_id, const std::string& reason);

  // Peers as they go into our own Health sample.
  std::vector<dozer_msgs::msg::PeerSeen> peers(int64_t now_ns) const;
  bool sees(const std::string& service) const;

 private:
  struct Peer {
    std::string service;
    uint8_t state = 0;
    int64_t last_ns = 0;
    bool alive = true;
  };
  std::string self_;
  std::map<std::string, Peer> by_writer_;
};

}  // namespace dozer::service
