#include "dozer/mcap/mcap.hpp"

#include <lz4frame.h>
#include <zstd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <filesystem>

namespace dozer::mcap {

namespace {

constexpr std::array<uint8_t, 8> kMagic = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

enum Op : uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kStatistics = 0x0B,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

const std::array<uint32_t, 256>& crc_table() {
  static const std::array<uint32_t, 256> table = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  return table;
}

// Little-endian builders of record fields (the specification's primitive encodings).
struct Out {
  std::vector<uint8_t>& b;
  void u8(uint8_t v) { b.push_back(v); }
  void u16(uint16_t v) { le(v, 2); }
  void u32(uint32_t v) { le(v, 4); }
  void u64(uint64_t v) { le(v, 8); }
  void le(uint64_t v, int n) {
    for (int i = 0; i < n; ++i) b.push_back(static_cast<uint8_t>(v >> (8 * i)));
  }
  void str(const std::string& s) {
    u32(static_cast<uint32_t>(s.size()));
    b.insert(b.end(), s.begin(), s.end());
  }
  void bytes(std::span<const uint8_t> s) { b.insert(b.end(), s.begin(), s.end()); }
  // Opens a record: opcode and a length placeholder; returns where the content starts.
  std::size_t open(uint8_t op) {
    u8(op);
    u64(0);
    return b.size();
  }
  void close(std::size_t content_start) {
    const uint64_t len = b.size() - content_start;
    for (int i = 0; i < 8; ++i) b[content_start - 8 + i] = static_cast<uint8_t>(len >> (8 * i));
  }
  // uint32 byte-length prefixed group (Map / Array): returns the placeholder position.
  std::size_t open_group() {
    u32(0);
    return b.size();
  }
  void close_group(std::size_t start) {
    const uint32_t len = static_cast<uint32_t>(b.size() - start);
    for (int i = 0; i < 4; ++i) b[start - 4 + i] = static_cast<uint8_t>(len >> (8 * i));
  }
};

void schema_record(std::vector<uint8_t>& b, const Schema& s) {
  Out o{b};
  const auto at = o.open(kSchema);
  o.u16(s.id);
  o.str(s.name);
  o.str(s.encoding);
  o.str(s.data);  // uint32 length-prefixed bytes
  o.close(at);
}

void channel_record(std::vector<uint8_t>& b, const Channel& c) {
  Out o{b};
  const auto at = o.open(kChannel);
  o.u16(c.id);
  o.u16(c.schema_id);
  o.str(c.topic);
  o.str(c.message_encoding);
  const auto m = o.open_group();
  for (const auto& [k, v] : c.metadata) {
    o.str(k);
    o.str(v);
  }
  o.close_group(m);
  o.close(at);
}

}  // namespace

uint32_t crc32(std::span<const uint8_t> data, uint32_t previous) {
  const auto& t = crc_table();
  uint32_t c = previous ^ 0xFFFFFFFFu;
  for (const uint8_t byte : data) c = t[(c ^ byte) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

const char* compression_name(Compression c) {
  switch (c) {
    case Compression::kZstd: return "zstd";
    case Compression::kLz4: return "lz4";
    case Compression::kNone: break;
  }
  return "";
}

// ---- Writer ----

Writer::Writer(const std::string& path, const WriterOptions& options)
    : path_(path), options_(options) {
  file_ = std::fopen(path.c_str(), "wb");
  if (file_ == nullptr) throw Error("cannot create " + path + ": " + std::strerror(errno));
  std::vector<uint8_t> b;
  Out o{b};
  o.bytes(kMagic);
  const auto at = o.open(kHeader);
  o.str(options_.profile);
  o.str(options_.library);
  o.close(at);
  put(b, true);
  std::fflush(file_);
}

Writer::~Writer() {
  try {
    close();
  } catch (const std::exception&) {
  }
}

void Writer::put(std::span<const uint8_t> bytes, bool data_section) {
  if (!bytes.empty() && std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size()) {
    throw Error("write to " + path_ + " failed: " + std::strerror(errno));
  }
  if (data_section) data_crc_ = crc32(bytes, data_crc_);
  offset_ += bytes.size();
}

uint16_t Writer::add_schema(const std::string& name, const std::string& encoding,
                            const std::string& data) {
  if (schemas_.size() >= 65535) throw Error("too many schemas");
  Schema s{static_cast<uint16_t>(schemas_.size() + 1), name, encoding, data};  // 0 = no schema
  schema_record(chunk_, s);
  schemas_.push_back(std::move(s));
  stats_.schema_count = static_cast<uint16_t>(schemas_.size());
  return schemas_.back().id;
}

uint16_t Writer::add_channel(uint16_t schema_id, const std::string& topic,
                             const std::string& message_encoding,
                             const std::map<std::string, std::string>& metadata) {
  if (channels_.size() >= 65535) throw Error("too many channels");
  if (schema_id > schemas_.size()) throw Error("channel " + topic + ": unknown schema id");
  Channel c{static_cast<uint16_t>(channels_.size()), schema_id, topic, message_encoding, metadata};
  channel_record(chunk_, c);
  channels_.push_back(std::move(c));
  stats_.channel_count = static_cast<uint32_t>(channels_.size());
  stats_.channel_message_counts[channels_.back().id] = 0;
  return channels_.back().id;
}

void Writer::write(const Message& m) {
  if (closed_) throw Error("write after close");
  if (m.channel_id >= channels_.size()) throw Error("message on an unknown channel");
  if (chunk_has_messages_ && (chunk_.size() >= options_.chunk_bytes ||
                              m.log_time > chunk_start_ + options_.chunk_age_ns)) {
    flush_chunk();
  }
  chunk_index_[m.channel_id].emplace_back(m.log_time, chunk_.size());
  Out o{chunk_};
  const auto at = o.open(kMessage);
  o.u16(m.channel_id);
  o.u32(m.sequence);
  o.u64(m.log_time);
  o.u64(m.publish_time);
  o.bytes(m.data);
  o.close(at);
  if (!chunk_has_messages_ || m.log_time < chunk_start_) chunk_start_ = m.log_time;
  if (!chunk_has_messages_ || m.log_time > chunk_end_) chunk_end_ = m.log_time;
  chunk_has_messages_ = true;
  if (stats_.message_count == 0 || m.log_time < stats_.message_start_time) {
    stats_.message_start_time = m.log_time;
  }
  if (stats_.message_count == 0 || m.log_time > stats_.message_end_time) {
    stats_.message_end_time = m.log_time;
  }
  ++stats_.message_count;
  ++stats_.channel_message_counts[m.channel_id];
  if (chunk_.size() >= options_.chunk_bytes) flush_chunk();
}

void Writer::flush_if_older(uint64_t now_ns) {
  if (!closed_ && chunk_has_messages_ && now_ns > chunk_start_ + options_.chunk_age_ns) flush_chunk();
}

void Writer::flush_chunk() {
  if (chunk_.empty()) return;
  const uint64_t uncompressed_size = chunk_.size();
  const uint32_t uncompressed_crc = crc32(chunk_);
  std::span<const uint8_t> payload = chunk_;
  if (options_.compression == Compression::kZstd) {
    compressed_.resize(ZSTD_compressBound(chunk_.size()));
    const std::size_t n = ZSTD_compress(compressed_.data(), compressed_.size(), chunk_.data(),
                                        chunk_.size(), options_.zstd_level);
    if (ZSTD_isError(n)) throw Error(std::string("zstd: ") + ZSTD_getErrorName(n));
    payload = std::span<const uint8_t>(compressed_.data(), n);
  } else if (options_.compression == Compression::kLz4) {
    LZ4F_preferences_t prefs{};
    prefs.frameInfo.contentSize = chunk_.size();
    compressed_.resize(LZ4F_compressFrameBound(chunk_.size(), &prefs));
    const std::size_t n = LZ4F_compressFrame(compressed_.data(), compressed_.size(), chunk_.data(),
                                             chunk_.size(), &prefs);
    if (LZ4F_isError(n)) throw Error(std::string("lz4: ") + LZ4F_getErrorName(n));
    payload = std::span<const uint8_t>(compressed_.data(), n);
  }
  const uint64_t start_time = chunk_has_messages_ ? chunk_start_ : 0;
  const uint64_t end_time = chunk_has_messages_ ? chunk_end_ : 0;

  std::vector<uint8_t> b;
  b.reserve(payload.size() + 64);
  Out o{b};
  const auto at = o.open(kChunk);
  o.u64(start_time);
  o.u64(end_time);
  o.u64(uncompressed_size);
  o.u32(uncompressed_crc);
  o.str(compression_name(options_.compression));
  o.u64(payload.size());
  o.bytes(payload);
  o.close(at);
  const uint64_t chunk_offset = offset_;
  const uint64_t chunk_length = b.size();

  // Message indexes right after the chunk, one per channel with messages in it.
  std::vector<uint8_t> idx;
  Out oi{idx};
  std::map<uint16_t, uint64_t> index_offsets;
  for (const auto& [channel, entries] : chunk_index_) {
    index_offsets[channel] = chunk_offset + chunk_length + idx.size();
    const auto r = oi.open(kMessageIndex);
    oi.u16(channel);
    const auto g = oi.open_group();
    for (const auto& [time, off] : entries) {
      oi.u64(time);
      oi.u64(off);
    }
    oi.close_group(g);
    oi.close(r);
  }
  put(b, true);
  put(idx, true);
  std::fflush(file_);  // a killed recorder keeps every chunk written so far

  Out oc{chunk_indexes_};
  const auto ci = oc.open(kChunkIndex);
  oc.u64(start_time);
  oc.u64(end_time);
  oc.u64(chunk_offset);
  oc.u64(chunk_length);
  const auto g = oc.open_group();
  for (const auto& [channel, off] : index_offsets) {
    oc.u16(channel);
    oc.u64(off);
  }
  oc.close_group(g);
  oc.u64(idx.size());
  oc.str(compression_name(options_.compression));
  oc.u64(payload.size());
  oc.u64(uncompressed_size);
  oc.close(ci);

  ++stats_.chunk_count;
  chunk_.clear();
  chunk_index_.clear();
  chunk_has_messages_ = false;
  if (compressed_.capacity() > 2 * options_.chunk_bytes + (1u << 20)) {
    std::vector<uint8_t>().swap(compressed_);  // an outsized message's buffer is not kept
  }
}

void Writer::close() {
  if (closed_ || file_ == nullptr) return;
  closed_ = true;
  flush_chunk();
  {
    std::vector<uint8_t> b;
    Out o{b};
    const auto at = o.open(kDataEnd);
    o.u32(data_crc_);
    o.close(at);
    put(b, false);
  }
  const uint64_t summary_start = offset_;
  std::vector<uint8_t> summary;
  struct Group {
    uint8_t op;
    uint64_t start, length;
  };
  std::vector<Group> groups;
  auto group = [&](uint8_t op, auto&& write) {
    const uint64_t start = summary.size();
    write();
    if (summary.size() > start) groups.push_back({op, summary_start + start, summary.size() - start});
  };
  group(kSchema, [&] {
    for (const auto& s : schemas_) schema_record(summary, s);
  });
  group(kChannel, [&] {
    for (const auto& c : channels_) channel_record(summary, c);
  });
  group(kStatistics, [&] {
    Out o{summary};
    const auto at = o.open(kStatistics);
    o.u64(stats_.message_count);
    o.u16(stats_.schema_count);
    o.u32(stats_.channel_count);
    o.u32(0);  // attachments
    o.u32(0);  // metadata
    o.u32(stats_.chunk_count);
    o.u64(stats_.message_start_time);
    o.u64(stats_.message_end_time);
    const auto g = o.open_group();
    for (const auto& [channel, n] : stats_.channel_message_counts) {
      o.u16(channel);
      o.u64(n);
    }
    o.close_group(g);
    o.close(at);
  });
  group(kChunkIndex, [&] { summary.insert(summary.end(), chunk_indexes_.begin(), chunk_indexes_.end()); });
  const uint64_t summary_offset_start = summary_start + summary.size();
  {
    Out o{summary};
    for (const auto& g : groups) {
      const auto at = o.open(kSummaryOffset);
      o.u8(g.op);
      o.u64(g.start);
      o.u64(g.length);
      o.close(at);
    }
    // Footer: the summary CRC covers the summary, the summary offsets and the footer's fields up
    // to (not including) the CRC itself.
    o.u8(kFooter);
    o.u64(8 + 8 + 4);  // the length must be in place before the CRC is taken
    o.u64(summary_start);
    o.u64(summary_offset_start);
    o.u32(crc32(summary));
    o.bytes(kMagic);
  }
  put(summary, false);
  const bool flushed = std::fflush(file_) == 0;
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!flushed || !closed) throw Error("closing " + path_ + " failed: " + std::strerror(errno));
}

// ---- SplitWriter ----

SplitWriter::SplitWriter(std::string path, WriterOptions options, SplitOptions split)
    : path_(std::move(path)), options_(std::move(options)), split_(split) {
  open_next();
}

void SplitWriter::open_next() {
  if (writer_) {
    writer_->close();
    closed_bytes_ += writer_->bytes_written();
  }
  std::string name = path_;
  if (split_.max_bytes > 0 || split_.max_duration_ns > 0) {
    std::filesystem::path p(path_);
    const std::string ext = p.has_extension() ? p.extension().string() : std::string(".mcap");
    char n[16];
    std::snprintf(n, sizeof n, "_%03zu", files_.size());
    name = (p.parent_path() / (p.stem().string() + n + ext)).string();
  }
  writer_ = std::make_unique<Writer>(name, options_);
  files_.push_back(name);
  for (const auto& s : schemas_) writer_->add_schema(s.name, s.encoding, s.data);
  for (const auto& c : channels_) writer_->add_channel(c.schema_id, c.topic, c.message_encoding, c.metadata);
  file_has_messages_ = false;
}

uint16_t SplitWriter::add_schema(const std::string& name, const std::string& encoding,
                                 const std::string& data) {
  const uint16_t id = writer_->add_schema(name, encoding, data);
  schemas_.push_back({id, name, encoding, data});
  return id;
}

uint16_t SplitWriter::add_channel(uint16_t schema_id, const std::string& topic,
                                  const std::string& message_encoding,
                                  const std::map<std::string, std::string>& metadata) {
  const uint16_t id = writer_->add_channel(schema_id, topic, message_encoding, metadata);
  channels_.push_back({id, schema_id, topic, message_encoding, metadata});
  return id;
}

void SplitWriter::write(const Message& m) {
  if (file_has_messages_ &&
      ((split_.max_bytes > 0 && writer_->bytes_written() + writer_->open_chunk_bytes() >= split_.max_bytes) ||
       (split_.max_duration_ns > 0 && m.log_time >= file_start_time_ + split_.max_duration_ns))) {
    open_next();
  }
  if (!file_has_messages_) file_start_time_ = m.log_time;
  file_has_messages_ = true;
  writer_->write(m);
  ++messages_;
}

void SplitWriter::close() {
  if (writer_) writer_->close();
}

uint64_t SplitWriter::bytes() const {
  return closed_bytes_ + (writer_ ? writer_->bytes_written() : 0);
}

// ---- Reader ----

namespace {

struct In {
  const uint8_t* p;
  const uint8_t* end;
  bool ok = true;
  bool need(std::size_t n) {
    if (!ok || static_cast<std::size_t>(end - p) < n) ok = false;
    return ok;
  }
  uint64_t le(int n) {
    if (!need(static_cast<std::size_t>(n))) return 0;
    uint64_t v = 0;
    for (int i = 0; i < n; ++i) v |= static_cast<uint64_t>(p[i]) << (8 * i);
    p += n;
    return v;
  }
  uint8_t u8() { return static_cast<uint8_t>(le(1)); }
  uint16_t u16() { return static_cast<uint16_t>(le(2)); }
  uint32_t u32() { return static_cast<uint32_t>(le(4)); }
  uint64_t u64() { return le(8); }
  std::string str() {
    const uint32_t n = u32();
    if (!need(n)) return {};
    std::string s(reinterpret_cast<const char*>(p), n);
    p += n;
    return s;
  }
};

// Parses the records of a data-section stretch (a decompressed chunk, or a whole file's data).
bool parse_schema(In& in, Schema& s) {
  s.id = in.u16();
  s.name = in.str();
  s.encoding = in.str();
  s.data = in.str();
  return in.ok;
}

bool parse_channel(In& in, Channel& c) {
  c.id = in.u16();
  c.schema_id = in.u16();
  c.topic = in.str();
  c.message_encoding = in.str();
  const uint32_t len = in.u32();
  if (!in.need(len)) return false;
  In m{in.p, in.p + len};
  while (m.ok && m.p < m.end) {
    std::string k = m.str();
    std::string v = m.str();
    if (m.ok) c.metadata[k] = v;
  }
  in.p += len;
  return m.ok;
}

// Visits the records in [p, end): schema, channel, message. False with `error` on a bad record.
bool visit_records(const uint8_t* p, const uint8_t* end, const ReadVisitor& v, uint64_t& messages,
                   std::string& error) {
  In in{p, end};
  while (in.p < in.end) {
    const uint8_t op = in.u8();
    const uint64_t len = in.u64();
    if (!in.ok || static_cast<uint64_t>(in.end - in.p) < len) {
      error = "record overruns its chunk";
      return false;
    }
    In r{in.p, in.p + len};
    if (op == kSchema) {
      Schema s;
      if (!parse_schema(r, s)) return error = "bad schema record", false;
      if (v.schema) v.schema(s);
    } else if (op == kChannel) {
      Channel c;
      if (!parse_channel(r, c)) return error = "bad channel record", false;
      if (v.channel) v.channel(c);
    } else if (op == kMessage) {
      Message m;
      m.channel_id = r.u16();
      m.sequence = r.u32();
      m.log_time = r.u64();
      m.publish_time = r.u64();
      if (!r.ok) return error = "bad message record", false;
      m.data = std::span<const uint8_t>(r.p, r.end);
      ++messages;
      if (v.message) v.message(m);
    }
    in.p += len;
  }
  return true;
}

}  // namespace

ReadResult read_file(const std::string& path, const ReadVisitor& visitor) {
  ReadResult result;
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    result.error = "cannot open " + path + ": " + std::strerror(errno);
    return result;
  }
  struct Closer {
    std::FILE* f;
    ~Closer() { std::fclose(f); }
  } closer{f};
  std::array<uint8_t, 8> magic{};
  if (std::fread(magic.data(), 1, 8, f) != 8 || magic != kMagic) {
    result.error = path + " is not an MCAP file (magic)";
    return result;
  }
  uint32_t data_crc = crc32(magic);
  std::vector<uint8_t> record, plain;
  bool in_data = true;
  uint64_t summary_start = 0;
  uint32_t summary_crc = 0;
  bool footer = false;
  for (;;) {
    std::array<uint8_t, 9> head{};
    const std::size_t got = std::fread(head.data(), 1, 9, f);
    if (got == 0) break;
    if (got < 9) {
      result.truncated = true;
      break;
    }
    In h{head.data(), head.data() + 9};
    const uint8_t op = h.u8();
    const uint64_t len = h.u64();
    if (len > (uint64_t{1} << 34)) {
      result.error = "record of " + std::to_string(len) + " bytes";
      return result;
    }
    record.resize(len);
    if (std::fread(record.data(), 1, len, f) != len) {
      result.truncated = true;
      break;
    }
    if (op == kDataEnd) {
      In r{record.data(), record.data() + record.size()};
      const uint32_t stored = r.u32();
      result.data_crc_ok = stored == 0 || stored == data_crc;
      in_data = false;
      summary_start = static_cast<uint64_t>(std::ftell(f));
      continue;
    }
    if (in_data) {
      data_crc = crc32(head, data_crc);
      data_crc = crc32(record, data_crc);
    } else if (op != kFooter) {
      summary_crc = crc32(head, summary_crc);
      summary_crc = crc32(record, summary_crc);
    }
    In r{record.data(), record.data() + record.size()};
    if (op == kChunk && in_data) {
      r.u64();
      r.u64();
      const uint64_t uncompressed_size = r.u64();
      const uint32_t crc = r.u32();
      const std::string compression = r.str();
      const uint64_t n = r.u64();
      if (!r.need(n) || uncompressed_size > (uint64_t{1} << 34)) {
        result.error = "bad chunk record";
        return result;
      }
      if (compression.empty()) {
        plain.assign(r.p, r.p + n);
      } else if (compression == "zstd") {
        plain.resize(uncompressed_size);
        const std::size_t out = ZSTD_decompress(plain.data(), plain.size(), r.p, n);
        if (ZSTD_isError(out) || out != uncompressed_size) {
          result.error = "chunk " + std::to_string(result.chunks) + ": zstd failed";
          return result;
        }
      } else if (compression == "lz4") {
        plain.resize(uncompressed_size);
        LZ4F_dctx* dctx = nullptr;
        if (LZ4F_isError(LZ4F_createDecompressionContext(&dctx, LZ4F_VERSION))) {
          result.error = "lz4: no decompression context";
          return result;
        }
        std::size_t out_size = plain.size(), in_size = n;
        const std::size_t rc = LZ4F_decompress(dctx, plain.data(), &out_size, r.p, &in_size, nullptr);
        LZ4F_freeDecompressionContext(dctx);
        if (LZ4F_isError(rc) || rc != 0 || out_size != uncompressed_size) {
          result.error = "chunk " + std::to_string(result.chunks) + ": lz4 failed";
          return result;
        }
      } else {
        result.error = "unsupported chunk compression '" + compression + "'";
        return result;
      }
      if (crc != 0 && crc32(plain) != crc) {
        result.error = "chunk " + std::to_string(result.chunks) + ": CRC mismatch";
        return result;
      }
      if (!visit_records(plain.data(), plain.data() + plain.size(), visitor, result.messages,
                         result.error)) {
        return result;
      }
      ++result.chunks;
    } else if (in_data && (op == kSchema || op == kChannel || op == kMessage)) {
      // Records outside chunks (allowed by the specification; this writer does not make them).
      std::vector<uint8_t> one(head.begin(), head.end());
      one.insert(one.end(), record.begin(), record.end());
      if (!visit_records(one.data(), one.data() + one.size(), visitor, result.messages, result.error)) {
        return result;
      }
    } else if (op == kStatistics) {
      Statistics& s = result.statistics;
      s.message_count = r.u64();
      s.schema_count = r.u16();
      s.channel_count = r.u32();
      r.u32();
      r.u32();
      s.chunk_count = r.u32();
      s.message_start_time = r.u64();
      s.message_end_time = r.u64();
      const uint32_t glen = r.u32();
      if (r.need(glen)) {
        In g{r.p, r.p + glen};
        while (g.ok && g.p < g.end) {
          const uint16_t ch = g.u16();
          const uint64_t n = g.u64();
          if (g.ok) s.channel_message_counts[ch] = n;
        }
      }
    } else if (op == kFooter) {
      const uint64_t start = r.u64();
      const uint64_t offset_start = r.u64();
      const uint32_t stored = r.u32();
      // The CRC covers the footer's opcode, length and both offsets too.
      summary_crc = crc32(head, summary_crc);
      summary_crc = crc32(std::span<const uint8_t>(record.data(), 16), summary_crc);
      result.summary_crc_ok = stored == 0 || stored == summary_crc;
      footer = r.ok && start == summary_start && offset_start >= start;
      break;
    }
  }
  result.has_summary = footer && !in_data;
  if (!footer) result.truncated = true;
  result.ok = true;
  return result;
}

}  // namespace dozer::mcap
