// dozer-control over the CAN tunnel and NMEA against a machine stand-in (control_itest_machine,
// the sim's side of the protocols; dozer-sim was not committed when this test was written), in
// a private network namespace, in real time: STANDBY with localization OK, VehicleState and
// ControlStatus at their rates, engage → valve frames with valid counter + CRC, a path off the
// mapped tile → rejected by the map check (feedforward dropped), sensor frames
// stop → FAULT with the valve neutral. The loop's jitter and overruns are printed.
#include <gtest/gtest.h>

#include <iostream>

#include "dozer_itest.hpp"

namespace dozer::itest {
namespace {

using std::chrono::milliseconds;

double number_after(const std::string& text, const std::string& key) {
  const auto p = text.find(key);
  return p == std::string::npos ? -1.0 : std::stod(text.substr(p + key.size()));
}

TEST(ControlOverCanAndNmea, StandbyEngageFaultInRealTime) {
  NetNamespace ns("ctl");
  Process control("control", service_command(kControl), in_namespace(ns));
  ASSERT_TRUE(control.wait_for_line(std::regex("rt loop running"), milliseconds(5000)))
      << control.transcript();
  Process machine("machine", {CONTROL_ITEST_MACHINE}, in_namespace(ns));

  const auto ready = machine.wait_for_line(std::regex("^ready after"), milliseconds(25000));
  ASSERT_TRUE(ready) << machine.transcript();
  const auto rates = machine.wait_for_line(std::regex("^rates:"), milliseconds(5000));
  ASSERT_TRUE(rates) << machine.transcript();
  // 100 Hz and 50 Hz, best effort over loopback: within 10 %.
  EXPECT_NEAR(number_after(rates->text, "vehicle_state="), 100.0, 10.0) << rates->text;
  EXPECT_NEAR(number_after(rates->text, "control_status="), 50.0, 5.0) << rates->text;

  const auto engaged = machine.wait_for_line(std::regex("^engaged after"), milliseconds(8000));
  ASSERT_TRUE(engaged) << machine.transcript() << control.transcript();
  // More than one second of AUTO at 200 Hz, every frame passing counter and CRC checks.
  EXPECT_GT(number_after(engaged->text, "accepted="), 150.0) << engaged->text;
  EXPECT_EQ(number_after(engaged->text, "rejected="), 0.0) << engaged->text;

  // A nominal path 0.5 m off the mapped tile: rejected (FAULT_PATH_REJECTED), feedforward off,
  // automatic control continues.
  const auto rejected = machine.wait_for_line(std::regex("^path rejected"), milliseconds(7000));
  ASSERT_TRUE(rejected) << machine.transcript() << control.transcript();
  EXPECT_EQ(number_after(rejected->text, "feedforward_active="), 0.0) << rejected->text;
  EXPECT_EQ(number_after(rejected->text, "mode="), 2.0) << rejected->text;
  ASSERT_TRUE(control.wait_for_line(std::regex("nominal path 1 rejected"), milliseconds(1000)));

  const auto fault = machine.wait_for_line(std::regex("^fault after"), milliseconds(6000));
  ASSERT_TRUE(fault) << machine.transcript() << control.transcript();
  EXPECT_EQ(number_after(fault->text, "spool="), 0.0) << fault->text;
  // Stale CAN is detected within max_age_can (0.1 s) plus a status period and scheduling slack.
  EXPECT_LT(number_after(fault->text, "fault after "), 0.5) << fault->text;

  const auto loop = machine.wait_for_line(std::regex("^loop:"), milliseconds(2000));
  ASSERT_TRUE(loop);
  const auto exit = machine.wait_exit(milliseconds(3000));
  ASSERT_TRUE(exit);
  EXPECT_EQ(exit->exit_code, 0) << machine.transcript();

  const auto st = control.stop(milliseconds(1500));
  EXPECT_TRUE(st.exited && st.exit_code == 0) << st.describe();
  control.wait_drained(milliseconds(2000));
  const auto timing = control.wait_for_line(std::regex("loop timing:"), milliseconds(100));
  ASSERT_TRUE(timing) << control.transcript();
  std::cout << "machine: " << ready->text << "\nmachine: " << rates->text << "\nmachine: "
            << engaged->text << "\nmachine: " << rejected->text << "\nmachine: " << fault->text << "\nmachine: " << loop->text
            << "\ncontrol: " << timing->text << "\n";
  for (const auto& l : control.lines()) {
    if (l.text.find("rt: ") != std::string::npos) std::cout << "control: " << l.text << "\n";
  }
}

}  // namespace
}  // namespace dozer::itest
