// The in-process loop records the fields dozer-control publishes through the ControlStatus
// message itself (control_rt::to_msg, then from_status): every one arrives in the record.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "dozer/closedloop/status_record.hpp"
#include "dozer/control_rt/status_msg.hpp"

namespace dozer::closedloop {
namespace {

TEST(StatusRecord, EveryPublishedFieldReachesTheRecordThroughTheMessage) {
  control_rt::Snapshot s;
  s.mode = 3;
  s.subtask = 2;
  s.c_L_raw = 0.11;
  s.c_L_filtered = 0.12;
  s.alpha = 0.13;
  s.c_Ld = 0.14;
  s.slip_left = 0.15;
  s.slip_right = 0.16;
  s.z_d = 1.17;
  s.zdot_d = -0.18;
  s.z_G = 1.19;
  s.dzG_ds = 0.2;
  s.z_edge = 1.21;
  s.send_valve = true;
  s.valve = -0.22;
  s.feedforward_active = true;
  s.fault_flags = 8 | 16;
  dozer_msgs::msg::ControlStatus m;
  control_rt::to_msg(s, 0, 23'000, m);  // compute 23 µs
  ControlRecord r;
  from_status(m, r);
  EXPECT_EQ(r.mode, 3);
  EXPECT_EQ(r.subtask, 2);
  EXPECT_NEAR(r.c_L_raw, 0.11, 1e-7);
  EXPECT_NEAR(r.c_L_filtered, 0.12, 1e-7);
  EXPECT_NEAR(r.alpha, 0.13, 1e-7);
  EXPECT_NEAR(r.c_Ld, 0.14, 1e-7);
  EXPECT_NEAR(r.slip_left, 0.15, 1e-7);
  EXPECT_NEAR(r.slip_right, 0.16, 1e-7);
  EXPECT_DOUBLE_EQ(r.z_d, 1.17);
  EXPECT_DOUBLE_EQ(r.zdot_d, -0.18);
  EXPECT_DOUBLE_EQ(r.z_G, 1.19);
  EXPECT_DOUBLE_EQ(r.dzG_ds, 0.2);
  EXPECT_DOUBLE_EQ(r.z_edge, 1.21);
  EXPECT_NEAR(r.valve, -0.22, 1e-7);
  EXPECT_TRUE(r.feedforward_active);
  EXPECT_EQ(r.faults, 24U);
  EXPECT_NEAR(r.compute_us, 23.0, 1e-4);

  // A valve command not sent is recorded as neutral, as the message carries it.
  s.send_valve = false;
  control_rt::to_msg(s, 0, 0, m);
  from_status(m, r);
  EXPECT_EQ(r.valve, 0.0);
}

TEST(StatusRecord, FieldNamesAreDistinctAndCoverTheLoadersColumns) {
  std::set<std::string> names;
  int n = 0;
  for_each_status_field([&](const char* name, auto, auto) {
    names.insert(name);
    ++n;
  });
  EXPECT_EQ(static_cast<int>(names.size()), n);
  for (const char* k : {"mode", "valve_command", "fault_flags", "loop_compute_us", "z_d"}) {
    EXPECT_EQ(names.count(k), 1U) << k;
  }
}

}  // namespace
}  // namespace dozer::closedloop
