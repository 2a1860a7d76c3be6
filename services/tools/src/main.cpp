// dozer-spy: DDS diagnostics — participants, topics, live samples as JSON lines, rates, and
// Health as Prometheus metrics.
// Decodes any topic from the type information its writers announce; see docs/spy.md.
// GCC 12 reports a false -Wnull-dereference inside libstdc++ when it inlines CLI11's
// detail::split (vector<string> relocation); this file only wires CLI11 to the spy library.
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <CLI/CLI.hpp>

#include <csignal>
#include <iostream>

#include "dozer/dds/profile.hpp"
#include "dozer/spy/commands.hpp"
#include "dozer/spy/metrics.hpp"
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
  } catch (const dozer::dds::ProfileError& e) {
    std::cerr << "dozer-spy: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "dozer-spy: " << e.what() << "\n";
    return 1;
  }
}
