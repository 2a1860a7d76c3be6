#include "dozer/log/log.hpp"

#include <spdlog/sinks/stdout_sinks.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <charconv>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <mutex>
#include <stdexcept>
#include <string>

namespace dozer::log {

namespace {

spdlog::level::level_enum to_spdlog(Level level) {
  switch (level) {
    case Level::kTrace:
      return spdlog::level::trace;
    case Level::kDebug:
      return spdlog::level::debug;
    case Level::kInfo:
      return spdlog::level::info;
    case Level::kWarn:
      return spdlog::level::warn;
    case Level::kError:
      return spdlog::level::err;
  }
  return spdlog::level::info;
}

std::string_view spdlog_level_name(spdlog::level::level_enum level) {
  switch (level) {
    case spdlog::level::trace:
      return "trace";
    case spdlog::level::debug:
      return "debug";
    case spdlog::level::info:
      return "info";
    case spdlog::level::warn:
      return "warn";
    case spdlog::level::err:
      return "error";
    case spdlog::level::critical:
      return "critical";
    default:
      return "off";
  }
}

// syslog priorities (sd-daemon.h SD_DEBUG .. SD_CRIT) as journald reads them from a stream.
char syslog_priority(spdlog::level::level_enum level) {
  switch (level) {
    case spdlog::level::trace:
    case spdlog::level::debug:
      return '7';
    case spdlog::level::info:
      return '6';
    case spdlog::level::warn:
      return '4';
    case spdlog::level::err:
      return '3';
    default:
      return '2';
  }
}

void append(spdlog::memory_buf_t& dest, std::string_view s) {
  dest.append(s.data(), s.data() + s.size());
}

void append_json_string(spdlog::memory_buf_t& dest, std::string_view s) {
  static constexpr char kHex[] = "0123456789abcdef";
  dest.push_back('"');
  for (char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      dest.push_back('\\');
      dest.push_back(c);
    } else if (c == '\n') {
      append(dest, "\\n");
    } else if (c == '\t') {
      append(dest, "\\t");
    } else if (c == '\r') {
      append(dest, "\\r");
    } else if (u < 0x20) {
      append(dest, "\\u00");
      dest.push_back(kHex[u >> 4]);
      dest.push_back(kHex[u & 0xF]);
    } else {
      dest.push_back(c);
    }
  }
  dest.push_back('"');
}

// UTC ISO-8601 with milliseconds: 2023-11-14T22:13:20.123Z
void append_time(spdlog::memory_buf_t& dest, spdlog::log_clock::time_point t) {
  const auto ms_total =
      std::chrono::duration_cast<std::chrono::milliseconds>(t.time_since_epoch()).count();
  auto secs = static_cast<std::time_t>(ms_total / 1000);
  auto ms = static_cast<int>(ms_total % 1000);
  if (ms < 0) {
    ms += 1000;
    secs -= 1;
  }
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[40];
  const std::size_t n = std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%S", &tm);
  append(dest, std::string_view(buf, n));
  const char frac[] = {'.', static_cast<char>('0' + ms / 100),
                       static_cast<char>('0' + ms / 10 % 10), static_cast<char>('0' + ms % 10),
                       'Z'};
  append(dest, std::string_view(frac, sizeof(frac)));
}

class LineFormatter final : public spdlog::formatter {
 public:
  LineFormatter(std::string service, Format format)
      : service_(std::move(service)), format_(format) {}

  void format(const spdlog::details::log_msg& msg, spdlog::memory_buf_t& dest) override {
    if (format_.journal_prefix) {
      dest.push_back('<');
      dest.push_back(syslog_priority(msg.level));
      dest.push_back('>');
    }
    const std::string_view payload(msg.payload.data(), msg.payload.size());
    if (format_.json) {
      dest.push_back('{');
      if (format_.timestamp) {
        append(dest, "\"time\":\"");
        append_time(dest, msg.time);
        append(dest, "\",");
      }
      append(dest, "\"level\":\"");
      append(dest, spdlog_level_name(msg.level));
      append(dest, "\",\"service\":");
      append_json_string(dest, service_);
      append(dest, ",\"msg\":");
      append_json_string(dest, payload);
      append(dest, "}\n");
      return;
    }
    if (format_.timestamp) {
      append_time(dest, msg.time);
      dest.push_back(' ');
    }
    dest.push_back('[');
    append(dest, spdlog_level_name(msg.level));
    append(dest, "] ");
    append(dest, service_);
    append(dest, ": ");
    append(dest, payload);
    dest.push_back('\n');
  }

  std::unique_ptr<spdlog::formatter> clone() const override {
    return std::make_unique<LineFormatter>(service_, format_);
  }

 private:
  std::string service_;
  Format format_;
};

std::mutex g_mutex;
bool g_initialized = false;

}  // namespace

Level parse_level(std::string_view text) {
  std::string lower(text);
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (const auto& [name, level] : config_enum_names(Level{})) {
    if (name == lower) return level;
  }
  throw std::invalid_argument("unknown log level '" + std::string(text) +
                              "': expected one of trace, debug, info, warn, error");
}

std::string_view level_name(Level level) {
  return spdlog_level_name(to_spdlog(level));
}

std::unique_ptr<spdlog::formatter> make_formatter(std::string_view service, Format format) {
  return std::make_unique<LineFormatter>(std::string(service), format);
}

bool stderr_is_journal() {
  const char* env = std::getenv("JOURNAL_STREAM");
  if (env == nullptr) return false;
  const std::string_view s(env);
  const std::size_t colon = s.find(':');
  if (colon == std::string_view::npos) return false;
  unsigned long long dev = 0;
  unsigned long long ino = 0;
  const auto r1 = std::from_chars(s.data(), s.data() + colon, dev);
  const auto r2 = std::from_chars(s.data() + colon + 1, s.data() + s.size(), ino);
  if (r1.ec != std::errc() || r1.ptr != s.data() + colon || r2.ec != std::errc() ||
      r2.ptr != s.data() + s.size()) {
    return false;
  }
  struct stat st {};
  if (fstat(STDERR_FILENO, &st) != 0) return false;
  return static_cast<unsigned long long>(st.st_dev) == dev &&
         static_cast<unsigned long long>(st.st_ino) == ino;
}

void init(std::string_view service, Level level, spdlog::sink_ptr sink, Format format) {
  sink->set_formatter(make_formatter(service, format));
  auto logger = std::make_shared<spdlog::logger>(std::string(service), std::move(sink));
  logger->set_level(to_spdlog(level));
  logger->flush_on(spdlog::level::warn);
  const std::lock_guard lock(g_mutex);
  spdlog::set_default_logger(std::move(logger));
  g_initialized = true;
}

void init(std::string_view service, Level level, bool json) {
  const bool journal = stderr_is_journal();
  init(service, level, std::make_shared<spdlog::sinks::stderr_sink_mt>(),
       Format{.json = json, .timestamp = !journal, .journal_prefix = journal});
}

spdlog::logger& get() {
  {
    const std::lock_guard lock(g_mutex);
    if (g_initialized) return *spdlog::default_logger_raw();
  }
  init("dozer", Level::kInfo);
  return *spdlog::default_logger_raw();
}

void set_level(Level level) {
  get().set_level(to_spdlog(level));
}

}  // namespace dozer::log
