// libFuzzer target: dozer-control's OperatorCommand intake (control_intake::OperatorGate) with
// a stream of records (cdr.hpp): byte 0 picks one of four writers, byte 1 the arrival gap
// (0..255 ms), the rest is the CDR OperatorCommand sample (generated PubSubType). The gate was
// made at kStart; the receiver clock starts 1 s later. Property: every sample gets exactly one
// verdict, counted; an engage edge is counted only for an accepted command of the pinned writer;
// the loop's target load is finite; only accepted samples or foreign disengages change what
// the loop holds.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "cdr.hpp"
#include "dozer/control_intake/operator_gate.hpp"
#include "dozer_msgs/msg/OperatorCommandPubSubTypes.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  using namespace dozer::control_intake;
  constexpr std::int64_t kStart = 1'700'000'000'000'000'000;
  static const dozer::control::ControlParams params{};
  OperatorGate gate(params, kStart);
  std::int64_t now = kStart + 1'000'000'000;
  std::uint64_t samples = 0;
  for (const auto& r : dozer::fuzz::records(data, size, 64)) {
    if (r.size() < 2) continue;
    now += std::int64_t{r[1]} * 1'000'000;
    dozer_msgs::msg::OperatorCommand cmd;
    if (!dozer::fuzz::from_cdr<dozer_msgs::msg::OperatorCommandPubSubType>(r.subspan(2), cmd)) continue;
    const OperatorSample before = gate.sample();
    const std::uint64_t edges = gate.counters().engage_edges;
    const OperatorVerdict v = gate.on_command(cmd, r[0] % 4, now, static_cast<double>(now - kStart) * 1e-9);
    ++samples;
    if (v != OperatorVerdict::kAccepted && v != OperatorVerdict::kForeignDisengage &&
        !(gate.sample() == before)) {
      std::abort();
    }
    if (gate.counters().engage_edges != edges && v != OperatorVerdict::kAccepted) std::abort();
    if (!std::isfinite(gate.sample().op.c_Ld)) std::abort();
  }
  const OperatorGateCounters& c = gate.counters();
  if (c.accepted + c.foreign_disengage + c.history + c.rejected_seq + c.rejected_stamp +
          c.rejected_writer != samples) {
    std::abort();
  }
  return 0;
}
