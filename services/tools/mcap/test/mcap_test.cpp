#include "dozer/mcap/mcap.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

namespace dozer::mcap {
namespace {

namespace fs = std::filesystem;

std::string temp_path(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("dozer_mcap_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return (dir / name).string();
}

std::vector<uint8_t> payload(uint32_t i, std::size_t n) {
  std::vector<uint8_t> b(n);
  std::mt19937 rng(i);
  for (auto& x : b) x = static_cast<uint8_t>(rng() % 7);  // compressible, distinct per message
  return b;
}

struct Collected {
  std::vector<Schema> schemas;
  std::vector<Channel> channels;
  std::vector<std::pair<Message, std::vector<uint8_t>>> messages;
  ReadVisitor visitor() {
    return {[this](const Schema& s) { schemas.push_back(s); },
            [this](const Channel& c) { channels.push_back(c); },
            [this](const Message& m) {
              messages.emplace_back(m, std::vector<uint8_t>(m.data.begin(), m.data.end()));
            }};
  }
};

// Writes `n` messages alternating over two channels, 10 ms apart, of `bytes` bytes each.
Statistics write_two_channels(const std::string& path, WriterOptions options, int n, std::size_t bytes) {
  Writer w(path, options);
  const uint16_t s = w.add_schema("pkg/msg/A", "ros2idl", "module pkg { module msg { struct A { uint8 x; }; }; };");
  const uint16_t a = w.add_channel(s, "rt/a", "cdr", {{"offered_qos_profiles", ""}});
  const uint16_t b = w.add_channel(s, "rt/b", "cdr");
  for (int i = 0; i < n; ++i) {
    const auto data = payload(static_cast<uint32_t>(i), bytes);
    Message m;
    m.channel_id = (i % 2) ? b : a;
    m.sequence = static_cast<uint32_t>(i);
    m.log_time = 1'000'000'000ull + static_cast<uint64_t>(i) * 10'000'000ull;
    m.publish_time = m.log_time - 5;
    m.data = data;
    w.write(m);
    EXPECT_LE(w.open_chunk_bytes(), options.chunk_bytes + bytes + 64) << "chunk bound";
  }
  w.close();
  return w.statistics();
}

TEST(Crc32, CheckValue) {
  const std::string s = "123456789";
  EXPECT_EQ(crc32({reinterpret_cast<const uint8_t*>(s.data()), s.size()}), 0xCBF43926u);
  // Continuation equals the CRC of the concatenation.
  const auto a = crc32({reinterpret_cast<const uint8_t*>(s.data()), 4});
  EXPECT_EQ(crc32({reinterpret_cast<const uint8_t*>(s.data()) + 4, 5}, a), 0xCBF43926u);
}

TEST(Mcap, RoundTripWithSummaryAndCrcs) {
  for (const Compression c : {Compression::kZstd, Compression::kLz4, Compression::kNone}) {
    const std::string path = temp_path(std::string("rt_") + compression_name(c) + ".mcap");
    WriterOptions options;
    options.compression = c;
    options.chunk_bytes = 20000;  // several chunks
    const Statistics written = write_two_channels(path, options, 200, 1000);
    EXPECT_EQ(written.message_count, 200u);
    EXPECT_GE(written.chunk_count, 5u);

    Collected got;
    const ReadResult r = read_file(path, got.visitor());
    ASSERT_TRUE(r.ok) << r.error;
    EXPECT_FALSE(r.truncated);
    EXPECT_TRUE(r.has_summary);
    EXPECT_TRUE(r.data_crc_ok);
    EXPECT_TRUE(r.summary_crc_ok);
    EXPECT_EQ(r.chunks, written.chunk_count);
    EXPECT_EQ(r.statistics.message_count, 200u);
    EXPECT_EQ(r.statistics.channel_count, 2u);
    EXPECT_EQ(r.statistics.schema_count, 1u);
    EXPECT_EQ(r.statistics.channel_message_counts.at(0), 100u);
    EXPECT_EQ(r.statistics.message_start_time, 1'000'000'000ull);
    EXPECT_EQ(r.statistics.message_end_time, 1'000'000'000ull + 199ull * 10'000'000ull);
    ASSERT_EQ(got.schemas.size(), 1u);
    EXPECT_EQ(got.schemas[0].id, 1);  // 0 means "no schema"
    EXPECT_EQ(got.schemas[0].encoding, "ros2idl");
    ASSERT_EQ(got.channels.size(), 2u);
    EXPECT_EQ(got.channels[0].topic, "rt/a");
    EXPECT_EQ(got.channels[0].metadata.count("offered_qos_profiles"), 1u);
    ASSERT_EQ(got.messages.size(), 200u);
    for (uint32_t i = 0; i < 200; ++i) {
      EXPECT_EQ(got.messages[i].first.sequence, i);
      EXPECT_EQ(got.messages[i].first.channel_id, i % 2);
      EXPECT_EQ(got.messages[i].first.publish_time, got.messages[i].first.log_time - 5);
      EXPECT_EQ(got.messages[i].second, payload(i, 1000)) << i;
    }
  }
}

TEST(Mcap, ChunkAgeClosesChunksByLogTime) {
  const std::string path = temp_path("age.mcap");
  WriterOptions options;
  options.chunk_age_ns = 95'000'000;  // ~10 messages at 10 ms
  const Statistics s = write_two_channels(path, options, 100, 10);
  EXPECT_GE(s.chunk_count, 9u);
  EXPECT_LE(s.chunk_count, 11u);
}

TEST(Mcap, TruncatedFileReadsEveryCompleteChunk) {
  const std::string path = temp_path("full.mcap");
  WriterOptions options;
  options.chunk_bytes = 10000;
  write_two_channels(path, options, 100, 1000);
  std::ifstream in(path, std::ios::binary);
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  Collected full;
  ASSERT_TRUE(read_file(path, full.visitor()).ok);

  // Cut the file anywhere: the reader must not fail, and reads a prefix of the messages.
  uint64_t last = 0;
  for (std::size_t cut = 8; cut < bytes.size(); cut += bytes.size() / 37) {
    const std::string cut_path = temp_path("cut.mcap");
    std::ofstream(cut_path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(cut));
    Collected got;
    const ReadResult r = read_file(cut_path, got.visitor());
    ASSERT_TRUE(r.ok) << cut << ": " << r.error;
    EXPECT_TRUE(r.truncated);
    EXPECT_FALSE(r.has_summary);
    EXPECT_GE(r.messages, last) << "more bytes never give fewer messages";
    last = r.messages;
    for (std::size_t i = 0; i < got.messages.size(); ++i) {
      EXPECT_EQ(got.messages[i].second, full.messages[i].second);
    }
  }
  EXPECT_GT(last, 80u);  // the last cuts keep all but the last chunk
}

// What a SIGKILL leaves: the file as it is while the writer is still open. Every chunk written
// (full, old, or flushed when idle) is readable; the open chunk is not there yet.
TEST(Mcap, OpenWriterFileHoldsEveryWrittenChunk) {
  const std::string path = temp_path("open.mcap");
  WriterOptions options;
  options.chunk_age_ns = 1000;
  Writer w(path, options);
  const uint16_t c = w.add_channel(w.add_schema("a", "ros2idl", "x"), "/a", "cdr");
  const std::vector<uint8_t> data(100, 3);
  for (uint32_t i = 0; i < 10; ++i) w.write({c, i, 100u * i, 0, data});  // 100 ns apart
  EXPECT_EQ(w.statistics().chunk_count, 0u) << "all within 1000 ns: one open chunk";
  Collected before;
  EXPECT_EQ(read_file(path, before.visitor()).messages, 0u);
  w.flush_if_older(999);  // its first message is not 1000 ns old yet
  EXPECT_EQ(w.statistics().chunk_count, 0u);
  w.flush_if_older(5000);  // idle: written
  EXPECT_EQ(w.statistics().chunk_count, 1u);
  w.write({c, 10, 6000, 0, data});  // a new open chunk
  Collected got;
  const ReadResult r = read_file(path, got.visitor());
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_TRUE(r.truncated);
  EXPECT_EQ(r.messages, 10u);
  ASSERT_EQ(got.channels.size(), 1u) << "the channel is in the first chunk";
  w.close();
  EXPECT_EQ(read_file(path, {}).messages, 11u);
}

TEST(Mcap, CorruptChunkIsAnError) {
  const std::string path = temp_path("corrupt.mcap");
  WriterOptions options;
  options.compression = Compression::kNone;
  write_two_channels(path, options, 10, 100);
  std::fstream f(path, std::ios::binary | std::ios::in | std::ios::out);
  f.seekp(400);
  f.put('\x55');
  f.close();
  const ReadResult r = read_file(path, {});
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("CRC"), std::string::npos) << r.error;
}

TEST(Mcap, SplitBySizeAndDurationGivesCompleteFiles) {
  const std::string base = temp_path("split.mcap");
  WriterOptions options;
  options.chunk_bytes = 8000;
  options.compression = Compression::kNone;
  SplitOptions split;
  split.max_bytes = 30000;
  {
    SplitWriter w(base, options, split);
    const uint16_t s = w.add_schema("pkg/msg/A", "ros2idl", "x");
    const uint16_t c = w.add_channel(s, "rt/a", "cdr");
    for (uint32_t i = 0; i < 100; ++i) {
      const auto data = payload(i, 1000);
      w.write({c, i, 1000u + i, 1000u + i, data});
    }
    w.close();
    EXPECT_GE(w.files().size(), 3u);
    uint64_t total = 0;
    for (const auto& file : w.files()) {
      Collected got;
      const ReadResult r = read_file(file, got.visitor());
      ASSERT_TRUE(r.ok && r.has_summary && r.summary_crc_ok) << file << r.error;
      ASSERT_EQ(got.channels.size(), 1u) << "every file has its channels";
      EXPECT_LT(fs::file_size(file), 30000u + 8000u + 2000u);
      total += r.messages;
    }
    EXPECT_EQ(total, 100u);
  }
  split.max_bytes = 0;
  split.max_duration_ns = 25;
  SplitWriter w(temp_path("dur.mcap"), options, split);
  const uint16_t c = w.add_channel(w.add_schema("a", "ros2idl", "x"), "rt/a", "cdr");
  const std::vector<uint8_t> data(10, 1);
  for (uint32_t i = 0; i < 100; ++i) w.write({c, i, 1000u + i, 0, data});
  w.close();
  EXPECT_EQ(w.files().size(), 4u);  // 25 ns of log time each
}

}  // namespace
}  // namespace dozer::mcap
