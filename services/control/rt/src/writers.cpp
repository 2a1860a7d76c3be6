#include "dozer/control_rt/writers.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>

namespace dozer::control_rt {

WriterId writer_id(const eprosima::fastdds::dds::SampleInfo& info) {
  WriterId w;
  for (std::size_t i = 0; i < w.guid.size(); ++i) w.guid[i] = info.publication_handle.value[i];
  return w;
}

std::uint64_t station_id(const WriterId& w) {
  std::uint64_t h = 1469598103934665603ULL;
  for (const std::uint8_t b : w.guid) h = (h ^ b) * 1099511628211ULL;
  return h;
}

void MatchedWriters::on_subscription_matched(eprosima::fastdds::dds::DataReader* /*reader*/,
                                             const eprosima::fastdds::dds::SubscriptionMatchedStatus& s) {
  WriterId w;
  for (std::size_t i = 0; i < w.guid.size(); ++i) w.guid[i] = s.last_publication_handle.value[i];
  std::lock_guard lock(mutex_);
  if (s.current_count_change > 0) {
    writers_.push_back(w);
  } else if (s.current_count_change < 0) {
    writers_.erase(std::remove(writers_.begin(), writers_.end(), w), writers_.end());
  }
  spdlog::info("{}: writer {}matched ({} writers)", topic_, s.current_count_change < 0 ? "un" : "",
               writers_.size());
}

bool MatchedWriters::alive(const WriterId& w) const {
  std::lock_guard lock(mutex_);
  return std::find(writers_.begin(), writers_.end(), w) != writers_.end();
}

}  // namespace dozer::control_rt
