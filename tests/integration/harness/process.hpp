// A child process of an integration test: started by fork+exec (optionally inside a network
// namespace), its stdout and stderr captured line by line with the time each line arrived, and
// ended by its PID when the owning object goes away — also when the test fails or throws.
//
// Signals go through a pidfd, so a PID that was reaped and reused can never be signalled.
// Children also get PR_SET_PDEATHSIG(SIGKILL): if the test process itself is killed (ctest
// timeout), the children do not outlive it.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

namespace dozer::itest {

using Clock = std::chrono::steady_clock;
using Duration = std::chrono::milliseconds;

enum class Stream { kStdout, kStderr, kAny };

struct Line {
  Stream stream;
  std::string text;
  Clock::time_point arrived;  // when the harness read it (an upper bound on when it was written)
};

// How a process ended: exit code, or the signal that killed it.
struct ExitStatus {
  bool exited = false;  // true: exit_code is valid; false: killed by term_signal
  int exit_code = -1;
  int term_signal = 0;
  Clock::time_point when;
  std::string describe() const;
};

struct SpawnOptions {
  std::string netns;              // name under /run/netns; empty: the test's own namespace
  std::vector<std::string> env;   // "KEY=VALUE", the child's whole environment
  std::string working_directory;  // empty: the test's own working directory
  bool transcript_on_failure = true;  // print captured output when the test has failed
};

// The environment children get by default: PATH, HOME, LANG=C, nothing else (so a developer's
// DOZER_* or FASTRTPS_* variables cannot change what a test measures).
std::vector<std::string> minimal_environment();

class Process {
 public:
  // Starts argv[0] (an absolute path or a name looked up in PATH). `label` names the process in
  // transcripts. Throws std::runtime_error if the process cannot be started.
  Process(std::string label, std::vector<std::string> argv, SpawnOptions options = {});
  ~Process();  // stop() unless already ended; prints the transcript if the test has failed
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  const std::string& label() const { return label_; }
  pid_t pid() const { return pid_; }
  Clock::time_point started() const { return started_; }

  // The first line (at index >= from) matching `pattern`, waiting up to `timeout` for it.
  // Returns nullopt on timeout, or as soon as the process ended without printing it.
  std::optional<Line> wait_for_line(const std::regex& pattern, Duration timeout,
                                    Stream stream = Stream::kAny, std::size_t from = 0);
  // Waits up to `timeout` for the process to end by itself.
  std::optional<ExitStatus> wait_exit(Duration timeout);
  // Waits up to `timeout` until all output has been read (pipes closed); true if so.
  bool wait_drained(Duration timeout);
  // SIGTERM, then SIGKILL if it has not ended after `grace`. Returns how it ended.
  ExitStatus stop(Duration grace = Duration(2000));
  // SIGKILL now and reap; returns the time the signal was sent.
  Clock::time_point kill_hard();

  std::optional<ExitStatus> exit_status() const;
  std::vector<Line> lines() const;  // everything captured so far
  std::size_t line_count() const;
  std::string text(Stream stream = Stream::kAny) const;  // captured lines joined by '\n'
  std::string transcript() const;                        // labelled, for failure messages

 private:
  void pump();  // reader thread: pipes and pidfd until EOF and exit
  void signal(int sig);

  std::string label_;
  std::vector<std::string> argv_;
  bool transcript_on_failure_ = true;
  pid_t pid_ = -1;
  int pidfd_ = -1;
  Clock::time_point started_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<Line> lines_;
  std::optional<ExitStatus> exit_;
  bool pipes_closed_ = false;
  std::thread reader_;
  int out_fd_ = -1;
  int err_fd_ = -1;
};

// Runs a command to completion (bounded by `timeout`, then killed) and returns its status and
// output. For short helper commands: ip, sysctl, cat, systemd-analyze.
struct CommandResult {
  ExitStatus status;
  std::string out;
  std::string err;
  bool ok() const { return status.exited && status.exit_code == 0; }
};
CommandResult run_command(std::vector<std::string> argv, Duration timeout = Duration(10000),
                          SpawnOptions options = {});
// run_command that throws std::runtime_error (with the command and its stderr) unless it
// exits 0.
std::string run_checked(std::vector<std::string> argv, Duration timeout = Duration(10000),
                        SpawnOptions options = {});

}  // namespace dozer::itest
