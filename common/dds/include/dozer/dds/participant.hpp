#pragma once
// RAII DomainParticipant created from a named XML profile, with one publisher and one
// subscriber, and type/topic registration by generated PubSubType.

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastcdr/exceptions/Exception.h>
#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>

namespace dozer::dds {

// Samples this process's readers dropped because their bytes did not decode (any topic).
std::uint64_t malformed_samples();

namespace detail {
std::atomic<std::uint64_t>& malformed_counter();

// The generated type with a deserialize that never throws: fastcdr exceptions (a bad
// encapsulation header throws BadParamException, which the generated code does not catch) make
// the sample refused and counted (malformed_samples), whatever Fast DDS does with an exception.
template <typename PubSubType>
class CheckedType final : public PubSubType {
 public:
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    bool ok = false;
    try {
      ok = PubSubType::deserialize(payload, data);
    } catch (const eprosima::fastcdr::exception::Exception&) {
      ok = false;
    }
    if (!ok) ++malformed_counter();
    return ok;
  }
};
}  // namespace detail

struct ParticipantOptions {
  int domain = 42;                              // DDS domain id (DESIGN §5 default)
  std::string profile_file;                     // empty: resolve_profile_file("")
  std::string profile = "dozer_participant";    // participant profile name in that file
  std::string name;                             // participant name shown by dozer-spy
};

// Owns a DomainParticipant and everything created in it; destruction deletes all of it.
// Construction loads the profile file, checks the profile exists (ProfileError otherwise),
// registers dozer's TypeObjects so writers announce type information, and creates the
// participant with create_participant_with_profile. Thread-safe for topic creation.
class Participant {
 public:
  explicit Participant(const ParticipantOptions& options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  eprosima::fastdds::dds::DomainParticipant& get() { return *participant_; }
  eprosima::fastdds::dds::Publisher& publisher() { return *publisher_; }
  eprosima::fastdds::dds::Subscriber& subscriber() { return *subscriber_; }
  const std::string& name() const { return name_; }

  // The topic `topic_name` of type PubSubType (e.g. dozer_msgs::msg::HealthPubSubType),
  // registering the type on first use. The same name returns the same Topic.
  template <typename PubSubType>
  eprosima::fastdds::dds::Topic& topic(const std::string& topic_name) {
    eprosima::fastdds::dds::TypeSupport type(new detail::CheckedType<PubSubType>());
    return topic_for(topic_name, type);
  }

 private:
  eprosima::fastdds::dds::Topic& topic_for(const std::string& topic_name,
                                           eprosima::fastdds::dds::TypeSupport type);

  std::string name_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::mutex mutex_;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
};

}  // namespace dozer::dds
