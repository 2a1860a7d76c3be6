#include "dozer/control_intake/operator_gate.hpp"

#include <cmath>

#include "dozer/dds/time.hpp"

namespace dozer::control_intake {
namespace {
std::int64_t stamp_ns(const dozer_msgs::msg::OperatorCommand& m) { return dds::to_ns(m.stamp()); }
std::int64_t to_ns(double s) { return static_cast<std::int64_t>(std::llround(s * 1e9)); }
}  // namespace

const char* to_string(OperatorVerdict v) {
  switch (v) {
    case OperatorVerdict::kAccepted: return "accepted";
    case OperatorVerdict::kForeignDisengage: return "disengage from another writer (honoured)";
    case OperatorVerdict::kHistory: return "stamped before the start (history)";
    case OperatorVerdict::kRejectedSeq: return "seq not increasing";
    case OperatorVerdict::kRejectedFuture: return "stamped in the future";
    case OperatorVerdict::kRejectedStale: return "stamped too long ago";
    case OperatorVerdict::kRejectedWriter: return "another writer than the pinned operator station";
  }
  return "?";
}

OperatorGate::OperatorGate(const control::ControlParams& params, std::int64_t start_ns)
    : params_(params), start_ns_(start_ns) {
  sample_.op.c_Ld = params.c_Ld_default;
  sample_.op.engage = false;
  sample_.op.feedforward = true;
}

OperatorVerdict OperatorGate::on_command(const dozer_msgs::msg::OperatorCommand& m,
                                         std::uint64_t writer,
                                         std::int64_t now_ns,
                                         double t_now) {
  const control::ModeParams& mp = params_.modes;
  const bool takeover = !pinned_ || now_ns - last_accepted_ns_ > to_ns(mp.operator_takeover);
  if (pinned_ && writer != writer_ && !takeover) {
    if (!m.engage()) {  // the safe direction, from anyone; arms nothing (last_engage_ stays)
      ++counters_.foreign_disengage;
      sample_.op.engage = false;
      return OperatorVerdict::kForeignDisengage;
    }
    ++counters_.rejected_writer;
    return OperatorVerdict::kRejectedWriter;
  }
  const std::int64_t stamp = stamp_ns(m);
  if (stamp > now_ns + to_ns(mp.operator_future_tolerance)) {
    ++counters_.rejected_stamp;
    return OperatorVerdict::kRejectedFuture;
  }
  if (stamp < start_ns_) {
    ++counters_.history;
    return OperatorVerdict::kHistory;
  }
  if (now_ns - stamp > to_ns(mp.operator_timeout)) {
    ++counters_.rejected_stamp;
    return OperatorVerdict::kRejectedStale;
  }
  const bool new_writer = !pinned_ || writer != writer_;
  if (!new_writer && m.seq() <= last_seq_) {
    ++counters_.rejected_seq;
    return OperatorVerdict::kRejectedSeq;
  }
  if (new_writer) {  // pinned now: its first command is never an edge
    pinned_ = true;
    writer_ = writer;
    last_engage_ = true;
    ++counters_.writer_changes;
  }
  last_seq_ = m.seq();
  last_accepted_ns_ = now_ns;
  if (m.engage() && !last_engage_) {
    ++counters_.engage_edges;
  }
  last_engage_ = m.engage();
  ++counters_.accepted;
  sample_.seq = m.seq();
  sample_.op.engage = m.engage();
  sample_.op.c_Ld = std::isfinite(m.target_c_Ld()) ? static_cast<double>(m.target_c_Ld())
                                                   : params_.c_Ld_default;
  sample_.op.feedforward = m.feedforward();
  sample_.op.engage_edges = counters_.engage_edges;
  sample_.op.t_stamp = t_now - static_cast<double>(now_ns - stamp) * 1e-9;
  return OperatorVerdict::kAccepted;
}

}  // namespace dozer::control_intake
