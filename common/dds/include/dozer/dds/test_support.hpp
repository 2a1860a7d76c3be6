// Helpers for tests that start real Fast DDS participants in one process (header only; not for
// services): options on the loopback-only profile with a domain of this process's own, so
// parallel test processes do not see each other, and a bounded wait for a condition.
#pragma once

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>
#include <thread>

#include "dozer/dds/participant.hpp"

namespace dozer::dds::testing {

// Claims a DDS domain in 100–199 that no other holder has (DDS domains are separate discovery
// spaces): an exclusive flock on /tmp/dozer-dds-test-domain-<d>.lock, trying `first` (default
// 100 + pid % 100) first and going up, 199 wrapping to 100. The lock is held until the process
// ends (the kernel drops it then, also on a crash); each call claims one more domain.
inline int claim_test_domain(int first = -1) {
  const int start = first >= 100 && first <= 199 ? first - 100 : static_cast<int>(getpid() % 100);
  for (int i = 0; i < 100; ++i) {
    const int d = 100 + (start + i) % 100;
    const std::string path = "/tmp/dozer-dds-test-domain-" + std::to_string(d) + ".lock";
    const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd < 0) continue;
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) return d;  // fd stays open: the lock is ours
    ::close(fd);
  }
  std::fprintf(stderr, "claim_test_domain: all of 100-199 are held; using %d unlocked\n", 100 + start);
  return 100 + start;
}

// This process's test domain: claimed on the first call, the same afterwards (a child made by
// fork() keeps its parent's). Two test processes running at once never share one; the process
// id alone did not ensure that (ids equal modulo 100 met, and so did the tests of one binary on
// a fixed domain, which ctest runs as separate processes).
inline int test_domain() {
  static const int domain = claim_test_domain();
  return domain;
}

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
