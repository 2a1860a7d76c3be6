#include "dozer/dds/participant.hpp"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include "dozer/dds/profile.hpp"
#include "dozer/idl/register_types.hpp"

namespace dozer::dds {

using namespace eprosima::fastdds::dds;

std::atomic<std::uint64_t>& detail::malformed_counter() {
  static std::atomic<std::uint64_t> n{0};
  return n;
}

std::uint64_t malformed_samples() { return detail::malformed_counter().load(); }

Participant::Participant(const ParticipantOptions& options) : name_(options.name) {
  const auto file = resolve_profile_file(options.profile_file);
  load_profiles(file);
  idl::register_all_type_objects();

  auto* factory = DomainParticipantFactory::get_instance();
  DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(options.profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw ProfileError("unknown participant profile '" + options.profile + "' in '" +
                       file.string() + "'");
  }
  if (options.domain < 0 || options.domain > 232) {
    throw ProfileError("DDS domain " + std::to_string(options.domain) + " out of range [0, 232]");
  }
  // The qos read from the profile (never a fresh DomainParticipantQos), with the name set.
  if (!name_.empty()) qos.name(name_);
  // No TypeLookup server: dozer announces no type information (see topic_for), so nobody has
  // identifiers to ask for. Fast DDS 2.9's XML parser has no element for it.
  qos.wire_protocol().builtin.typelookup_config.use_server = false;
  participant_ = factory->create_participant(static_cast<DomainId_t>(options.domain), qos);
  if (participant_ == nullptr) {
    throw ProfileError("Fast DDS could not create a participant from profile '" +
                       options.profile + "' in '" + file.string() + "'");
  }
  publisher_ = participant_->create_publisher(PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(SUBSCRIBER_QOS_DEFAULT);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    throw ProfileError("Fast DDS could not create publisher/subscriber");
  }
}

Participant::~Participant() {
  if (participant_ != nullptr) {
    participant_->delete_contained_entities();
    DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
}

Topic& Participant::topic_for(const std::string& topic_name, TypeSupport type) {
  const std::lock_guard lock(mutex_);
  if (auto it = topics_.find(topic_name); it != topics_.end()) return *it->second;
  const std::string type_name = type.get_type_name();
  if (participant_->find_type(type_name).empty()) {
    // Announce no type information and no type object (docs/interop.md). Fast DDS 2.9 writes
    // PID_TYPE_INFORMATION in a pre-XTypes-1.3 layout that Cyclone DDS 0.10 rejects as invalid,
    // dropping the whole endpoint announcement; complete type objects crash Fast DDS 2.9 readers
    // that lack the nested types. Endpoints then match by topic and type name, as ROS 2's do.
    // dozer-spy decodes dozer's own types from the TypeObjects compiled into it.
    type->auto_fill_type_object(false);
    type->auto_fill_type_information(false);
    if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("cannot register DDS type " + type_name);
    }
  }
  Topic* topic = participant_->create_topic(topic_name, type_name, TOPIC_QOS_DEFAULT);
  if (topic == nullptr) {
    throw std::runtime_error("cannot create topic " + topic_name + " of type " + type_name);
  }
  topics_.emplace(topic_name, topic);
  return *topic;
}

}  // namespace dozer::dds
