// dozer-spy: DDS diagnostics — participants, topics, live samples as JSON lines, rates, and
// Health as Prometheus metrics.
// Decodes any topic from the type information its writers announce; see docs/spy.md.
// GCC 12 reports a false -Wnull-dereference inside libstdc++ when it inlines CLI11's
// detail::split (vector<string> relocation); this file only wires CLI11 to the spy library.
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <CLI/CLI.hpp>

#include <atomic>
#include <csignal>
#include <iostream>
#include <optional>

#include "dozer/dds/profile.hpp"
#include "dozer/dds/signals.hpp"
#include "dozer/spy/commands.hpp"
#include "dozer/spy/metrics.hpp"
#include "dozer/spy/record.hpp"
#include "dozer/spy/session.hpp"

namespace {

std::chrono::milliseconds to_ms(double seconds) {
  return std::chrono::milliseconds(static_cast<int64_t>(seconds * 1000.0));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dozer-spy: list DDS participants and topics, echo any topic as JSON, measure rates"};
  app.set_version_flag("--version", std::string("dozer-spy ") + DOZER_VERSION);
  dozer::spy::SessionOptions session_options;
  app.add_option("--profile-file", session_options.profile_file,
                 "Fast DDS XML profile file (default: $DOZER_FASTDDS_PROFILE, else loopback.xml)");
  app.add_option("--profile", session_options.profile, "participant profile name")
      ->capture_default_str();
  app.add_option("--domain", session_options.domain, "DDS domain id")
      ->capture_default_str()
      ->check(CLI::Range(0, 232));
  app.require_subcommand(1);

  double list_wait = 2.0;
  bool list_json = false;
  auto* list = app.add_subcommand("list", "participants and topics with their type names");
  list->add_option("--wait", list_wait, "seconds of discovery before printing")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 3600.0));
  list->add_flag("--json", list_json, "one JSON object instead of a table");

  std::string echo_topic;
  uint64_t echo_count = 0;
  double echo_timeout = 10.0;
  std::size_t max_inline_bytes = 256;
  auto* echo = app.add_subcommand("echo", "print samples of a topic as JSON lines");
  echo->add_option("topic", echo_topic, "topic name, e.g. rt/dozer/health")->required();
  auto* count_opt = echo->add_option("--count", echo_count, "stop after N samples (exit 1 if "
                                     "fewer arrive before the timeout)")
                        ->check(CLI::PositiveNumber);
  echo->add_option("--timeout", echo_timeout, "seconds to wait for discovery, type and samples")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e6));
  echo->add_option("--max-inline-bytes", max_inline_bytes,
                   "byte sequences up to this length as base64, longer as length + CRC-32C")
      ->capture_default_str();

  std::vector<std::string> rate_topics;
  double rate_window = 5.0;
  auto* rate = app.add_subcommand("rate", "samples per second of topics");
  rate->add_option("topics", rate_topics, "topics (default: every topic with a writer)");
  rate->add_option("--window", rate_window, "seconds to count over")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 3600.0));

  std::string metrics_listen = "127.0.0.1:9464";
  double metrics_duration = 0.0;
  auto* metrics = app.add_subcommand(
      "metrics", "serve every service's Health in Prometheus text format (GET /metrics)");
  metrics->add_option("--listen", metrics_listen, "IPv4 address and port to serve on")
      ->capture_default_str();
  metrics->add_option("--duration", metrics_duration, "stop after this many seconds (0: never)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e7));

  dozer::spy::RecordOptions record_options;
  double record_duration = 0.0, split_mb = 0.0, split_s = 0.0, chunk_mb = 4.0, chunk_s = 1.0;
  std::string compression = "zstd";
  auto* record = app.add_subcommand("record", "record topics into MCAP (raw CDR, ros2idl schemas)");
  record->add_option("topics", record_options.topics, "topics (default: every topic discovered)");
  record->add_option("--out", record_options.out, "MCAP file")->capture_default_str();
  record->add_option("--duration", record_duration, "stop after S seconds (0: at SIGINT/SIGTERM)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e7));
  record->add_option("--split-size", split_mb, "start a new file after MB megabytes (0: never)")
      ->check(CLI::Range(0.0, 1e6));
  record->add_option("--split-duration", split_s, "start a new file after S seconds (0: never)")
      ->check(CLI::Range(0.0, 1e7));
  record->add_option("--chunk-size", chunk_mb, "MB of uncompressed messages per chunk (memory bound)")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 256.0));
  record->add_option("--chunk-duration", chunk_s,
                     "seconds after which an open chunk is written (what a kill can lose)")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 3600.0));
  record->add_option("--compression", compression, "zstd, lz4 or none")
      ->capture_default_str()
      ->check(CLI::IsMember({"zstd", "lz4", "none"}));

  std::string play_file;
  dozer::spy::PlayOptions play_options;
  auto* play = app.add_subcommand("play", "republish an MCAP recording with its timing");
  play->add_option("file", play_file, "MCAP file written by dozer-spy record")->required();
  play->add_option("--rate", play_options.rate, "speed factor (2: twice as fast)")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 1000.0));
  play->add_option("--topics", play_options.topics, "topics to play (default: all)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    std::cerr << "dozer-spy: " << e.what() << " (see --help)\n";
    return 2;
  }

  try {
    if (*metrics) {
      dozer::spy::MetricsOptions options;
      const auto colon = metrics_listen.rfind(':');
      if (colon == std::string::npos) {
        std::cerr << "dozer-spy: --listen " << metrics_listen << ": expected HOST:PORT\n";
        return 2;
      }
      options.listen_host = metrics_listen.substr(0, colon);
      try {
        options.listen_port = std::stoi(metrics_listen.substr(colon + 1));
      } catch (const std::exception&) {
        std::cerr << "dozer-spy: --listen " << metrics_listen << ": the port is not a number\n";
        return 2;
      }
      options.duration = to_ms(metrics_duration);
      return dozer::spy::run_metrics(session_options, options, std::cout, std::cerr);
    }
    if (*record || *play) {
      std::atomic<bool> stop{false};
      const dozer::dds::StopSignal signals([&stop](int) { stop.store(true); });
      dozer::spy::Session session(session_options);
      if (*play) return dozer::spy::run_play(session, play_file, play_options, stop, std::cout, std::cerr);
      record_options.duration = to_ms(record_duration);
      record_options.split.max_bytes = static_cast<uint64_t>(split_mb * 1e6);
      record_options.split.max_duration_ns = static_cast<uint64_t>(split_s * 1e9);
      record_options.writer.chunk_bytes = static_cast<uint64_t>(chunk_mb * 1e6);
      record_options.writer.chunk_age_ns = static_cast<uint64_t>(chunk_s * 1e9);
      record_options.writer.compression = compression == "none"  ? dozer::mcap::Compression::kNone
                                          : compression == "lz4" ? dozer::mcap::Compression::kLz4
                                                                 : dozer::mcap::Compression::kZstd;
      record_options.writer.library = std::string("dozer-spy ") + DOZER_VERSION;
      return dozer::spy::run_record(session, record_options, stop, std::cout, std::cerr);
    }
    dozer::spy::Session session(session_options);
    if (*list) return dozer::spy::run_list(session, to_ms(list_wait), list_json, std::cout);
    if (*echo) {
      dozer::spy::EchoOptions options;
      if (*count_opt) options.count = echo_count;
      options.timeout = to_ms(echo_timeout);
      options.json.max_inline_bytes = max_inline_bytes;
      return dozer::spy::run_echo(session, echo_topic, options, std::cout, std::cerr);
    }
    return dozer::spy::run_rate(session, rate_topics, to_ms(rate_window), std::cout, std::cerr);
  } catch (const dozer::mcap::Error& e) {
    std::cerr << "dozer-spy: " << e.what() << "\n";
    return 1;
  } catch (const dozer::dds::ProfileError& e) {
    std::cerr << "dozer-spy: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "dozer-spy: " << e.what() << "\n";
    return 1;
  }
}
