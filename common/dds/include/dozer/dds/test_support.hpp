// Helpers for tests that start real Fast DDS participants in one process (header only; not for
// services): options on the loopback-only profile with a domain of this process's own, so
// parallel test processes do not see each other, and a bounded wait for a condition.
#pragma once

#include <unistd.h>

#include <chrono>
#include <string>
#include <thread>

#include "dozer/dds/participant.hpp"

namespace dozer::dds::testing {

// Domain 100–199 from the process id (DDS domains are separate discovery spaces).
inline int test_domain() { return 100 + static_cast<int>(getpid() % 100); }

// A participant named `name` on `profile_file` (the repository's loopback.xml for in-tree tests).
inline ParticipantOptions loopback_options(const std::string& name, const std::string& profile_file) {
  ParticipantOptions o;
  o.domain = test_domain();
  o.profile_file = profile_file;
  o.name = name;
  return o;
}

// Polls `pred` every 10 ms until it holds or `timeout` has passed; returns its last value.
template <typename Pred>
bool wait_until(Pred pred, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return pred();
}

}  // namespace dozer::dds::testing
