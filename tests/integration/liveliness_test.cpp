// A service killed with SIGKILL (no goodbye on the wire) is reported gone by the other within
// its Health liveliness lease (1 s, DESIGN §5).
#include <gtest/gtest.h>

#include <iostream>

#include "dozer_itest.hpp"

namespace dozer::itest {
namespace {

using std::chrono::milliseconds;

// Lease 1 s; the reader notices at the first lease check after it expired, and the harness
// reads the line through a pipe: 2.5 s leaves room for both on a loaded machine.
constexpr double kLostBound_s = 2.5;

struct KillCase {
  const Service* victim;
  const Service* observer;
};
void PrintTo(const KillCase& c, std::ostream* os) { *os << "kill " << c.victim->name; }

class Liveliness : public testing::TestWithParam<KillCase> {};

TEST_P(Liveliness, KilledServiceIsReportedLostWithinItsLease) {
  const Service& victim = *GetParam().victim;
  const Service& observer = *GetParam().observer;
  NetNamespace ns("live");
  Process watcher(observer.name, service_command(observer), in_namespace(ns));
  Process doomed(victim.name, service_command(victim), in_namespace(ns));
  ASSERT_TRUE(watcher.wait_for_line(peer_seen(victim.name), milliseconds(3000)))
      << observer.name << " never saw " << victim.name;
  const std::size_t seen_at = watcher.line_count();

  const auto killed = doomed.kill_hard();
  const auto st = doomed.exit_status();
  ASSERT_TRUE(st.has_value());
  EXPECT_EQ(st->term_signal, SIGKILL);
  const auto lost =
      watcher.wait_for_line(peer_lost(victim.name), milliseconds(5000), Stream::kAny, seen_at);
  ASSERT_TRUE(lost.has_value()) << observer.name << " did not report " << victim.name
                                << " lost within 5 s of SIGKILL";
  const double dt = seconds(lost->arrived - killed);
  std::cout << observer.name << " reported " << victim.name << " lost " << dt
            << " s after SIGKILL (lease 1 s)\n";
  EXPECT_LT(dt, kLostBound_s);
  // It must not have been reported before the kill either.
  EXPECT_GT(dt, 0.0);
  // The survivor keeps running and stops cleanly.
  const auto w = watcher.stop(milliseconds(1500));
  EXPECT_TRUE(w.exited && w.exit_code == 0) << w.describe();
}

INSTANTIATE_TEST_SUITE_P(Services, Liveliness,
                         testing::Values(KillCase{&kControl, &kMapping},
                                         KillCase{&kMapping, &kControl}),
                         [](const testing::TestParamInfo<KillCase>& param_info) {
                           return param_info.param.victim == &kControl ? "KillControl" : "KillMapping";
                         });

}  // namespace
}  // namespace dozer::itest
