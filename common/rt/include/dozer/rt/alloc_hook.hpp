// Counts heap allocations in the process, for tests that prove a code path does not allocate
// (link dozer::rt_alloc_hook into the test only). Replaces the global operator new/delete and,
// except under AddressSanitizer, malloc/calloc/realloc/free (forwarding to glibc).
//
//   const auto before = dozer::rt::allocation_count();
//   run_cycles();
//   EXPECT_EQ(dozer::rt::allocation_count() - before, 0u);
#pragma once

#include <cstdint>

namespace dozer::rt {

// Allocations (operator new of any form, malloc, calloc, realloc) since process start, all threads.
std::uint64_t allocation_count();
// Whether malloc-family calls are counted too (false under AddressSanitizer).
bool counts_malloc();

}  // namespace dozer::rt
