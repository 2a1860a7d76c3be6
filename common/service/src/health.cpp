#include "dozer/service/health.hpp"

namespace dozer::service {

const char* state_name(uint8_t state) {
  switch (state) {
    case dozer_msgs::msg::Health_Constants::STARTING: return "STARTING";
    case dozer_msgs::msg::Health_Constants::OK: return "OK";
    case dozer_msgs::msg::Health_Constants::DEGRADED: return "DEGRADED";
    case dozer_msgs::msg::Health_Constants::FAULT: return "FAULT";
    case dozer_msgs::msg::Health_Constants::STOPPING: return "STOPPING";
    default: return "UNKNOWN";
  }
}

std::optional<PeerEvent> PeerMonitor::on_sample(const std::string& writer_id,
                                                const dozer_msgs::msg::Health& h, int64_t now_ns) {
  if (h.service() == self_) return std::nullopt;
  auto [it, inserted] = by_writer_.try_emplace(writer_id);
  Peer& p = it->second;
  const bool was_alive = p.alive;
  const uint8_t old_state = p.state;
  p.service = h.service();
  p.state = h.state();
  p.last_ns = now_ns;
  p.alive = true;
  if (inserted || !was_alive) return PeerEvent{PeerEvent::Kind::kSeen, p.service, p.state, ""};
  if (old_state != p.state) return PeerEvent{PeerEvent::Kind::kStateChanged, p.service, p.state, ""};
  return std::nullopt;
}

std::optional<PeerEvent> PeerMonitor::on_writer_lost(const std::string& writer_id,
                                                     const std::string& reason) {
  auto it = by_writer_.find(writer_id);
  if (it == by_writer_.end() || !it->second.alive) return std::nullopt;
  it->second.alive = false;
  return PeerEvent{PeerEvent::Kind::kLost, it->second.service, it->second.state, reason};
}

std::vector<dozer_msgs::msg::PeerSeen> PeerMonitor::peers(int64_t now_ns) const {
  std::vector<dozer_msgs::msg::PeerSeen> out;
  for (const auto& [id, p] : by_writer_) {
    dozer_msgs::msg::PeerSeen s;
    s.service(p.service);
    s.state(p.state);
    s.age_s(static_cast<double>(now_ns - p.last_ns) * 1e-9);
    s.alive(p.alive);
    out.push_back(s);
    if (out.size() >= 16) break;  // IDL bound
  }
  return out;
}

bool PeerMonitor::sees(const std::string& service) const {
  for (const auto& [id, p] : by_writer_) {
    if (p.service == service && p.alive) return true;
  }
  return false;
}

}  // namespace dozer::service
