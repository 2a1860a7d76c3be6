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

namespace dozer::service {
namespace {

// Runs the shell in a child process (the shell's StopSignal must come before any other thread,
// which this test binary's earlier tests would violate), its stderr into a file. Returns the
// child's wait status and what it wrote.
std::pair<int, std::string> run_child(const std::function<detail::Holder()>& setup) {
  const std::string err_file = "/tmp/dozer-shell-test-" + std::to_string(::getpid()) + ".err";
  const pid_t child = ::fork();
  if (child == 0) {
    if (std::freopen(err_file.c_str(), "w", stderr) == nullptr) _exit(90);
    CommonConfig common;
    common.dds.profile_file = std::string(DOZER_SOURCE_DIR) + "/deploy/fastdds/loopback.xml";
    common.log.level = "error";
    const Spec spec{"dozer-shelltest", "config/none.yaml", "shell test"};
    const int code = detail::run_shell(spec, common, "/etc/dozer/none.yaml",
                                       [&](dds::Participant&, dds::WaitLoop&, HealthPublisher&) { return setup(); });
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
  const auto [status, err] = run_child([]() -> detail::Holder {
    throw std::runtime_error("CAN tunnel: bind 127.0.0.1:29511: Address already in use");
  });
  ASSERT_TRUE(WIFEXITED(status)) << "died from signal " << WTERMSIG(status) << "\n" << err;
  EXPECT_EQ(WEXITSTATUS(status), 1);
  EXPECT_EQ(err, "dozer-shelltest: error: CAN tunnel: bind 127.0.0.1:29511: Address already in use\n");
}

TEST(Shell, AConfigErrorInSetupIsBadInputExitCode2) {
  const auto [status, err] = run_child([]() -> detail::Holder {
    throw config::Error("/etc/dozer/none.yaml", 0, 0, "rt.can", "rt.can = can9: no such interface");
  });
  ASSERT_TRUE(WIFEXITED(status)) << "died from signal " << WTERMSIG(status) << "\n" << err;
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_NE(err.find("dozer-shelltest: error: /etc/dozer/none.yaml"), std::string::npos) << err;
  EXPECT_NE(err.find("rt.can = can9"), std::string::npos) << err;
}

}  // namespace
}  // namespace dozer::service
