#pragma once
// Clean shutdown on SIGINT/SIGTERM: the signals are blocked in every thread and a dedicated
// thread waits for them with sigwait(), then calls the callback (an ordinary function call, not a
// signal handler, so it may take locks, log, or trigger a guard condition).

#include <atomic>
#include <functional>
#include <thread>

namespace dozer::dds {

class StopSignal {
 public:
  // Blocks SIGINT and SIGTERM in the calling thread (and so in every thread it starts later):
  // construct it first in main(), before any participant or other thread exists.
  explicit StopSignal(std::function<void(int signal)> on_signal);
  // Unblocks the waiting thread and joins it.
  ~StopSignal();
  StopSignal(const StopSignal&) = delete;
  StopSignal& operator=(const StopSignal&) = delete;

  // The signal received, 0 if none yet.
  int received() const;

 private:
  std::function<void(int)> on_signal_;
  std::atomic<bool> stopping_{false};  // set by the destructor before it wakes the thread
  std::thread thread_;
};

}  // namespace dozer::dds
