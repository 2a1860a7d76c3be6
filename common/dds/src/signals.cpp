#include "dozer/dds/signals.hpp"

#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <cerrno>

namespace dozer::dds {

namespace {
std::atomic<int> g_received{0};
}

StopSignal::StopSignal(std::function<void(int)> on_signal) : on_signal_(std::move(on_signal)) {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGUSR2);  // internal: wakes the waiter at destruction
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  thread_ = std::thread([this, set] {
    for (;;) {
      int sig = 0;
      if (sigwait(&set, &sig) != 0) continue;
      if (sig == SIGUSR2) {
        if (stopping_.load()) return;
        continue;  // not ours (someone else's SIGUSR2): keep waiting for SIGINT/SIGTERM
      }
      g_received.store(sig);
      if (on_signal_) on_signal_(sig);
    }
  });
}

StopSignal::~StopSignal() {
  stopping_.store(true);
  pthread_kill(thread_.native_handle(), SIGUSR2);
  thread_.join();
}

int StopSignal::received() const { return g_received.load(); }

}  // namespace dozer::dds
