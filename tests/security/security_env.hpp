// What the security tests share: DDS Security documents generated at test time (never committed)
// by deploy/security/dozer-security-setup, the environments that give a process an identity on
// the two-computer link (deploy/fastdds/machine-secure.xml), and a packet capture of one veth end
// (an AF_PACKET socket opened inside the test's network namespace).
#pragma once

#include <sys/types.h>

#include <atomic>
#include <filesystem>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "dozer_itest.hpp"

namespace dozer::security_test {

namespace fs = std::filesystem;

// Every identity the tests use: the machine's roles, a valid identity with no right to any
// command topic ("dozer-intruder"), "dozer-forger" whose certificate is genuine but whose
// permissions it signed itself (forger_dir()), and "dozer-revoked", an operator station whose
// certificate was revoked (stale_dir(): the documents as they were before, empty CRL).
inline const std::vector<std::string> kIdentities{"dozer-mapping",  "dozer-control",  "dozer-sim",
                                                  "dozer-operator", "dozer-spy",      "dozer-intruder",
                                                  "dozer-forger",   "dozer-revoked:dozer-operator"};

// A fresh temporary directory with the machine's documents (dir(), dozer-revoked's certificate in
// its CRL), the forger's (forger_dir(): the genuine identity CA and the forger's genuine
// certificate and key, but a permissions CA of its own that signed a governance and permissions
// letting it publish everything) and the machine's as they were before the revocation
// (stale_dir()). Removed when the object goes away.
class Provisioned {
 public:
  Provisioned();
  ~Provisioned();
  Provisioned(const Provisioned&) = delete;
  Provisioned& operator=(const Provisioned&) = delete;
  const fs::path& dir() const { return dir_; }
  const fs::path& forger_dir() const { return forger_; }
  const fs::path& stale_dir() const { return stale_; }

 private:
  fs::path root_, dir_, forger_, stale_;
};

// The secure two-computer environment of side A (`side_a`) or B of `link`, as identity `id` with
// the documents in `dir`.
std::vector<std::string> secure_env(const itest::VethLink& link, bool side_a, const fs::path& dir,
                                    const std::string& id);

// Every frame seen on `dev` in namespace `ns` (both directions) from construction to stop().
class LinkCapture {
 public:
  LinkCapture(const itest::NetNamespace& ns, const std::string& dev);
  ~LinkCapture();
  LinkCapture(const LinkCapture&) = delete;
  LinkCapture& operator=(const LinkCapture&) = delete;
  void stop();
  std::size_t frames() const { return frames_; }
  std::size_t bytes() const { return data_.size(); }
  // After stop(): whether the captured bytes contain `needle` (frames concatenated).
  bool contains(std::string_view needle) const;
  std::size_t count(std::string_view needle) const;  // non-overlapping occurrences
  bool contains_double(double v) const;  // its 8 little-endian bytes

 private:
  void run(const std::string& netns, const std::string& dev);
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::string data_;
  std::size_t frames_ = 0;
  std::string error_;
};

// [s] of CPU (user + system) a process has used so far (/proc/PID/stat); -1 when gone.
double cpu_seconds(pid_t pid);

}  // namespace dozer::security_test
