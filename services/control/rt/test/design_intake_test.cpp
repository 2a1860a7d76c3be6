// The design intake: each rule refuses with its reason and leaves the design in use; an accepted
// design is rasterised and reaches the loop's side of the exchange; the same design_id only
// confirms; no faces clears. (The writer rule, DdsIntake::from_mapping, is tested in dds_intake_test.)
#include "dozer/control_rt/design_intake.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "dozer/dds/time.hpp"
#include "dozer/design/msg.hpp"

namespace dozer::control_rt {
namespace {

constexpr std::int64_t kNow = 1'700'000'000'000'000'000;

// z = 100 + 0.01 x over [0, 40] × [0, 20] in I.
dozer_msgs::msg::DesignSurface pad(std::uint64_t id, double z0 = 100.0) {
  design::Tin t;
  t.name = "pad";
  auto z = [&](double x) { return z0 + 0.01 * x; };
  t.p_I = {{0, 0, z(0)}, {40, 0, z(40)}, {40, 20, z(40)}, {0, 20, z(0)}};
  t.faces = {{0, 1, 2}, {0, 2, 3}};
  dozer_msgs::msg::DesignSurface m;
  design::to_msg(t, id, "fixture", m);
  m.header().stamp(dds::to_msg(kNow - 1'000'000'000));  // published 1 s ago
  return m;
}

struct Fixture {
  design::DesignExchange exchange;
  DesignIntake intake{DesignCheckParams{}, exchange};
};

TEST(DesignIntake, AcceptedDesignReachesTheLoopAndTheSameIdOnlyConfirms) {
  Fixture f;
  ASSERT_TRUE(f.intake.on_design(pad(7), kNow, 10.0, true));
  const design::DesignExchange::View v = f.exchange.acquire();
  ASSERT_NE(v.grid, nullptr);
  EXPECT_EQ(v.grid->id(), 7u);
  EXPECT_EQ(v.t_confirmed, 10.0);
  EXPECT_NEAR(v.grid->at(20.0, 10.0).z, 100.2, 1e-4);
  EXPECT_EQ(f.intake.counters().design_changes, 1u);
  // Re-published: confirmed, not rebuilt.
  ASSERT_TRUE(f.intake.on_design(pad(7), kNow, 15.0, true));
  EXPECT_EQ(f.exchange.acquire().grid, v.grid);
  EXPECT_EQ(f.exchange.acquire().t_confirmed, 15.0);
  EXPECT_EQ(f.intake.counters().design_changes, 1u);
  // A new design replaces it.
  ASSERT_TRUE(f.intake.on_design(pad(8, 90.0), kNow, 16.0, true));
  EXPECT_NEAR(f.exchange.acquire().grid->at(20.0, 10.0).z, 90.2, 1e-4);
  // No faces: no design.
  dozer_msgs::msg::DesignSurface clear = pad(9);
  clear.faces().clear();
  clear.vertices().clear();
  ASSERT_TRUE(f.intake.on_design(clear, kNow, 17.0, true));
  EXPECT_EQ(f.exchange.acquire().grid, nullptr);
  EXPECT_EQ(f.intake.counters().design_changes, 3u);
}

TEST(DesignIntake, EachRuleRefusesAndKeepsTheDesignInUse) {
  Fixture f;
  ASSERT_TRUE(f.intake.on_design(pad(1), kNow, 1.0, true));
  auto refused = [&](const dozer_msgs::msg::DesignSurface& m, DesignReject why, bool from_mapping = true) {
    const DesignVerdict v = f.intake.on_design(m, kNow, 2.0, from_mapping);
    EXPECT_EQ(v.reason, why) << v.detail;
    ASSERT_NE(f.exchange.acquire().grid, nullptr);
    EXPECT_EQ(f.exchange.acquire().grid->id(), 1u) << "the design in use stays";
    EXPECT_EQ(f.exchange.acquire().t_confirmed, 1.0);
  };
  refused(pad(2), DesignReject::kWriter, false);
  auto old = pad(2);
  old.header().stamp(dds::to_msg(kNow - 20'000'000'000));  // 20 s > max_age 15 s
  refused(old, DesignReject::kStamp);
  auto ahead = pad(2);
  ahead.header().stamp(dds::to_msg(kNow + 2'000'000'000));
  refused(ahead, DesignReject::kStamp);
  auto bad_face = pad(2);
  bad_face.faces()[1].c(4);
  refused(bad_face, DesignReject::kShape);
  auto repeated = pad(2);
  repeated.faces()[0].b(0);
  refused(repeated, DesignReject::kShape);
  auto nan = pad(2);
  nan.vertices()[2].z(std::nanf(""));
  refused(nan, DesignReject::kValues);
  auto far = pad(2);
  far.origin().x(1e6);
  refused(far, DesignReject::kValues);
  auto spike = pad(2);
  spike.vertices()[1].z(5000.0f);
  refused(spike, DesignReject::kValues);
  DesignCheckParams small;
  small.max_nodes = 1000;  // 40 m × 20 m at 0.25 m is 13 203 nodes
  DesignIntake tight(small, f.exchange);
  EXPECT_EQ(tight.on_design(pad(2), kNow, 2.0, true).reason, DesignReject::kSize);
  EXPECT_EQ(f.exchange.acquire().grid->id(), 1u);
  const DesignIntakeCounters& c = f.intake.counters();
  EXPECT_EQ(c.designs_rejected, 8u);
  EXPECT_EQ(c.designs_rejected_writer, 1u);
  EXPECT_EQ(c.designs_rejected_stamp, 2u);
  EXPECT_EQ(c.designs_rejected_shape, 2u);
  EXPECT_EQ(c.designs_rejected_values, 3u);
}

}  // namespace
}  // namespace dozer::control_rt
