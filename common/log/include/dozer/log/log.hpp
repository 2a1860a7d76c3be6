// dozer::log — one process-wide logger on spdlog, writing one line per message to stderr.
//
// Text lines:   2023-11-14T22:13:20.123Z [info] dozer-mapping: joined domain 42
//               (time is UTC, ISO-8601 with milliseconds)
// Under systemd (stderr connected to the journal, see stderr_is_journal) the timestamp is
// dropped, since journald stamps every line itself, and each line starts with the syslog
// priority prefix ("<6>") so `journalctl -p warning` filters by level:
//               <6>[info] dozer-mapping: joined domain 42
// JSON lines:
// {"time":"2023-11-14T22:13:20.123Z","level":"info","service":"dozer-mapping","msg":"..."}
//
// Real-time rule (DESIGN §7): log formatting is never done on the real-time control path.
// Formatting allocates and the stderr sink takes a lock; the 5 ms loop counts events and a
// non-RT thread reports them through this logger.
#pragma once

#include <spdlog/spdlog.h>

#include <array>
#include <memory>
#include <string_view>
#include <utility>

namespace dozer::log {

enum class Level { kTrace, kDebug, kInfo, kWarn, kError };

// Names as accepted on command lines and in config files.
constexpr std::array<std::pair<std::string_view, Level>, 5> config_enum_names(Level) {
  return {{{"trace", Level::kTrace},
           {"debug", Level::kDebug},
           {"info", Level::kInfo},
           {"warn", Level::kWarn},
           {"error", Level::kError}}};
}

// "trace|debug|info|warn|error" (any letter case). Throws std::invalid_argument naming the
// text and the accepted names.
Level parse_level(std::string_view text);
std::string_view level_name(Level level);

struct Format {
  bool json = false;            // JSON lines instead of text
  bool timestamp = true;        // leading UTC time (text) or "time" member (JSON)
  bool journal_prefix = false;  // "<N>" syslog priority prefix read by journald
};

// Sets up the process logger on stderr for `service` (also made spdlog's default logger).
// Timestamp and journal prefix follow stderr_is_journal(). May be called again (tests, a
// re-read config); not while other threads are logging.
void init(std::string_view service, Level level, bool json = false);
// Same with an explicit sink and format (tests capture output this way).
void init(std::string_view service, Level level, spdlog::sink_ptr sink, Format format);

// The process logger; before init() it is a stderr logger named "dozer" at info.
spdlog::logger& get();
void set_level(Level level);

// True when stderr is the stream systemd connected to the journal: JOURNAL_STREAM holds
// "<device>:<inode>" of that stream and it matches stderr (not merely set by an ancestor).
bool stderr_is_journal();

// The line formatter used by init, exposed for tests and for extra sinks.
std::unique_ptr<spdlog::formatter> make_formatter(std::string_view service, Format format);

}  // namespace dozer::log
