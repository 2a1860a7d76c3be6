// Process and thread set-up for real-time work: lock memory (mlockall) and run the calling
// thread under SCHED_FIFO. Both need privileges (CAP_IPC_LOCK / CAP_SYS_NICE or an rtprio
// limit); without them they fail and say so, and the service keeps running with normal
// scheduling. Call at start-up, never from the loop (the messages allocate).
#pragma once

#include <cstddef>
#include <string>

namespace dozer::rt {

struct SetupResult {
  bool ok = false;
  std::string message;  // what was done, or why not and how to permit it
};

// mlockall(MCL_CURRENT | MCL_FUTURE).
SetupResult lock_memory();
// SCHED_FIFO at `priority` (1..99) for the calling thread.
SetupResult set_fifo_priority(int priority);
// Touches `bytes` of stack so later growth does not page-fault in the loop.
void prefault_stack(std::size_t bytes = 256 * 1024);

}  // namespace dozer::rt
