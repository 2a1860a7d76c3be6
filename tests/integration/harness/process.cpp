#include "process.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <sched.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <sstream>
#include <stdexcept>

namespace dozer::itest {
namespace {

// After the child has exited, how long to keep reading pipes a grandchild may still hold open.
constexpr Duration kDrainAfterExit{500};

std::string resolve_executable(const std::string& name) {
  if (name.find('/') != std::string::npos) {
    return name;
  }
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path != nullptr ? path : "/usr/sbin:/usr/bin:/sbin:/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    const std::string candidate = dir + "/" + name;
    if (::access(candidate.c_str(), X_OK) == 0) {
      return candidate;
    }
  }
  throw std::runtime_error("executable not found in PATH: " + name);
}

// Raw syscalls: glibc 2.36's <sys/pidfd.h> lacks C linkage for C++.
int pidfd_open(pid_t pid) { return static_cast<int>(::syscall(SYS_pidfd_open, pid, 0U)); }
int pidfd_send_signal(int pidfd, int sig) {
  return static_cast<int>(::syscall(SYS_pidfd_send_signal, pidfd, sig, nullptr, 0U));
}

std::string join(const std::vector<std::string>& words) {
  std::string out;
  for (const auto& w : words) {
    out += (out.empty() ? "" : " ") + w;
  }
  return out;
}

bool verbose() {
  const char* v = std::getenv("DOZER_ITEST_VERBOSE");
  return v != nullptr && std::string(v) != "0";
}

}  // namespace

std::string ExitStatus::describe() const {
  if (exited) {
    return "exit code " + std::to_string(exit_code);
  }
  return "killed by signal " + std::to_string(term_signal) + " (" + strsignal(term_signal) + ")";
}

std::vector<std::string> minimal_environment() {
  std::vector<std::string> env = {"LANG=C", "HOME=/root"};
  const char* path = std::getenv("PATH");
  env.push_back(std::string("PATH=") + (path != nullptr ? path : "/usr/sbin:/usr/bin:/sbin:/bin"));
  return env;
}

Process::Process(std::string label, std::vector<std::string> argv, SpawnOptions options)
    : label_(std::move(label)),
      argv_(std::move(argv)),
      transcript_on_failure_(options.transcript_on_failure) {
  if (argv_.empty()) {
    throw std::invalid_argument("Process " + label_ + ": empty argv");
  }
  const std::string executable = resolve_executable(argv_[0]);
  if (options.env.empty()) {
    options.env = minimal_environment();
  }

  // Everything the child needs is prepared before fork: between fork and exec only
  // async-signal-safe calls are made.
  std::vector<char*> c_argv;
  for (auto& a : argv_) {
    c_argv.push_back(a.data());
  }
  c_argv.push_back(nullptr);
  std::vector<char*> c_env;
  for (auto& e : options.env) {
    c_env.push_back(e.data());
  }
  c_env.push_back(nullptr);

  int netns_fd = -1;
  if (!options.netns.empty()) {
    const std::string ns_path = "/run/netns/" + options.netns;
    netns_fd = ::open(ns_path.c_str(), O_RDONLY | O_CLOEXEC);
    if (netns_fd < 0) {
      throw std::runtime_error("Process " + label_ + ": cannot open " + ns_path + ": " +
                               std::strerror(errno));
    }
  }
  const int null_fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  std::array<int, 2> out_pipe{-1, -1};
  std::array<int, 2> err_pipe{-1, -1};
  std::array<int, 2> exec_pipe{-1, -1};  // carries errno if exec fails; EOF when exec succeeds
  if (null_fd < 0 || ::pipe2(out_pipe.data(), O_CLOEXEC) != 0 ||
      ::pipe2(err_pipe.data(), O_CLOEXEC) != 0 || ::pipe2(exec_pipe.data(), O_CLOEXEC) != 0) {
    throw std::runtime_error("Process " + label_ + ": pipe: " + std::strerror(errno));
  }
  const char* workdir =
      options.working_directory.empty() ? nullptr : options.working_directory.c_str();
  const pid_t parent = ::getpid();

  started_ = Clock::now();
  pid_ = ::fork();
  if (pid_ < 0) {
    throw std::runtime_error("Process " + label_ + ": fork: " + std::strerror(errno));
  }
  if (pid_ == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) {
      ::_exit(127);
    }
    int err = 0;
    if (netns_fd >= 0 && ::setns(netns_fd, CLONE_NEWNET) != 0) {
      err = errno;
    } else if (workdir != nullptr && ::chdir(workdir) != 0) {
      err = errno;
    } else if (::dup2(null_fd, 0) < 0 || ::dup2(out_pipe[1], 1) < 0 ||
               ::dup2(err_pipe[1], 2) < 0) {
      err = errno;
    } else {
      ::execve(executable.c_str(), c_argv.data(), c_env.data());
      err = errno;
    }
    [[maybe_unused]] const auto n = ::write(exec_pipe[1], &err, sizeof err);
    ::_exit(127);
  }

  ::close(out_pipe[1]);
  ::close(err_pipe[1]);
  ::close(exec_pipe[1]);
  ::close(null_fd);
  if (netns_fd >= 0) {
    ::close(netns_fd);
  }
  out_fd_ = out_pipe[0];
  err_fd_ = err_pipe[0];
  pidfd_ = pidfd_open(pid_);

  int child_errno = 0;
  const auto n = ::read(exec_pipe[0], &child_errno, sizeof child_errno);
  ::close(exec_pipe[0]);
  if (n == static_cast<ssize_t>(sizeof child_errno) || pidfd_ < 0) {
    const int err = n > 0 ? child_errno : errno;
    if (pidfd_ >= 0) {
      siginfo_t info{};
      ::waitid(P_PIDFD, static_cast<id_t>(pidfd_), &info, WEXITED);
      ::close(pidfd_);
    } else {
      ::waitpid(pid_, nullptr, 0);
    }
    ::close(out_fd_);
    ::close(err_fd_);
    throw std::runtime_error("Process " + label_ + ": cannot start " + join(argv_) + ": " +
                             std::strerror(err));
  }
  reader_ = std::thread([this] { pump(); });
}

Process::~Process() {
  try {
    stop();
  } catch (const std::exception& e) {
    ADD_FAILURE() << e.what();
  }
  if (reader_.joinable()) {
    reader_.join();
  }
  if (pidfd_ >= 0) {
    ::close(pidfd_);
  }
  const bool failed = ::testing::Test::HasFailure();
  if (verbose() || (failed && transcript_on_failure_)) {
    std::cerr << transcript();
  }
}

void Process::pump() {
  std::array<std::string, 2> partial;
  std::array<int, 2> fds{out_fd_, err_fd_};
  std::optional<Clock::time_point> exited_at;
  auto emit = [this](Stream s, std::string text) {
    std::lock_guard lock(mutex_);
    lines_.push_back(Line{s, std::move(text), Clock::now()});
    changed_.notify_all();
  };
  while (fds[0] >= 0 || fds[1] >= 0) {
    std::array<pollfd, 3> pfds{};
    nfds_t count = 0;
    std::array<int, 3> which{};
    for (int i = 0; i < 2; ++i) {
      if (fds[static_cast<std::size_t>(i)] >= 0) {
        pfds[count] = pollfd{fds[static_cast<std::size_t>(i)], POLLIN, 0};
        which[count++] = i;
      }
    }
    if (!exited_at) {
      pfds[count] = pollfd{pidfd_, POLLIN, 0};
      which[count++] = 2;
    }
    int timeout_ms = 200;
    if (exited_at) {
      const auto left =
          std::chrono::duration_cast<Duration>(*exited_at + kDrainAfterExit - Clock::now());
      if (left.count() <= 0) {
        break;
      }
      timeout_ms = static_cast<int>(left.count());
    }
    const int ready = ::poll(pfds.data(), count, timeout_ms);
    if (ready < 0 && errno != EINTR) {
      break;
    }
    for (nfds_t k = 0; k < count; ++k) {
      if (pfds[k].revents == 0) {
        continue;
      }
      if (which[k] == 2) {
        siginfo_t info{};
        if (::waitid(P_PIDFD, static_cast<id_t>(pidfd_), &info, WEXITED) == 0) {
          ExitStatus st;
          st.when = Clock::now();
          st.exited = info.si_code == CLD_EXITED;
          st.exit_code = st.exited ? info.si_status : -1;
          st.term_signal = st.exited ? 0 : info.si_status;
          exited_at = st.when;
          std::lock_guard lock(mutex_);
          exit_ = st;
          changed_.notify_all();
        }
        continue;
      }
      const auto i = static_cast<std::size_t>(which[k]);
      std::array<char, 4096> buf{};
      const auto n = ::read(fds[i], buf.data(), buf.size());
      if (n <= 0) {
        if (n < 0 && errno == EINTR) {
          continue;
        }
        ::close(fds[i]);
        fds[i] = -1;
        continue;
      }
      partial[i].append(buf.data(), static_cast<std::size_t>(n));
      std::size_t nl = 0;
      while ((nl = partial[i].find('\n')) != std::string::npos) {
        emit(i == 0 ? Stream::kStdout : Stream::kStderr, partial[i].substr(0, nl));
        partial[i].erase(0, nl + 1);
      }
    }
  }
  for (std::size_t i = 0; i < 2; ++i) {
    if (!partial[i].empty()) {
      emit(i == 0 ? Stream::kStdout : Stream::kStderr, partial[i]);
    }
    if (fds[i] >= 0) {
      ::close(fds[i]);
    }
  }
  // A child that closed its pipes early is still reaped here.
  if (!exited_at) {
    siginfo_t info{};
    if (::waitid(P_PIDFD, static_cast<id_t>(pidfd_), &info, WEXITED) == 0) {
      ExitStatus st;
      st.when = Clock::now();
      st.exited = info.si_code == CLD_EXITED;
      st.exit_code = st.exited ? info.si_status : -1;
      st.term_signal = st.exited ? 0 : info.si_status;
      std::lock_guard lock(mutex_);
      exit_ = st;
    }
  }
  std::lock_guard lock(mutex_);
  pipes_closed_ = true;
  changed_.notify_all();
}

std::optional<Line> Process::wait_for_line(const std::regex& pattern, Duration timeout,
                                           Stream stream, std::size_t from) {
  const auto deadline = Clock::now() + timeout;
  std::unique_lock lock(mutex_);
  std::size_t next = from;
  for (;;) {
    for (; next < lines_.size(); ++next) {
      const Line& line = lines_[next];
      if ((stream == Stream::kAny || line.stream == stream) &&
          std::regex_search(line.text, pattern)) {
        return line;
      }
    }
    if (pipes_closed_) {
      return std::nullopt;
    }
    if (changed_.wait_until(lock, deadline) == std::cv_status::timeout) {
      // One last scan of lines that arrived with the timeout.
      for (; next < lines_.size(); ++next) {
        if ((stream == Stream::kAny || lines_[next].stream == stream) &&
            std::regex_search(lines_[next].text, pattern)) {
          return lines_[next];
        }
      }
      return std::nullopt;
    }
  }
}

bool Process::wait_drained(Duration timeout) {
  std::unique_lock lock(mutex_);
  return changed_.wait_for(lock, timeout, [this] { return pipes_closed_; });
}

std::optional<ExitStatus> Process::wait_exit(Duration timeout) {
  std::unique_lock lock(mutex_);
  changed_.wait_for(lock, timeout, [this] { return exit_.has_value(); });
  return exit_;
}

void Process::signal(int sig) {
  {
    std::lock_guard lock(mutex_);
    if (exit_) {
      return;
    }
  }
  pidfd_send_signal(pidfd_, sig);
}

ExitStatus Process::stop(Duration grace) {
  if (auto st = exit_status()) {
    return *st;
  }
  signal(SIGTERM);
  if (auto st = wait_exit(grace)) {
    return *st;
  }
  signal(SIGKILL);
  if (auto st = wait_exit(Duration(5000))) {
    return *st;
  }
  throw std::runtime_error("Process " + label_ + " (pid " + std::to_string(pid_) +
                           ") did not end after SIGKILL");
}

Clock::time_point Process::kill_hard() {
  const auto sent = Clock::now();
  signal(SIGKILL);
  wait_exit(Duration(5000));
  return sent;
}

std::optional<ExitStatus> Process::exit_status() const {
  std::lock_guard lock(mutex_);
  return exit_;
}

std::vector<Line> Process::lines() const {
  std::lock_guard lock(mutex_);
  return lines_;
}

std::size_t Process::line_count() const {
  std::lock_guard lock(mutex_);
  return lines_.size();
}

std::string Process::text(Stream stream) const {
  std::lock_guard lock(mutex_);
  std::string out;
  for (const auto& line : lines_) {
    if (stream == Stream::kAny || line.stream == stream) {
      out += line.text + "\n";
    }
  }
  return out;
}

std::string Process::transcript() const {
  std::lock_guard lock(mutex_);
  std::ostringstream out;
  out << "----- " << label_ << " (pid " << pid_ << "): " << join(argv_) << "\n";
  for (const auto& line : lines_) {
    const auto ms = std::chrono::duration_cast<Duration>(line.arrived - started_).count();
    out << "  [" << label_ << " +" << ms << " ms " << (line.stream == Stream::kStdout ? "out" : "err")
        << "] " << line.text << "\n";
  }
  out << "----- " << label_ << ": "
      << (exit_ ? exit_->describe() : std::string("still running")) << "\n";
  return out.str();
}

CommandResult run_command(std::vector<std::string> argv, Duration timeout,
                          SpawnOptions options) {
  options.transcript_on_failure = false;
  Process p(argv.empty() ? std::string("?") : argv[0], std::move(argv), std::move(options));
  auto st = p.wait_exit(timeout);
  CommandResult r;
  r.status = st ? *st : p.stop(Duration(500));
  if (!st) {
    r.err = "timed out after " + std::to_string(timeout.count()) + " ms\n";
  }
  p.wait_drained(Duration(1000));
  r.out = p.text(Stream::kStdout);
  r.err += p.text(Stream::kStderr);
  return r;
}

std::string run_checked(std::vector<std::string> argv, Duration timeout, SpawnOptions options) {
  const std::string command = join(argv);
  auto r = run_command(std::move(argv), timeout, std::move(options));
  if (!r.ok()) {
    throw std::runtime_error("command failed (" + r.status.describe() + "): " + command + "\n" +
                             r.err);
  }
  return r.out;
}

}  // namespace dozer::itest
