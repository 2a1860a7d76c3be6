// OperatorGate: the operator contract (docs/control.md "Operator contract") rule by rule.
#include "dozer/control_intake/operator_gate.hpp"

#include <gtest/gtest.h>

namespace dozer::control_intake {
namespace {

constexpr std::int64_t kStart = 1'800'000'000'000'000'000;  // [ns Unix] the service's start
constexpr std::int64_t kMs = 1'000'000;
constexpr std::uint64_t kHmi = 11, kOther = 22;

dozer_msgs::msg::OperatorCommand cmd(std::uint64_t seq, bool engage, std::int64_t stamp_ns, float c_Ld = 0.55F) {
  dozer_msgs::msg::OperatorCommand m;
  m.stamp().sec(static_cast<std::int32_t>(stamp_ns / 1'000'000'000));
  m.stamp().nanosec(static_cast<std::uint32_t>(stamp_ns % 1'000'000'000));
  m.seq(seq);
  m.engage(engage);
  m.target_c_Ld(c_Ld);
  m.feedforward(true);
  return m;
}

class GateTest : public ::testing::Test {
 protected:
  // A command from `writer` stamped `stamp_ms` after the start, received `delay_ms` later.
  OperatorVerdict send(std::uint64_t writer, std::uint64_t seq, bool engage, std::int64_t stamp_ms,
                       std::int64_t delay_ms = 2, float c_Ld = 0.55F) {
    const std::int64_t stamp = kStart + stamp_ms * kMs;
    const std::int64_t now = stamp + delay_ms * kMs;
    return gate.on_command(cmd(seq, engage, stamp, c_Ld), writer, now, 100.0 + static_cast<double>(now - kStart) * 1e-9);
  }
  control::ControlParams params;
  OperatorGate gate{params, kStart};
};

TEST_F(GateTest, HistoryFromBeforeTheStartNeverCounts) {
  // The transient-local sample of the previous run: engage, stamped 0.2 s before the start.
  EXPECT_EQ(send(kHmi, 40, true, -200, 250), OperatorVerdict::kHistory);
  EXPECT_EQ(gate.counters().history, 1u);
  EXPECT_FALSE(gate.pinned());
  EXPECT_FALSE(gate.sample().op.engage);
  // The live HMI keeps saying engage: accepted, but its first command is no edge.
  EXPECT_EQ(send(kHmi, 41, true, 100), OperatorVerdict::kAccepted);
  EXPECT_EQ(send(kHmi, 42, true, 200), OperatorVerdict::kAccepted);
  EXPECT_TRUE(gate.sample().op.engage);
  EXPECT_EQ(gate.sample().op.engage_edges, 0u);
  // Disengage, engage: one fresh edge.
  EXPECT_EQ(send(kHmi, 43, false, 300), OperatorVerdict::kAccepted);
  EXPECT_EQ(send(kHmi, 44, true, 400), OperatorVerdict::kAccepted);
  EXPECT_EQ(gate.sample().op.engage_edges, 1u);
  EXPECT_EQ(send(kHmi, 45, true, 500), OperatorVerdict::kAccepted);
  EXPECT_EQ(gate.sample().op.engage_edges, 1u) << "a held engage is one edge";
}

TEST_F(GateTest, SeqMustIncrease) {
  ASSERT_EQ(send(kHmi, 5, false, 100), OperatorVerdict::kAccepted);
  EXPECT_EQ(send(kHmi, 5, true, 200), OperatorVerdict::kRejectedSeq) << "replay";
  EXPECT_EQ(send(kHmi, 4, true, 300), OperatorVerdict::kRejectedSeq) << "backwards";
  EXPECT_EQ(gate.counters().rejected_seq, 2u);
  EXPECT_FALSE(gate.sample().op.engage);
  EXPECT_EQ(gate.sample().op.engage_edges, 0u);
  EXPECT_EQ(send(kHmi, 6, true, 400), OperatorVerdict::kAccepted);
  EXPECT_EQ(gate.sample().op.engage_edges, 1u);
}

TEST_F(GateTest, StampMustBeRecentAndNotAhead) {
  ASSERT_EQ(send(kHmi, 1, false, 100), OperatorVerdict::kAccepted);
  // 10 s ahead of the reader's clock.
  EXPECT_EQ(send(kHmi, 2, true, 10'200, -10'000), OperatorVerdict::kRejectedFuture);
  // 0.6 s old on arrival (timeout 0.5 s).
  EXPECT_EQ(send(kHmi, 3, true, 300, 600), OperatorVerdict::kRejectedStale);
  EXPECT_EQ(gate.counters().rejected_stamp, 2u);
  EXPECT_EQ(gate.sample().op.engage_edges, 0u);
  // Within the tolerance (50 ms ahead): accepted; t_stamp on the loop's clock 50 ms ahead.
  EXPECT_EQ(send(kHmi, 4, true, 1000, -50), OperatorVerdict::kAccepted);
  EXPECT_NEAR(gate.sample().op.t_stamp, 100.0 + 1.0, 1e-6);
  EXPECT_EQ(gate.sample().op.engage_edges, 1u);
}

TEST_F(GateTest, OneWriterAtATimeDisengageFromAnyone) {
  ASSERT_EQ(send(kHmi, 1, false, 100), OperatorVerdict::kAccepted);
  ASSERT_EQ(gate.pinned_writer(), kHmi);
  EXPECT_EQ(send(kOther, 1000, true, 150, 2, 0.1F), OperatorVerdict::kRejectedWriter);
  EXPECT_EQ(send(kOther, 1001, false, 160), OperatorVerdict::kForeignDisengage);
  EXPECT_EQ(send(kOther, 1002, true, 170, 2, 0.1F), OperatorVerdict::kRejectedWriter);
  EXPECT_EQ(gate.counters().rejected_writer, 2u);
  EXPECT_FALSE(gate.sample().op.engage);
  EXPECT_NEAR(gate.sample().op.c_Ld, 0.55, 1e-6) << "c_Ld only from the pinned station";
  EXPECT_EQ(gate.sample().op.engage_edges, 0u);
  // The HMI engages (edge), another writer's disengage is honoured, the HMI's next heartbeat
  // (still engage) is no new edge.
  ASSERT_EQ(send(kHmi, 2, true, 200), OperatorVerdict::kAccepted);
  EXPECT_EQ(gate.sample().op.engage_edges, 1u);
  EXPECT_EQ(send(kOther, 1003, false, 250), OperatorVerdict::kForeignDisengage);
  EXPECT_FALSE(gate.sample().op.engage);
  ASSERT_EQ(send(kHmi, 3, true, 300), OperatorVerdict::kAccepted);
  EXPECT_TRUE(gate.sample().op.engage);
  EXPECT_EQ(gate.sample().op.engage_edges, 1u);
}

TEST_F(GateTest, NewStationTakesOverAfterTheOldOneFellSilent) {
  ASSERT_EQ(send(kHmi, 900, true, 100), OperatorVerdict::kAccepted);
  EXPECT_EQ(send(kOther, 1, true, 900), OperatorVerdict::kRejectedWriter) << "0.8 s silent: not yet";
  // 1.2 s after the HMI's last command (takeover 1 s): the new station is pinned, its seq starts
  // again, and its first command is no edge.
  EXPECT_EQ(send(kOther, 1, true, 1300), OperatorVerdict::kAccepted);
  EXPECT_EQ(gate.pinned_writer(), kOther);
  EXPECT_EQ(gate.counters().writer_changes, 2u);
  EXPECT_EQ(gate.sample().op.engage_edges, 0u);
  EXPECT_EQ(send(kHmi, 901, true, 1400), OperatorVerdict::kRejectedWriter) << "the old one is not pinned";
  EXPECT_EQ(send(kOther, 2, false, 1500), OperatorVerdict::kAccepted);
  EXPECT_EQ(send(kOther, 3, true, 1600), OperatorVerdict::kAccepted);
  EXPECT_EQ(gate.sample().op.engage_edges, 1u);
}

TEST_F(GateTest, NonFiniteTargetFallsBackToDefault) {
  ASSERT_EQ(send(kHmi, 1, false, 100, 2, std::nanf("")), OperatorVerdict::kAccepted);
  EXPECT_DOUBLE_EQ(gate.sample().op.c_Ld, params.c_Ld_default);
  ASSERT_EQ(send(kHmi, 2, false, 200, 2, 0.6F), OperatorVerdict::kAccepted);
  EXPECT_NEAR(gate.sample().op.c_Ld, 0.6, 1e-6);
}

}  // namespace
}  // namespace dozer::control_intake
