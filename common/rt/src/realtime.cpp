#include "dozer/rt/realtime.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>
#include <string>

namespace dozer::rt {

SetupResult lock_memory() {
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) return {true, "memory locked (mlockall)"};
  const int err = errno;
  return {false, std::string("WARNING: mlockall failed (") + std::strerror(err) +
                     "): pages may fault in the real-time loop; grant CAP_IPC_LOCK or raise "
                     "`ulimit -l` (LimitMEMLOCK=infinity in the systemd unit)"};
}

SetupResult set_fifo_priority(int priority) {
  sched_param sp{};
  sp.sched_priority = priority;
  const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
  if (err == 0) return {true, "SCHED_FIFO priority " + std::to_string(priority)};
  return {false, "WARNING: SCHED_FIFO priority " + std::to_string(priority) + " not permitted (" +
                     std::strerror(err) +
                     "): the loop runs with normal scheduling and may miss deadlines; grant "
                     "CAP_SYS_NICE or an rtprio limit (LimitRTPRIO=80 in the systemd unit)"};
}

void prefault_stack(std::size_t bytes) {
  constexpr std::size_t kMax = 1024 * 1024;
  if (bytes > kMax) bytes = kMax;
  volatile unsigned char* p = static_cast<unsigned char*>(__builtin_alloca(bytes));
  for (std::size_t i = 0; i < bytes; i += 4096) p[i] = 0;
}

}  // namespace dozer::rt
