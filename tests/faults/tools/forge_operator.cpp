// fault_forge_operator: an operator station (HMI) on rt/dozer/operator/command for the fault
// tests, built against dozer's generated types and loopback profile like any second program.
// It plays the honest HMI (heartbeat every 1/rate s: seq + 1, stamp now) or a forger, phase by
// phase; SIGUSR1 moves on to the next phase (the last one stays). Each phase is
//   ENGAGE[:C_LD[:HOW]]   ENGAGE 0|1, C_LD the target load, HOW one of
//     ok      the heartbeat as the contract says (default)
//     replay  the same seq again and again (the last one written before this phase)
//     back    seq going backwards from the last one written
//     future  seq + 1 but the stamp FUTURE_S [s] (--future, default 10) ahead of the clock
//     silent  nothing written
// Prints "phase N: ..." when a phase starts and "wrote K" once a second.
//   fault_forge_operator [--rate HZ] [--future S] [--seq-start N] PHASE...
#include <signal.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "dozer/dds/endpoint.hpp"
#include "dozer/dds/participant.hpp"
#include "dozer/dds/time.hpp"
#include "dozer_msgs/msg/OperatorCommandPubSubTypes.h"

namespace {

std::atomic<int> g_advance{0};
std::atomic<bool> g_stop{false};

struct Phase {
  bool engage = false;
  double c_Ld = 0.55;
  std::string how = "ok";
};

Phase parse_phase(const std::string& s) {
  Phase p;
  const auto a = s.find(':');
  p.engage = s.substr(0, a) == "1";
  if (a != std::string::npos) {
    const auto b = s.find(':', a + 1);
    p.c_Ld = std::stod(s.substr(a + 1, b == std::string::npos ? std::string::npos : b - a - 1));
    if (b != std::string::npos) p.how = s.substr(b + 1);
  }
  if (p.how != "ok" && p.how != "replay" && p.how != "back" && p.how != "future" && p.how != "silent") {
    std::fprintf(stderr, "fault_forge_operator: unknown phase kind '%s'\n", p.how.c_str());
    std::exit(2);
  }
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  double rate = 10.0, future_s = 10.0;
  std::uint64_t seq = 0;
  std::vector<Phase> phases;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--rate" && i + 1 < argc) {
      rate = std::stod(argv[++i]);
    } else if (a == "--future" && i + 1 < argc) {
      future_s = std::stod(argv[++i]);
    } else if (a == "--seq-start" && i + 1 < argc) {
      seq = std::stoull(argv[++i]);
    } else {
      phases.push_back(parse_phase(a));
    }
  }
  if (phases.empty() || !(rate > 0.0 && rate <= 1000.0)) {
    std::fprintf(stderr, "usage: fault_forge_operator [--rate HZ] [--future S] [--seq-start N] PHASE...\n");
    return 2;
  }
  struct sigaction sa{};
  sa.sa_handler = [](int sig) {
    if (sig == SIGUSR1) {
      g_advance.fetch_add(1);
    } else {
      g_stop = true;
    }
  };
  sigaction(SIGUSR1, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);

  dozer::dds::ParticipantOptions po;
  po.name = "fault_forge_operator";
  dozer::dds::Participant participant(po);
  dozer::dds::Writer<dozer_msgs::msg::OperatorCommandPubSubType> writer(
      participant, "rt/dozer/operator/command", "operator_command");

  const auto period = std::chrono::duration<double>(1.0 / rate);
  std::size_t k = 0;
  int seen_advance = 0;
  std::uint64_t written = 0;
  auto next = std::chrono::steady_clock::now();
  auto next_report = next + std::chrono::seconds(1);
  std::printf("phase 0: engage=%d c_Ld=%.2f %s\n", phases[0].engage ? 1 : 0, phases[0].c_Ld, phases[0].how.c_str());
  // Bounded: at most a day of heartbeats; the test ends it long before.
  for (long n = 0; n < static_cast<long>(86400.0 * rate) && !g_stop; ++n) {
    const int adv = g_advance.load();
    if (adv != seen_advance) {
      seen_advance = adv;
      if (k + 1 < phases.size()) ++k;
      std::printf("phase %zu: engage=%d c_Ld=%.2f %s\n", k, phases[k].engage ? 1 : 0, phases[k].c_Ld,
                  phases[k].how.c_str());
    }
    const Phase& p = phases[k];
    if (p.how != "silent") {
      std::int64_t stamp = dozer::dds::now_ns();
      if (p.how == "ok") {
        ++seq;
      } else if (p.how == "back") {
        seq = seq > 0 ? seq - 1 : 0;
      } else if (p.how == "future") {
        ++seq;
        stamp += static_cast<std::int64_t>(future_s * 1e9);
      }  // replay: the same seq
      dozer_msgs::msg::OperatorCommand m;
      m.stamp(dozer::dds::to_msg(stamp));
      m.seq(seq);
      m.engage(p.engage);
      m.target_c_Ld(static_cast<float>(p.c_Ld));
      m.feedforward(true);
      if (writer.write(m)) ++written;
    }
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
    std::this_thread::sleep_until(next);
    if (std::chrono::steady_clock::now() >= next_report) {
      next_report += std::chrono::seconds(1);
      std::printf("wrote %llu (seq %llu, matched %d)\n", static_cast<unsigned long long>(written),
                  static_cast<unsigned long long>(seq), writer.matched());
    }
  }
  return 0;
}
