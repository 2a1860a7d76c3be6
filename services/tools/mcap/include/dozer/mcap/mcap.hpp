#pragma once
// dozer::mcap — an MCAP (https://mcap.dev/spec, major version 0) writer and a streaming reader,
// written from the specification. Pure file I/O: no DDS, no dozer types.
//
// File layout the writer produces (docs/spy.md "File layout"):
//   Magic Header
//   { Chunk(Schema* Channel* Message*) MessageIndex* }*        data section, one chunk at a time
//   DataEnd(data_section_crc)
//   Schema* Channel* Statistics ChunkIndex*                   summary section, grouped by opcode
//   SummaryOffset*                                            one per group
//   Footer(summary_start, summary_offset_start, summary_crc) Magic
// A Schema / Channel record is written into the chunk that is open when it is added, so a
// streaming reader meets it before the first message that uses it. Each chunk is written with
// its message indexes and flushed to the OS as soon as it is full (chunk_bytes) or old
// (chunk_age_ns of log time): a recorder killed with SIGKILL leaves a file whose complete chunks
// a lenient / streaming reader reads; only the open chunk is lost. Memory is bounded by one
// chunk (uncompressed + compressed) plus the schemas, channels and the chunk index.
// Times are nanoseconds (the spy uses ns since the Unix epoch). CRCs are CRC-32 (ISO-HDLC, as
// zlib: reflected 0xEDB88320, init and final xor 0xFFFFFFFF), as the specification asks.

#include <cstdint>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace dozer::mcap {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// CRC-32 (zlib); crc32("123456789") = 0xCBF43926. Continue with crc32(data, previous).
uint32_t crc32(std::span<const uint8_t> data, uint32_t previous = 0);

enum class Compression { kNone, kZstd, kLz4 };  // kLz4: the LZ4 frame format, as MCAP names "lz4"
const char* compression_name(Compression c);  // "", "zstd" or "lz4", as in the Chunk record

struct WriterOptions {
  std::string profile = "ros2";           // Header.profile
  std::string library = "dozer-mcap";     // Header.library
  Compression compression = Compression::kZstd;
  int zstd_level = 3;
  uint64_t chunk_bytes = 4u << 20;        // [B] uncompressed records per chunk (memory bound)
  uint64_t chunk_age_ns = 1'000'000'000;  // [ns] of log time: a chunk older than this is written
};

struct Schema {
  uint16_t id = 0;
  std::string name;      // e.g. "sensor_msgs/msg/PointCloud2"
  std::string encoding;  // e.g. "ros2idl"
  std::string data;      // the schema text
};

struct Channel {
  uint16_t id = 0;
  uint16_t schema_id = 0;
  std::string topic;
  std::string message_encoding;  // e.g. "cdr"
  std::map<std::string, std::string> metadata;
};

struct Message {
  uint16_t channel_id = 0;
  uint32_t sequence = 0;
  uint64_t log_time = 0;      // [ns] when the recorder received it
  uint64_t publish_time = 0;  // [ns] the writer's source timestamp
  std::span<const uint8_t> data;
};

struct Statistics {
  uint64_t message_count = 0;
  uint16_t schema_count = 0;
  uint32_t channel_count = 0;
  uint32_t chunk_count = 0;
  uint64_t message_start_time = 0;
  uint64_t message_end_time = 0;
  std::map<uint16_t, uint64_t> channel_message_counts;
};

// Writes one file. Not thread-safe. Throws Error on I/O failure.
class Writer {
 public:
  Writer(const std::string& path, const WriterOptions& options);
  ~Writer();  // close(), errors swallowed
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  uint16_t add_schema(const std::string& name, const std::string& encoding, const std::string& data);
  uint16_t add_channel(uint16_t schema_id, const std::string& topic,
                       const std::string& message_encoding,
                       const std::map<std::string, std::string>& metadata = {});
  void write(const Message& message);
  // Writes the open chunk if its first message is older than chunk_age_ns at `now_ns` (the
  // recorder calls it when idle, so a killed recorder loses at most that much).
  void flush_if_older(uint64_t now_ns);
  // Writes the open chunk, DataEnd, summary and footer. Idempotent.
  void close();

  const Statistics& statistics() const { return stats_; }
  uint64_t bytes_written() const { return offset_; }       // file size so far
  uint64_t open_chunk_bytes() const { return chunk_.size(); }
  const std::string& path() const { return path_; }

 private:
  void put(std::span<const uint8_t> bytes, bool data_section);
  void flush_chunk();

  std::string path_;
  WriterOptions options_;
  std::FILE* file_ = nullptr;
  uint64_t offset_ = 0;
  uint32_t data_crc_ = 0;
  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  Statistics stats_;
  // The open chunk.
  std::vector<uint8_t> chunk_;
  uint64_t chunk_start_ = 0, chunk_end_ = 0;
  bool chunk_has_messages_ = false;
  std::map<uint16_t, std::vector<std::pair<uint64_t, uint64_t>>> chunk_index_;  // (time, offset)
  std::vector<uint8_t> chunk_indexes_;  // ChunkIndex records for the summary
  std::vector<uint8_t> compressed_;
  bool closed_ = false;
};

// Splits a recording into numbered files (BASE_000.mcap, BASE_001.mcap, ...) by size or by
// duration of log time; every file is complete on its own (schemas and channels repeated). With
// neither limit set it writes exactly `path`.
struct SplitOptions {
  uint64_t max_bytes = 0;     // [B] 0: no size limit
  uint64_t max_duration_ns = 0;  // [ns] 0: no time limit
};

class SplitWriter {
 public:
  SplitWriter(std::string path, WriterOptions options, SplitOptions split);
  ~SplitWriter() = default;
  uint16_t add_schema(const std::string& name, const std::string& encoding, const std::string& data);
  uint16_t add_channel(uint16_t schema_id, const std::string& topic,
                       const std::string& message_encoding,
                       const std::map<std::string, std::string>& metadata = {});
  void write(const Message& message);
  void flush_if_older(uint64_t now_ns) { writer_->flush_if_older(now_ns); }
  void close();
  const std::vector<std::string>& files() const { return files_; }
  uint64_t messages() const { return messages_; }
  uint64_t bytes() const;  // all files so far

 private:
  void open_next();

  std::string path_;
  WriterOptions options_;
  SplitOptions split_;
  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  std::unique_ptr<Writer> writer_;
  std::vector<std::string> files_;
  uint64_t closed_bytes_ = 0;
  uint64_t file_start_time_ = 0;
  bool file_has_messages_ = false;
  uint64_t messages_ = 0;
};

// Streaming reader: walks the data section record by record, decompressing one chunk at a time
// and checking its CRC. Stops without error at a truncated record at the end (a killed
// recorder's file) and reports it.
struct ReadVisitor {
  std::function<void(const Schema&)> schema;
  std::function<void(const Channel&)> channel;
  std::function<void(const Message&)> message;  // data valid during the call only
};

struct ReadResult {
  bool ok = false;             // the file could be read up to its end or its truncation
  bool truncated = false;      // ended inside a record, or without DataEnd / footer
  bool has_summary = false;    // DataEnd, summary and footer present (a cleanly closed file)
  bool summary_crc_ok = false;
  bool data_crc_ok = false;
  std::string error;           // why !ok
  uint64_t messages = 0;
  uint64_t chunks = 0;
  Statistics statistics;       // from the summary, when has_summary
};

ReadResult read_file(const std::string& path, const ReadVisitor& visitor);

}  // namespace dozer::mcap
