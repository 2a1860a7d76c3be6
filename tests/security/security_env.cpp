#include "security_env.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <linux/if_ether.h>
#include <linux/if_packet.h>
#include <net/if.h>
#include <poll.h>
#include <sched.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstring>
#include <fstream>
#include <future>
#include <sstream>
#include <stdexcept>

namespace dozer::security_test {

using itest::Duration;
using itest::source_path;

Provisioned::Provisioned() {
  root_ = fs::temp_directory_path() / ("dozer-security-test-" + std::to_string(::getpid()));
  fs::remove_all(root_);
  fs::create_directories(root_);
  dir_ = root_ / "machine";
  forger_ = root_ / "forger";
  stale_ = root_ / "stale";
  std::vector<std::string> argv{source_path("deploy/security/dozer-security-setup"), dir_.string()};
  argv.insert(argv.end(), kIdentities.begin(), kIdentities.end());
  itest::run_checked(argv, Duration(60000));
  itest::run_checked({source_path("tests/security/make_forger.sh"), dir_.string(), forger_.string(), "dozer-forger"},
                     Duration(30000));
  fs::copy(dir_, stale_, fs::copy_options::recursive);
  itest::run_checked({source_path("deploy/security/dozer-security-setup"), "--revoke", "dozer-revoked", dir_.string()},
                     Duration(30000));
}

Provisioned::~Provisioned() {
  std::error_code ec;
  fs::remove_all(root_, ec);
}

std::vector<std::string> secure_env(const itest::VethLink& link, bool side_a, const fs::path& dir,
                                    const std::string& id) {
  auto env = itest::machine_profile_env(link, side_a);
  env[0] = "DOZER_FASTDDS_PROFILE=" + source_path("deploy/fastdds/machine-secure.xml");
  env.push_back("DOZER_SECURITY_DIR=" + dir.string());
  env.push_back("DOZER_SECURITY_IDENTITY=" + id);
  return env;
}

LinkCapture::LinkCapture(const itest::NetNamespace& ns, const std::string& dev) {
  std::promise<std::string> ready;
  auto started = ready.get_future();
  thread_ = std::thread([this, netns = ns.name(), dev, p = std::move(ready)]() mutable {
    // This thread alone enters the namespace; the socket it opens stays bound to it.
    const int nsfd = ::open(("/run/netns/" + netns).c_str(), O_RDONLY | O_CLOEXEC);
    if (nsfd < 0 || ::setns(nsfd, CLONE_NEWNET) != 0) {
      p.set_value("cannot enter network namespace " + netns + ": " + std::strerror(errno));
      if (nsfd >= 0) ::close(nsfd);
      return;
    }
    ::close(nsfd);
    const int fd = ::socket(AF_PACKET, SOCK_RAW | SOCK_CLOEXEC, htons(ETH_P_ALL));
    sockaddr_ll sll{};
    sll.sll_family = AF_PACKET;
    sll.sll_protocol = htons(ETH_P_ALL);
    sll.sll_ifindex = static_cast<int>(::if_nametoindex(dev.c_str()));
    if (fd < 0 || sll.sll_ifindex == 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&sll), sizeof sll) != 0) {
      p.set_value("cannot capture on " + dev + ": " + std::strerror(errno));
      if (fd >= 0) ::close(fd);
      return;
    }
    int rcvbuf = 8 << 20;
    ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    p.set_value("");
    std::vector<char> buf(1 << 16);
    constexpr std::size_t kMaxBytes = std::size_t{512} << 20;  // bound: 512 MiB
    while (!stop_.load()) {
      pollfd pfd{fd, POLLIN, 0};
      if (::poll(&pfd, 1, 100) <= 0) continue;
      const ssize_t n = ::recv(fd, buf.data(), buf.size(), MSG_DONTWAIT);
      if (n <= 0) continue;
      ++frames_;
      if (data_.size() + static_cast<std::size_t>(n) <= kMaxBytes) data_.append(buf.data(), static_cast<std::size_t>(n));
    }
    ::close(fd);
  });
  error_ = started.get();
  if (!error_.empty()) {
    thread_.join();
    throw std::runtime_error(error_);
  }
}

LinkCapture::~LinkCapture() { stop(); }

void LinkCapture::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

bool LinkCapture::contains(std::string_view needle) const {
  return std::string_view(data_).find(needle) != std::string_view::npos;
}

std::size_t LinkCapture::count(std::string_view needle) const {
  std::size_t n = 0;
  for (auto at = std::string_view(data_).find(needle); at != std::string_view::npos;
       at = std::string_view(data_).find(needle, at + needle.size())) {
    ++n;
  }
  return n;
}

bool LinkCapture::contains_double(double v) const {
  char b[sizeof v];
  std::memcpy(b, &v, sizeof v);  // x86-64: little-endian, as CDR on the wire
  return contains(std::string_view(b, sizeof b));
}

double cpu_seconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto close = s.rfind(')');
  if (close == std::string::npos) return -1.0;
  std::istringstream rest(s.substr(close + 2));
  std::string field;
  double utime = 0, stime = 0;
  for (int i = 3; i <= 15 && rest >> field; ++i) {  // fields 14 and 15 (1-based): utime, stime
    if (i == 14) utime = std::stod(field);
    if (i == 15) stime = std::stod(field);
  }
  return (utime + stime) / static_cast<double>(::sysconf(_SC_CLK_TCK));
}

}  // namespace dozer::security_test
