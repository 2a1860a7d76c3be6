// dozer::log: level names, the line formats, and that output reaches the configured sink.
#include "dozer/log/log.hpp"
#include "dozer/log/rate_limit.hpp"

#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string>

namespace dozer::log {
namespace {

// 1700000000.123 s after the epoch = 2023-11-14T22:13:20.123Z.
spdlog::details::log_msg message_at_1700000000_123(spdlog::level::level_enum level,
                                                   std::string_view text) {
  spdlog::details::log_msg msg("ignored", level, text);
  msg.time = spdlog::log_clock::time_point(std::chrono::milliseconds(1700000000123LL));
  return msg;
}

std::string format(const Format& f,
                   spdlog::level::level_enum level,
                   std::string_view text,
                   std::string_view service = "dozer-mapping") {
  spdlog::memory_buf_t buf;
  make_formatter(service, f)->format(message_at_1700000000_123(level, text), buf);
  return std::string(buf.data(), buf.size());
}

TEST(LogLevel, ParsesEveryName) {
  EXPECT_EQ(parse_level("trace"), Level::kTrace);
  EXPECT_EQ(parse_level("debug"), Level::kDebug);
  EXPECT_EQ(parse_level("info"), Level::kInfo);
  EXPECT_EQ(parse_level("warn"), Level::kWarn);
  EXPECT_EQ(parse_level("error"), Level::kError);
  EXPECT_EQ(parse_level("WARN"), Level::kWarn);
  for (Level l : {Level::kTrace, Level::kDebug, Level::kInfo, Level::kWarn, Level::kError}) {
    EXPECT_EQ(parse_level(level_name(l)), l);
  }
}

TEST(LogLevel, UnknownNameIsAClearError) {
  try {
    (void)parse_level("verbose");
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "unknown log level 'verbose': expected one of trace, debug, info, warn, error");
  }
  EXPECT_THROW((void)parse_level(""), std::invalid_argument);
  EXPECT_THROW((void)parse_level("warning"), std::invalid_argument);
}

TEST(LogFormat, TextLineHasUtcMillisecondTimeLevelAndService) {
  EXPECT_EQ(format({}, spdlog::level::info, "joined domain 42"),
            "2023-11-14T22:13:20.123Z [info] dozer-mapping: joined domain 42\n");
  EXPECT_EQ(format({}, spdlog::level::warn, "x"),
            "2023-11-14T22:13:20.123Z [warn] dozer-mapping: x\n");
}

TEST(LogFormat, JournalLineDropsTheTimeAndCarriesThePriority) {
  const Format journal{.json = false, .timestamp = false, .journal_prefix = true};
  EXPECT_EQ(format(journal, spdlog::level::info, "up"), "<6>[info] dozer-mapping: up\n");
  EXPECT_EQ(format(journal, spdlog::level::err, "down"), "<3>[error] dozer-mapping: down\n");
  EXPECT_EQ(format(journal, spdlog::level::debug, "d"), "<7>[debug] dozer-mapping: d\n");
  EXPECT_EQ(format(journal, spdlog::level::warn, "w"), "<4>[warn] dozer-mapping: w\n");
}

TEST(LogFormat, JsonLineEscapesTheMessage) {
  EXPECT_EQ(format({.json = true}, spdlog::level::err, "bad \"value\"\n\tnext\x01", "svc"),
            "{\"time\":\"2023-11-14T22:13:20.123Z\",\"level\":\"error\",\"service\":\"svc\","
            "\"msg\":\"bad \\\"value\\\"\\n\\tnext\\u0001\"}\n");
  EXPECT_EQ(format({.json = true, .timestamp = false}, spdlog::level::info, "a\\b", "svc"),
            "{\"level\":\"info\",\"service\":\"svc\",\"msg\":\"a\\\\b\"}\n");
}

TEST(LogInit, OutputGoesToTheSinkAndRespectsTheLevel) {
  std::ostringstream out;
  init("dozer-test", Level::kDebug, std::make_shared<spdlog::sinks::ostream_sink_mt>(out),
       Format{.json = false, .timestamp = false, .journal_prefix = false});
  get().trace("hidden");
  get().debug("shown {}", 1);
  get().info("value {:.2f}", 0.125);
  set_level(Level::kError);
  get().warn("hidden too");
  get().error("boom");
  spdlog::info("through spdlog's default logger");
  get().flush();
  EXPECT_EQ(out.str(),
            "[debug] dozer-test: shown 1\n"
            "[info] dozer-test: value 0.12\n"
            "[error] dozer-test: boom\n");
}

TEST(LogInit, SinkOutputHasATimestampNearNow) {
  std::ostringstream out;
  init("dozer-test", Level::kInfo, std::make_shared<spdlog::sinks::ostream_sink_mt>(out), Format{});
  const auto before = std::chrono::system_clock::now();
  get().info("tick");
  get().flush();
  const std::string line = out.str();
  ASSERT_EQ(line.size(), std::string("2023-11-14T22:13:20.123Z [info] dozer-test: tick\n").size())
      << line;
  // Same date and hour as the clock (a run straddling the hour boundary may differ by one).
  const std::time_t t = std::chrono::system_clock::to_time_t(before);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char day[16];
  std::strftime(day, sizeof(day), "%Y-%m-%dT", &tm);
  EXPECT_EQ(line.substr(0, 11), day) << line;
  EXPECT_EQ(line.substr(23), "Z [info] dozer-test: tick\n");
}

class JournalStream : public ::testing::Test {
 protected:
  void SetUp() override {
    const char* old = std::getenv("JOURNAL_STREAM");
    had_ = old != nullptr;
    if (had_) old_ = old;
  }
  void TearDown() override {
    if (had_) {
      setenv("JOURNAL_STREAM", old_.c_str(), 1);
    } else {
      unsetenv("JOURNAL_STREAM");
    }
  }
  bool had_ = false;
  std::string old_;
};

TEST_F(JournalStream, MatchesOnlyStderrsDeviceAndInode) {
  struct stat st {};
  ASSERT_EQ(fstat(STDERR_FILENO, &st), 0);
  const std::string mine = std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino);
  setenv("JOURNAL_STREAM", mine.c_str(), 1);
  EXPECT_TRUE(stderr_is_journal());
  const std::string other = std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino + 1);
  setenv("JOURNAL_STREAM", other.c_str(), 1);
  EXPECT_FALSE(stderr_is_journal());
  setenv("JOURNAL_STREAM", "garbage", 1);
  EXPECT_FALSE(stderr_is_journal());
  setenv("JOURNAL_STREAM", (mine + "x").c_str(), 1);
  EXPECT_FALSE(stderr_is_journal());
  unsetenv("JOURNAL_STREAM");
  EXPECT_FALSE(stderr_is_journal());
}

}  // namespace
}  // namespace dozer::log

// RateLimit: one line per interval; the lines in between are counted for the next one.
TEST(RateLimit, OneLinePerIntervalAndTheNextSaysHowManyWereLeftOut) {
  using namespace std::chrono_literals;
  dozer::log::RateLimit r(1s);
  const auto t0 = dozer::log::RateLimit::Clock::time_point{} + 100s;
  EXPECT_TRUE(r.allow(t0));
  EXPECT_EQ(r.suppressed(), 0U);
  for (int i = 0; i < 5; ++i) EXPECT_FALSE(r.allow(t0 + 100ms * (i + 1)));
  EXPECT_FALSE(r.allow(t0 + 999ms));
  EXPECT_TRUE(r.allow(t0 + 1s));
  EXPECT_EQ(r.suppressed(), 6U);
  EXPECT_TRUE(r.allow(t0 + 2500ms));
  EXPECT_EQ(r.suppressed(), 0U);
}
