// The service shell's exit codes (shell.hpp): a setup that fails at run time is one line on
// stderr and exit code 1, not an uncaught exception (abort, core dump).
#include "dozer/service/shell.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>

namespace dozer::service {
namespace {

// Runs the shell in a child process (the shell's StopSignal must come before any other thread,
// which this test binary's earlier tests would violate), its stderr into a file. Returns the
// child's wait status and what it wrote.
using Setup = std::function<detail::Holder(dds::WaitLoop&, Supervisor&)>;
std::pair<int, std::string> run_child(const Setup& setup) {
  const std::string err_file = "/tmp/dozer-shell-test-" + std::to_string(::getpid()) + ".err";
  const pid_t child = ::fork();
  if (child == 0) {
    if (std::freopen(err_file.c_str(), "w", stderr) == nullptr) _exit(90);
    CommonConfig common;
    common.dds.profile_file = std::string(DOZER_SOURCE_DIR) + "/deploy/fastdds/loopback.xml";
    common.log.level = "error";
    const Spec spec{"dozer-shelltest", "config/none.yaml", "shell test"};
    const int code = detail::run_shell(spec, common, "/etc/dozer/none.yaml",
                                       [&](dds::Participant&, dds::WaitLoop& loop, HealthPublisher&,
                                           Supervisor& supervisor) { return setup(loop, supervisor); });
    std::fflush(stderr);
    _exit(code);
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  std::ifstream in(err_file);
  std::stringstream ss;
  ss << in.rdbuf();
  std::remove(err_file.c_str());
  return {status, ss.str()};
}

TEST(Shell, ARuntimeFailureInSetupIsOneLineAndExitCode1) {
  const auto [status, err] = run_child([](dds::WaitLoop&, Supervisor&) -> detail::Holder {
    throw std::runtime_error("CAN tunnel: bind 127.0.0.1:29511: Address already in use");
  });
  ASSERT_TRUE(WIFEXITED(status)) << "died from signal " << WTERMSIG(status) << "\n" << err;
  EXPECT_EQ(WEXITSTATUS(status), 1);
  EXPECT_EQ(err, "dozer-shelltest: error: CAN tunnel: bind 127.0.0.1:29511: Address already in use\n");
}

TEST(Shell, AConfigErrorInSetupIsBadInputExitCode2) {
  const auto [status, err] = run_child([](dds::WaitLoop&, Supervisor&) -> detail::Holder {
    throw config::Error("/etc/dozer/none.yaml", 0, 0, "rt.can", "rt.can = can9: no such interface");
  });
  ASSERT_TRUE(WIFEXITED(status)) << "died from signal " << WTERMSIG(status) << "\n" << err;
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_NE(err.find("dozer-shelltest: error: /etc/dozer/none.yaml"), std::string::npos) << err;
  EXPECT_NE(err.find("rt.can = can9"), std::string::npos) << err;
}

// A service with one worker thread; its destructor joins it and leaves a marker file (what
// dozer-mapping's store write on shutdown stands for).
struct Worker {
  std::thread thread;
  std::string marker;
  ~Worker() {
    if (thread.joinable()) thread.join();
    std::ofstream(marker) << "destroyed";
  }
};

TEST(Shell, AnExceptionInAWorkerThreadEndsTheProcessWithExitCode1AfterDestroyingTheService) {
  const std::string marker = "/tmp/dozer-shell-test-" + std::to_string(::getpid()) + ".worker";
  std::remove(marker.c_str());
  const auto [status, err] = run_child([&](dds::WaitLoop&, Supervisor& supervisor) -> detail::Holder {
    auto w = std::make_shared<Worker>();
    w->marker = marker;
    w->thread = std::thread([&supervisor] {
      supervisor.guard("test worker", [] {
        std::this_thread::sleep_for(std::chrono::milliseconds(300));
        throw std::runtime_error("tile 3,4: disk on fire");
      });
    });
    return w;
  });
  ASSERT_TRUE(WIFEXITED(status)) << "died from signal " << WTERMSIG(status) << "\n" << err;
  EXPECT_EQ(WEXITSTATUS(status), 1);
  std::ifstream in(marker);
  std::string got;
  in >> got;
  EXPECT_EQ(got, "destroyed") << "the service was not destroyed before the exit";
  std::remove(marker.c_str());
}

TEST(Shell, AnExceptionInAWaitSetHandlerEndsTheProcessWithExitCode1) {
  auto guard = std::make_shared<eprosima::fastdds::dds::GuardCondition>();
  const auto [status, err] = run_child([&](dds::WaitLoop& loop, Supervisor&) -> detail::Holder {
    loop.add(*guard, [] { throw std::out_of_range("handler: index 7 of 3"); });
    std::thread([g = guard] {
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
      g->set_trigger_value(true);
    }).detach();
    return guard;
  });
  ASSERT_TRUE(WIFEXITED(status)) << "died from signal " << WTERMSIG(status) << "\n" << err;
  EXPECT_EQ(WEXITSTATUS(status), 1);
}

TEST(Supervisor, ProgressIsReportedOnlyWhileEveryWatchedCounterAdvances) {
  Supervisor s;
  std::atomic<std::uint64_t> loop{0};
  std::atomic<std::uint64_t> worker{0};
  s.watch("rt loop", loop, std::chrono::milliseconds(100));
  s.watch("worker", worker, std::chrono::milliseconds(1000));
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::string> stalled;
  using std::chrono::milliseconds;
  EXPECT_TRUE(s.progressing(t0 + milliseconds(50), stalled));
  loop = 1;
  EXPECT_TRUE(s.progressing(t0 + milliseconds(120), stalled));
  EXPECT_TRUE(s.progressing(t0 + milliseconds(200), stalled));  // 80 ms since the change
  EXPECT_FALSE(s.progressing(t0 + milliseconds(260), stalled));
  EXPECT_EQ(stalled, std::vector<std::string>{"rt loop"});
  loop = 2;
  EXPECT_TRUE(s.progressing(t0 + milliseconds(270), stalled));
  EXPECT_TRUE(stalled.empty());
  loop = 3;
  EXPECT_FALSE(s.progressing(t0 + milliseconds(1100), stalled));
  EXPECT_EQ(stalled, std::vector<std::string>{"worker"});
  EXPECT_FALSE(s.failed());
  s.fail("worker", "boom");
  s.fail("other", "later");
  EXPECT_TRUE(s.failed());
  EXPECT_EQ(s.failure(), "worker failed: boom");
}

}  // namespace
}  // namespace dozer::service
