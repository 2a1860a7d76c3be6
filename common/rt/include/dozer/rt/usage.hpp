// What this process and thread have used (Linux): CPU time [s] from the kernel's per-thread and
// per-process clocks, and the resident set size [byte] from /proc/self/statm. For Health
// gauges and run summaries (the mapping service's cpu_pct, rss_mib), not for the RT path: each
// call is a system call, and resident_bytes() reads a file.
#pragma once

#include <cstddef>

namespace dozer::rt {

double thread_cpu_seconds();   // [s] CPU time of the calling thread (CLOCK_THREAD_CPUTIME_ID)
double process_cpu_seconds();  // [s] CPU time of all threads of the process (CLOCK_PROCESS_CPUTIME_ID)
std::size_t resident_bytes();  // [byte] resident set size now; 0 when /proc is not readable
std::size_t peak_resident_bytes();  // [byte] the process's peak resident set (getrusage ru_maxrss)

}  // namespace dozer::rt
