// Which DDS writer a sample came from, and which writers of a topic are matched now: what
// dozer-control's map intake uses to pin dozer-mapping's tile writer (dds_intake.hpp) and its
// operator intake to pin one operator station (control_intake::OperatorGate). Not
// authentication (issue 13): an id is a GUID the writer's participant chose.
#pragma once

#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include <cstdint>
#include <mutex>
#include <vector>

#include "dozer/control_rt/dds_intake.hpp"

namespace dozer::control_rt {

// The GUID of the DataWriter that wrote a sample (SampleInfo's publication handle).
WriterId writer_id(const eprosima::fastdds::dds::SampleInfo& info);
// The GUID folded to 64 bits (FNV-1a): the station id control_intake::OperatorGate pins.
std::uint64_t station_id(const WriterId& w);

// The writers a reader is matched with now. Attach it when the reader is created (dds::Reader's
// listener, StatusMask::subscription_matched()) so it also sees the writers discovered before;
// Fast DDS's listener thread adds and removes them, any thread may ask.
class MatchedWriters : public eprosima::fastdds::dds::DataReaderListener {
 public:
  explicit MatchedWriters(const char* topic) : topic_(topic) {}
  void on_subscription_matched(eprosima::fastdds::dds::DataReader* reader,
                               const eprosima::fastdds::dds::SubscriptionMatchedStatus& s) override;
  bool alive(const WriterId& w) const;

 private:
  const char* topic_;  // for the log
  mutable std::mutex mutex_;
  std::vector<WriterId> writers_;
};

}  // namespace dozer::control_rt
