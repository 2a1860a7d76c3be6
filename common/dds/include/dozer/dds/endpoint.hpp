#pragma once
// Typed RAII DataWriter / DataReader created from the per-topic QoS profiles of the XML
// (profile names: lidar_points, vehicle_state, map_tiles, nominal_path, control_status,
// operator_command, health, spy). QoS never lives in code (DESIGN §5).

#include <fastdds/dds/core/condition/StatusCondition.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <string>

#include "dozer/dds/participant.hpp"

namespace dozer::dds {

namespace detail {
eprosima::fastdds::dds::DataWriter* create_writer(Participant& p, eprosima::fastdds::dds::Topic& t,
                                                  const std::string& qos_profile);
eprosima::fastdds::dds::DataReader* create_reader(
    Participant& p,
    eprosima::fastdds::dds::Topic& t,
    const std::string& qos_profile,
    eprosima::fastdds::dds::DataReaderListener* listener,
    const eprosima::fastdds::dds::StatusMask& mask);
void delete_writer(Participant& p, eprosima::fastdds::dds::DataWriter* w);
void delete_reader(Participant& p, eprosima::fastdds::dds::DataReader* r);
}  // namespace detail

// Writer of samples of the generated type PubSubType::type on one topic.
template <typename PubSubType>
class Writer {
 public:
  using Sample = typename PubSubType::type;

  // Throws ProfileError when `qos_profile` is not a data_writer profile of the loaded XML.
  Writer(Participant& participant, const std::string& topic_name, const std::string& qos_profile)
      : participant_(participant),
        writer_(detail::create_writer(participant, participant.topic<PubSubType>(topic_name),
                                      qos_profile)) {}
  ~Writer() { detail::delete_writer(participant_, writer_); }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  // Publishes one sample; false when Fast DDS refused it (e.g. history full on a reliable topic).
  bool write(const Sample& sample) { return writer_->write(const_cast<Sample*>(&sample)); }
  // Readers currently matched.
  int matched() const {
    eprosima::fastdds::dds::PublicationMatchedStatus s;
    writer_->get_publication_matched_status(s);
    return s.current_count;
  }
  eprosima::fastdds::dds::DataWriter& get() { return *writer_; }

 private:
  Participant& participant_;
  eprosima::fastdds::dds::DataWriter* writer_;
};

// Reader of samples of the generated type PubSubType::type on one topic.
template <typename PubSubType>
class Reader {
 public:
  using Sample = typename PubSubType::type;

  // Throws ProfileError when `qos_profile` is not a data_reader profile of the loaded XML.
  // `listener` (optional, for the statuses in `mask`) is attached at creation, so it sees the
  // matches made while the reader is created (writers already discovered); it must outlive
  // the reader.
  Reader(Participant& participant, const std::string& topic_name, const std::string& qos_profile,
         eprosima::fastdds::dds::DataReaderListener* listener = nullptr,
         const eprosima::fastdds::dds::StatusMask& mask = eprosima::fastdds::dds::StatusMask::none())
      : participant_(participant),
        reader_(detail::create_reader(participant, participant.topic<PubSubType>(topic_name),
                                      qos_profile, listener, mask)) {}
  ~Reader() { detail::delete_reader(participant_, reader_); }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  // Takes the next valid sample; false when none is left. Invalid samples (instance
  // disposals, unregistrations) are consumed and skipped.
  bool take(Sample& sample, eprosima::fastdds::dds::SampleInfo* info_out = nullptr) {
    eprosima::fastdds::dds::SampleInfo info;
    while (reader_->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) {
        if (info_out != nullptr) *info_out = info;
        return true;
      }
    }
    return false;
  }
  // The reader's status condition, enabled for `mask`, for a WaitLoop.
  eprosima::fastdds::dds::StatusCondition& condition(eprosima::fastdds::dds::StatusMask mask) {
    auto& c = reader_->get_statuscondition();
    c.set_enabled_statuses(mask);
    return c;
  }
  eprosima::fastdds::dds::DataReader& get() { return *reader_; }

 private:
  Participant& participant_;
  eprosima::fastdds::dds::DataReader* reader_;
};

}  // namespace dozer::dds
