#include "dozer/spy/session.hpp"

#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastrtps/types/DynamicType.h>
#include <fastrtps/utils/md5.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstring>
#include <map>
#include <mutex>
#include <set>
#include <sstream>

#include "dozer/dds/profile.hpp"
#include "dozer/idl/register_types.hpp"
#include "dozer/spy/type_object.hpp"

namespace dozer::spy {

using namespace eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;
namespace types = eprosima::fastrtps::types;

namespace {

std::string to_string(const rtps::GuidPrefix_t& prefix) {
  std::ostringstream s;
  s << prefix;
  return s.str();
}

std::string to_string(const rtps::GUID_t& guid) {
  std::ostringstream s;
  s << guid;
  return s.str();
}

// A TopicDataType that keeps the serialized payload as it came (encapsulation included).
class RawPubSubType : public TopicDataType {
 public:
  RawPubSubType(const std::string& name, bool keyed, std::size_t max_bytes) : max_bytes_(max_bytes) {
    setName(name.c_str());
    m_typeSize = 4096;  // initial payload allocation; histories grow it (PREALLOCATED_WITH_REALLOC)
    m_isGetKeyDefined = keyed;
  }

  bool serialize(void* data, rtps::SerializedPayload_t* payload) override {
    const auto& bytes = *static_cast<std::vector<uint8_t>*>(data);
    if (bytes.size() > payload->max_size) return false;
    std::memcpy(payload->data, bytes.data(), bytes.size());
    payload->length = static_cast<uint32_t>(bytes.size());
    return true;
  }

  bool deserialize(rtps::SerializedPayload_t* payload, void* data) override {
    if (payload->length > max_bytes_) {
      oversized_.fetch_add(1);
      return false;
    }
    auto& bytes = *static_cast<std::vector<uint8_t>*>(data);
    bytes.assign(payload->data, payload->data + payload->length);
    return true;
  }

  std::function<uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data] { return static_cast<uint32_t>(static_cast<std::vector<uint8_t>*>(data)->size()); };
  }

  void* createData() override { return new std::vector<uint8_t>(); }
  void deleteData(void* data) override { delete static_cast<std::vector<uint8_t>*>(data); }

  // Only used when a writer sent no key hash with a sample. The raw type cannot find the @key
  // members in the payload, so the whole payload stands for the instance: every distinct sample
  // is then an instance of its own, which a reader's max_instances soon refuses. Fast DDS
  // writers send no key hash unless the reader expects inline QoS, hence subscribe() asks for
  // it on keyed topics (docs/spy.md "Keyed topics").
  bool getKey(void* data, rtps::InstanceHandle_t* handle, bool) override {
    const auto& bytes = *static_cast<std::vector<uint8_t>*>(data);
    ::MD5 md5;
    md5.init();
    md5.update(reinterpret_cast<const char*>(bytes.data()), static_cast<unsigned int>(bytes.size()));
    md5.finalize();
    for (int i = 0; i < 16; ++i) handle->value[i] = md5.digest[i];
    return true;
  }

  uint64_t oversized() const { return oversized_.load(); }

 private:
  std::size_t max_bytes_;
  std::atomic<uint64_t> oversized_{0};
};

struct EndpointRecord {
  std::string topic;
  std::string type_name;
  bool writer = false;
  bool keyed = false;
  bool reliable = false;
  bool transient_local = false;
  std::optional<types::TypeIdentifier> complete_type;  // from the announced TypeInformation
};

}  // namespace

struct Session::Impl : public DomainParticipantListener {
  DomainParticipant* participant = nullptr;
  Subscriber* subscriber = nullptr;

  mutable std::mutex mutex;
  std::condition_variable changed;
  std::map<std::string, ParticipantInfo> participants;  // by GUID prefix
  std::map<std::string, EndpointRecord> endpoints;      // by GUID
  std::map<std::string, types::TypeObject> objects;     // by identifier_key
  std::map<std::string, std::chrono::steady_clock::time_point> requested;
  std::map<std::string, std::shared_ptr<const TypeGraph>> graphs;  // by identifier_key

  void on_participant_discovery(DomainParticipant*, rtps::ParticipantDiscoveryInfo&& info) override {
    const std::string prefix = to_string(info.info.m_guid.guidPrefix);
    const std::lock_guard lock(mutex);
    if (info.status == rtps::ParticipantDiscoveryInfo::REMOVED_PARTICIPANT ||
        info.status == rtps::ParticipantDiscoveryInfo::DROPPED_PARTICIPANT) {
      participants.erase(prefix);
      std::erase_if(endpoints, [&](const auto& e) { return e.first.rfind(prefix, 0) == 0; });
    } else {
      ParticipantInfo p;
      p.name = info.info.m_participantName.to_string();
      p.guid_prefix = prefix;
      for (const auto& property : info.info.m_properties) {
        const std::string key = property.first();
        if (key == "fastdds.physical_data.host") p.host = property.second();
        if (key == "fastdds.physical_data.process") p.pid = property.second();
        if (key == "fastdds.physical_data.user") p.user = property.second();
      }
      participants[prefix] = std::move(p);
    }
    changed.notify_all();
  }

  template <typename ProxyData>
  void record(const ProxyData& data, bool writer, bool removed) {
    const std::string guid = to_string(data.guid());
    const std::lock_guard lock(mutex);
    if (removed) {
      endpoints.erase(guid);
    } else {
      EndpointRecord e;
      e.topic = data.topicName().to_string();
      e.type_name = data.typeName().to_string();
      e.writer = writer;
      e.keyed = data.topicKind() == rtps::WITH_KEY;
      e.reliable = data.m_qos.m_reliability.kind == RELIABLE_RELIABILITY_QOS;
      e.transient_local = data.m_qos.m_durability.kind != VOLATILE_DURABILITY_QOS;
      if (data.has_type_information() && data.type_information().assigned()) {
        const auto& id = data.type_information().type_information.complete().typeid_with_size().type_id();
        if (id._d() != 0) e.complete_type = id;
      }
      endpoints[guid] = std::move(e);
    }
    changed.notify_all();
  }

  void on_publisher_discovery(DomainParticipant*, rtps::WriterDiscoveryInfo&& info) override {
    record(info.info, true,
           info.status == rtps::WriterDiscoveryInfo::REMOVED_WRITER);
  }

  void on_subscriber_discovery(DomainParticipant*, rtps::ReaderDiscoveryInfo&& info) override {
    record(info.info, false,
           info.status == rtps::ReaderDiscoveryInfo::REMOVED_READER);
  }

  // TypeLookup getTypes replies: one call per (identifier, object) pair.
  void on_type_discovery(DomainParticipant*, const rtps::SampleIdentity&,
                         const eprosima::fastrtps::string_255&, const types::TypeIdentifier* identifier,
                         const types::TypeObject* object, types::DynamicType_ptr) override {
    if (identifier == nullptr || object == nullptr || !is_hashed(*identifier)) return;
    const std::lock_guard lock(mutex);
    objects[identifier_key(*identifier)] = *object;
    changed.notify_all();
  }
};

Session::Session(const SessionOptions& options) : impl_(std::make_unique<Impl>()) {
  const auto file = dds::resolve_profile_file(options.profile_file);
  dds::load_profiles(file);
  auto* factory = DomainParticipantFactory::get_instance();
  DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(options.profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw dds::ProfileError("unknown participant profile '" + options.profile + "' in '" +
                            file.string() + "'");
  }
  if (options.domain < 0 || options.domain > 232) {
    throw dds::ProfileError("DDS domain " + std::to_string(options.domain) +
                            " out of range [0, 232]");
  }
  // dozer's own types, for writers that announce no type information (all of dozer's).
  idl::register_all_type_objects();
  // The profile's QoS (never a fresh DomainParticipantQos) plus the TypeLookup client.
  qos.name(options.name);
  qos.wire_protocol().builtin.typelookup_config.use_client = true;
  impl_->participant = factory->create_participant(static_cast<DomainId_t>(options.domain), qos,
                                                   impl_.get(), StatusMask::none());
  if (impl_->participant == nullptr) {
    throw dds::ProfileError("Fast DDS could not create a participant from profile '" +
                            options.profile + "' in '" + file.string() + "'");
  }
  impl_->subscriber = impl_->participant->create_subscriber(SUBSCRIBER_QOS_DEFAULT);
}

Session::~Session() {
  if (impl_->participant != nullptr) {
    impl_->participant->set_listener(nullptr);
    impl_->participant->delete_contained_entities();
    DomainParticipantFactory::get_instance()->delete_participant(impl_->participant);
  }
}

std::vector<ParticipantInfo> Session::participants() const {
  const std::lock_guard lock(impl_->mutex);
  std::vector<ParticipantInfo> out;
  for (const auto& [prefix, p] : impl_->participants) out.push_back(p);
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
    return std::tie(a.name, a.guid_prefix) < std::tie(b.name, b.guid_prefix);
  });
  return out;
}

std::vector<TopicInfo> Session::topics() const {
  const std::lock_guard lock(impl_->mutex);
  std::map<std::string, TopicInfo> by_name;
  for (const auto& [guid, e] : impl_->endpoints) {
    TopicInfo& t = by_name[e.topic];
    t.name = e.topic;
    if (e.writer) {
      t.reliable = (t.writers == 0 || t.reliable) && e.reliable;
      t.transient_local = (t.writers == 0 || t.transient_local) && e.transient_local;
      ++t.writers;
      t.type_name = e.type_name;
      t.keyed = e.keyed;
      t.type_announced = t.type_announced || e.complete_type.has_value();
    } else {
      ++t.readers;
      if (t.type_name.empty()) t.type_name = e.type_name;
    }
  }
  std::vector<TopicInfo> out;
  for (auto& [name, t] : by_name) out.push_back(std::move(t));
  return out;
}

bool Session::wait_for_writer(const std::string& topic, std::chrono::steady_clock::time_point deadline) {
  std::unique_lock lock(impl_->mutex);
  return impl_->changed.wait_until(lock, deadline, [&] {
    return std::any_of(impl_->endpoints.begin(), impl_->endpoints.end(),
                       [&](const auto& e) { return e.second.writer && e.second.topic == topic; });
  });
}

std::optional<ResolvedTopic> Session::resolve(const std::string& topic,
                                              std::chrono::steady_clock::time_point deadline,
                                              std::string& error) {
  using clock = std::chrono::steady_clock;
  std::unique_lock lock(impl_->mutex);
  for (;;) {
    const EndpointRecord* writer = nullptr;
    const EndpointRecord* silent_writer = nullptr;  // announces no type information
    for (const auto& [guid, e] : impl_->endpoints) {
      if (!e.writer || e.topic != topic) continue;
      if (e.complete_type) writer = &e;
      else silent_writer = &e;
    }
    const bool any_writer = writer != nullptr || silent_writer != nullptr;
    // A type announced by a writer wins; otherwise (dozer's own writers, Cyclone DDS and ROS 2
    // peers announce none Fast DDS 2.9 can use) the compiled-in type registered under the name.
    if (writer == nullptr && silent_writer != nullptr) {
      const std::string key = "compiled-in " + silent_writer->type_name;
      if (auto it = impl_->graphs.find(key); it != impl_->graphs.end()) {
        return ResolvedTopic{silent_writer->type_name, silent_writer->keyed, it->second};
      }
      if (const auto id = compiled_in_type(silent_writer->type_name)) {
        BuildResult built = build_type_graph(*id, compiled_in_lookup());
        if (built.graph) {
          std::shared_ptr<const TypeGraph> graph(std::move(built.graph));
          impl_->graphs[key] = graph;
          return ResolvedTopic{silent_writer->type_name, silent_writer->keyed, graph};
        }
        error = "compiled-in type " + silent_writer->type_name + " of " + topic + ": " +
                (built.error.empty() ? std::string("nested types not registered") : built.error);
        return std::nullopt;
      }
    }
    if (writer != nullptr) {
      const std::string root_key = identifier_key(*writer->complete_type);
      if (auto it = impl_->graphs.find(root_key); it != impl_->graphs.end()) {
        return ResolvedTopic{writer->type_name, writer->keyed, it->second};
      }
      BuildResult built = build_type_graph(*writer->complete_type, [&](const types::TypeIdentifier& id) {
        auto it = impl_->objects.find(identifier_key(id));
        return it == impl_->objects.end() ? nullptr : &it->second;
      });
      if (built.graph) {
        std::shared_ptr<const TypeGraph> graph(std::move(built.graph));
        impl_->graphs[root_key] = graph;
        return ResolvedTopic{writer->type_name, writer->keyed, graph};
      }
      if (!built.error.empty()) {
        error = "type " + writer->type_name + " of " + topic + ": " + built.error;
        return std::nullopt;
      }
      // Ask the writers for what is missing; repeat a request every 500 ms until answered.
      types::TypeIdentifierSeq ask;
      const auto now = clock::now();
      for (const auto& id : built.missing) {
        auto& last = impl_->requested[identifier_key(id)];
        if (now - last > std::chrono::milliseconds(500)) {
          ask.push_back(id);
          last = now;
        }
      }
      if (!ask.empty()) {
        lock.unlock();
        impl_->participant->get_types(ask);
        lock.lock();
      }
    }
    if (clock::now() >= deadline) {
      if (!any_writer) {
        error = "no writer of " + topic + " discovered";
      } else if (writer == nullptr) {
        error = "the writers of " + topic + " announce no type information and its type " +
                silent_writer->type_name + " is not compiled into dozer-spy (see docs/spy.md)";
      } else {
        error = "type of " + topic + " not fully received from its writers (TypeLookup)";
      }
      return std::nullopt;
    }
    impl_->changed.wait_until(lock, std::min(deadline, clock::now() + std::chrono::milliseconds(100)));
  }
}

namespace {

class RawReaderImpl : public RawReader {
 public:
  RawReaderImpl(DomainParticipant* participant, Subscriber* subscriber, Topic* topic,
                RawPubSubType* type, DataReader* reader)
      : participant_(participant), subscriber_(subscriber), topic_(topic), type_(type), reader_(reader) {
    reader_->get_statuscondition().set_enabled_statuses(StatusMask::data_available());
    waitset_.attach_condition(reader_->get_statuscondition());
  }

  ~RawReaderImpl() override {
    waitset_.detach_condition(reader_->get_statuscondition());
    subscriber_->delete_datareader(reader_);
    participant_->delete_topic(topic_);
  }

  void take(std::vector<RawSample>& out, std::chrono::milliseconds timeout) override {
    if (drain(out)) return;
    ConditionSeq active;
    const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(timeout).count();
    waitset_.wait(active, eprosima::fastrtps::Duration_t(static_cast<int32_t>(ns / 1000000000),
                                                         static_cast<uint32_t>(ns % 1000000000)));
    drain(out);
  }

  uint64_t oversized() const override { return type_->oversized(); }

 private:
  bool drain(std::vector<RawSample>& out) {
    bool any = false;
    std::vector<uint8_t> bytes;
    SampleInfo info;
    while (reader_->take_next_sample(&bytes, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      RawSample s;
      s.payload = std::move(bytes);
      bytes.clear();
      s.source_stamp_ns = static_cast<int64_t>(info.source_timestamp.seconds()) * 1000000000 +
                          info.source_timestamp.nanosec();
      s.reception_stamp_ns = static_cast<int64_t>(info.reception_timestamp.seconds()) * 1000000000 +
                             info.reception_timestamp.nanosec();
      s.writer_guid = to_string(info.sample_identity.writer_guid());
      s.sequence = info.sample_identity.sequence_number().to64long();
      static constexpr char kHex[] = "0123456789abcdef";
      for (std::size_t i = 0; i < 16; ++i) {
        const unsigned byte = info.instance_handle.value[i];
        s.instance += kHex[byte >> 4];
        s.instance += kHex[byte & 0x0fu];
      }
      out.push_back(std::move(s));
      any = true;
    }
    return any;
  }

  DomainParticipant* participant_;
  Subscriber* subscriber_;
  Topic* topic_;
  RawPubSubType* type_;
  DataReader* reader_;
  WaitSet waitset_;
};

class RawWriterImpl : public RawWriter {
 public:
  RawWriterImpl(Publisher* publisher, DomainParticipant* participant, Topic* topic, DataWriter* writer)
      : publisher_(publisher), participant_(participant), topic_(topic), writer_(writer) {}
  ~RawWriterImpl() override {
    publisher_->delete_datawriter(writer_);
    participant_->delete_publisher(publisher_);
    participant_->delete_topic(topic_);
  }
  bool write(const std::vector<uint8_t>& payload) override {
    return writer_->write(const_cast<std::vector<uint8_t>*>(&payload));
  }
  int matched() const override {
    PublicationMatchedStatus s;
    writer_->get_publication_matched_status(s);
    return s.current_count;
  }

 private:
  Publisher* publisher_;
  DomainParticipant* participant_;
  Topic* topic_;
  DataWriter* writer_;
};

}  // namespace

std::unique_ptr<RawWriter> Session::publish(const std::string& topic, const std::string& type_name,
                                            bool keyed, const std::string& qos_profile,
                                            bool reliable, bool transient_local) {
  DomainParticipant* p = impl_->participant;
  if (p->find_type(type_name).empty()) {
    TypeSupport type(new RawPubSubType(type_name, keyed, 64u << 20));
    if (type.register_type(p) != ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("cannot register raw type " + type_name);
    }
  }
  Publisher* publisher = p->create_publisher(PUBLISHER_QOS_DEFAULT);
  if (publisher == nullptr) throw std::runtime_error("cannot create a publisher");
  DataWriterQos qos = publisher->get_default_datawriter_qos();
  if (qos_profile.empty()) {
    qos.reliability().kind = reliable ? RELIABLE_RELIABILITY_QOS : BEST_EFFORT_RELIABILITY_QOS;
    qos.durability().kind = transient_local ? TRANSIENT_LOCAL_DURABILITY_QOS : VOLATILE_DURABILITY_QOS;
  } else if (publisher->get_datawriter_qos_from_profile(qos_profile, qos) != ReturnCode_t::RETCODE_OK) {
    p->delete_publisher(publisher);
    throw dds::ProfileError("no data_writer profile '" + qos_profile + "' for " + topic);
  }
  Topic* t = p->create_topic(topic, type_name, TOPIC_QOS_DEFAULT);
  if (t == nullptr) {
    p->delete_publisher(publisher);
    throw std::runtime_error("cannot create topic " + topic);
  }
  DataWriter* writer = publisher->create_datawriter(t, qos);
  if (writer == nullptr) {
    p->delete_topic(t);
    p->delete_publisher(publisher);
    throw std::runtime_error("cannot create a writer of " + topic);
  }
  return std::make_unique<RawWriterImpl>(publisher, p, t, writer);
}

std::unique_ptr<RawReader> Session::subscribe(const std::string& topic, const std::string& type_name,
                                              bool keyed, std::size_t max_sample_bytes) {
  auto* raw = new RawPubSubType(type_name, keyed, max_sample_bytes);
  // dozer's TypeObjects are registered in this process (compiled-in types): without this Fast DDS
  // would announce the reader's type information, which Cyclone DDS 0.10 peers reject along with
  // the reader (docs/interop.md).
  raw->auto_fill_type_information(false);
  raw->auto_fill_type_object(false);
  TypeSupport type(raw);
  DomainParticipant* p = impl_->participant;
  if (p->find_type(type_name).empty() && type.register_type(p) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("cannot register raw type " + type_name);
  }
  // A type registered earlier under this name (another subscription) is reused.
  auto* registered = dynamic_cast<RawPubSubType*>(p->find_type(type_name).get());
  if (registered == nullptr) throw std::runtime_error("type " + type_name + " already taken");

  bool all_reliable = true;
  bool all_transient = true;
  bool any = false;
  {
    const std::lock_guard lock(impl_->mutex);
    for (const auto& [guid, e] : impl_->endpoints) {
      if (!e.writer || e.topic != topic) continue;
      any = true;
      all_reliable = all_reliable && e.reliable;
      all_transient = all_transient && e.transient_local;
    }
  }
  Topic* t = p->create_topic(topic, type_name, TOPIC_QOS_DEFAULT);
  if (t == nullptr) throw std::runtime_error("cannot create topic " + topic);
  DataReaderQos qos;
  if (impl_->subscriber->get_datareader_qos_from_profile("spy", qos) != ReturnCode_t::RETCODE_OK) {
    qos = impl_->subscriber->get_default_datareader_qos();
  }
  // Keyed topics: the writers' key hash with every sample (inline QoS), so an instance is the
  // writer's (e.g. one map tile), not a hash of the whole payload. Without it every changed tile
  // became a new instance, the 11th was refused (REJECTED_BY_INSTANCES_LIMIT) and, the reader
  // being reliable, never acknowledged: the writer resent it forever and nothing after it was
  // delivered (in-order) -- the echo of rt/dozer/map/tiles stalled after ~10 samples.
  if (keyed) qos.expects_inline_qos(true);
  if (any && all_reliable) qos.reliability().kind = RELIABLE_RELIABILITY_QOS;
  if (any && all_reliable && all_transient) qos.durability().kind = TRANSIENT_LOCAL_DURABILITY_QOS;
  DataReader* reader = impl_->subscriber->create_datareader(t, qos);
  if (reader == nullptr) {
    p->delete_topic(t);
    throw std::runtime_error("cannot create a reader of " + topic);
  }
  return std::make_unique<RawReaderImpl>(p, impl_->subscriber, t, registered, reader);
}

}  // namespace dozer::spy
