#include "dozer/dds/endpoint.hpp"

#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include "dozer/dds/profile.hpp"

namespace dozer::dds::detail {

using namespace eprosima::fastdds::dds;

DataWriter* create_writer(Participant& p, Topic& t, const std::string& qos_profile) {
  DataWriterQos qos;
  if (p.publisher().get_datawriter_qos_from_profile(qos_profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw ProfileError("unknown data_writer profile '" + qos_profile + "' for topic " +
                       t.get_name());
  }
  DataWriter* w = p.publisher().create_datawriter(&t, qos);
  if (w == nullptr) throw ProfileError("cannot create writer on " + t.get_name());
  return w;
}

DataReader* create_reader(Participant& p, Topic& t, const std::string& qos_profile,
                          eprosima::fastdds::dds::DataReaderListener* listener,
                          const eprosima::fastdds::dds::StatusMask& mask) {
  DataReaderQos qos;
  if (p.subscriber().get_datareader_qos_from_profile(qos_profile, qos) !=
      ReturnCode_t::RETCODE_OK) {
    throw ProfileError("unknown data_reader profile '" + qos_profile + "' for topic " +
                       t.get_name());
  }
  DataReader* r = p.subscriber().create_datareader(&t, qos, listener, mask);
  if (r == nullptr) throw ProfileError("cannot create reader on " + t.get_name());
  return r;
}

void delete_writer(Participant& p, DataWriter* w) {
  if (w != nullptr) p.publisher().delete_datawriter(w);
}

void delete_reader(Participant& p, DataReader* r) {
  if (r != nullptr) p.subscriber().delete_datareader(r);
}

}  // namespace dozer::dds::detail
