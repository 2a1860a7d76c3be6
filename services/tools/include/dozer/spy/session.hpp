#pragma once
// dozer-spy's DDS side: one participant (from the XML profile, TypeLookup client enabled) that
// records discovered participants, writers and readers, fetches the TypeObjects of a topic's type
// from its writers, and subscribes to any topic as raw serialized payloads.
//
// Type information: a writer may announce the TypeInformation of its type in discovery (the
// writer side must register its TypeObjects under the registered type name, leave
// auto_fill_type_object off and run the TypeLookup server — see docs/spy.md). The spy then asks
// for the complete TypeObject of the type and of every nested struct by hash (TypeLookup
// getTypes) until the whole type is known. A writer that announces none (every dozer writer:
// Cyclone DDS 0.10 rejects Fast DDS 2.9's type information, docs/interop.md) is decoded with the
// TypeObject compiled into this process under its type name (dozer::idl, registered by Session). No DynamicType or DynamicData is built: samples are decoded by cdr_json.

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dozer/spy/type_model.hpp"

namespace dozer::spy {

struct SessionOptions {
  int domain = 42;
  std::string profile_file;  // empty: --profile-file / $DOZER_FASTDDS_PROFILE / loopback.xml
  std::string profile = "dozer_participant";
  std::string name = "dozer-spy";
};

struct ParticipantInfo {
  std::string name;
  std::string guid_prefix;  // "01.0f.78.fd.b3.43.69.8d.00.00.00.00"
  std::string host;         // Fast DDS physical-data property (host id), empty if not announced
  std::string pid;
  std::string user;
};

struct TopicInfo {
  std::string name;
  std::string type_name;  // of its writers (or readers when it has none)
  int writers = 0;
  int readers = 0;
  bool type_announced = false;  // some writer announced TypeInformation
  bool keyed = false;           // WITH_KEY topic (e.g. MapTile's tile_ix, tile_iy)
  bool reliable = false;        // every writer offers reliable
  bool transient_local = false; // every writer offers transient-local (or more)
};

struct RawSample {
  std::vector<uint8_t> payload;  // encapsulation header included
  int64_t source_stamp_ns = 0;   // writer's source timestamp
  int64_t reception_stamp_ns = 0;  // when this participant received it (ns since the Unix epoch)
  std::string writer_guid;
  uint64_t sequence = 0;
  std::string instance;  // the DDS instance handle (hex); keyed topics: one per key, e.g. a tile
};

// A reader of one topic that keeps every sample as its serialized bytes.
class RawReader {
 public:
  virtual ~RawReader() = default;
  // Appends the samples that arrive within `timeout` (returns as soon as some are there).
  virtual void take(std::vector<RawSample>& out, std::chrono::milliseconds timeout) = 0;
  // Samples dropped because they exceeded the size limit.
  virtual uint64_t oversized() const = 0;
};

// A writer of one topic that publishes serialized bytes as they are (encapsulation included).
class RawWriter {
 public:
  virtual ~RawWriter() = default;
  // False when Fast DDS refused the sample (e.g. too large, history full).
  virtual bool write(const std::vector<uint8_t>& payload) = 0;
  virtual int matched() const = 0;  // readers currently matched
};

struct ResolvedTopic {
  std::string type_name;
  bool keyed = false;
  std::shared_ptr<const TypeGraph> graph;  // root(): the sample type
};

class Session {
 public:
  // Throws dds::ProfileError (bad file, unknown profile, bad domain).
  explicit Session(const SessionOptions& options);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  std::vector<ParticipantInfo> participants() const;  // sorted by name, then GUID
  std::vector<TopicInfo> topics() const;              // sorted by name

  // Waits until a writer of `topic` is known and the type it announces is fully resolved.
  // nullopt at the deadline, with the reason in `error`.
  std::optional<ResolvedTopic> resolve(const std::string& topic,
                                       std::chrono::steady_clock::time_point deadline,
                                       std::string& error);

  // Raw subscription; QoS from the XML "spy" reader profile, made reliable / transient-local
  // when every known writer of the topic offers it (so late joiners see latched samples).
  // Keyed topics: the reader expects inline QoS, so each sample carries its writer's key hash
  // (docs/spy.md "Keyed topics").
  std::unique_ptr<RawReader> subscribe(const std::string& topic, const std::string& type_name,
                                       bool keyed, std::size_t max_sample_bytes = 64u << 20);

  // Raw publication under `type_name` with the XML data_writer profile `qos_profile` (e.g.
  // "lidar_points"); throws dds::ProfileError when the profile is unknown. An empty profile:
  // the default writer QoS with the given reliability and durability. A keyed topic's
  // instance is then one per distinct payload (the raw type cannot find the key members).
  std::unique_ptr<RawWriter> publish(const std::string& topic, const std::string& type_name,
                                     bool keyed, const std::string& qos_profile,
                                     bool reliable = false, bool transient_local = false);

  // Waits until at least one writer is known for the topic (or the deadline passes).
  bool wait_for_writer(const std::string& topic, std::chrono::steady_clock::time_point deadline);

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace dozer::spy
