#include "dozer/can/socketcan.hpp"

#include <fcntl.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <system_error>

namespace dozer::can {
namespace {

[[noreturn]] void throw_errno(int err, const std::string& ifname, const char* what) {
  std::string msg = "SocketCanBus('" + ifname + "'): " + what;
  if (err == EAFNOSUPPORT || err == EPROTONOSUPPORT) {
    msg += " (this kernel has no SocketCAN support: modprobe can can_raw, or use the UDP tunnel)";
  } else if (err == ENODEV) {
    msg += " (no such CAN interface: see `ip link`; a virtual one: ip link add vcan0 type vcan)";
  }
  throw std::system_error(err, std::generic_category(), msg);
}

int64_t realtime_now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace

RxFilter pgn_filter(uint32_t pgn) {
  const uint32_t pf = (pgn >> 8) & 0xFFu;
  // Bits 25..8 are EDP, DP, PF, PS; PDU1 leaves PS (destination) out.
  const uint32_t mask = pf < 240u ? 0x03FF0000u : 0x03FFFF00u;
  return RxFilter{(pgn & 0x3FFFFu) << 8, mask, true};
}

RxFilter id_filter_any_priority(uint32_t id) {
  return RxFilter{id & kExtendedIdMask, 0x03FFFFFFu, true};
}

struct can_filter to_kernel_filter(const RxFilter& f) {
  struct can_filter k {};
  if (f.extended) {
    k.can_id = (f.id & CAN_EFF_MASK) | CAN_EFF_FLAG;
    k.can_mask = (f.mask & CAN_EFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG;
  } else {
    k.can_id = f.id & CAN_SFF_MASK;
    k.can_mask = (f.mask & CAN_SFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG;
  }
  return k;
}

struct can_frame to_can_frame(const Frame& f) {
  struct can_frame cf {};
  cf.can_id = f.extended ? ((f.id & CAN_EFF_MASK) | CAN_EFF_FLAG) : (f.id & CAN_SFF_MASK);
  if (f.rtr) cf.can_id |= CAN_RTR_FLAG;
  cf.len = f.dlc > 8 ? 8 : f.dlc;
  std::memcpy(cf.data, f.data.data(), cf.len);
  return cf;
}

Frame from_can_frame(const struct can_frame& cf, int64_t stamp_ns) {
  Frame f;
  f.extended = (cf.can_id & CAN_EFF_FLAG) != 0;
  f.rtr = (cf.can_id & CAN_RTR_FLAG) != 0;
  f.id = f.extended ? (cf.can_id & CAN_EFF_MASK) : (cf.can_id & CAN_SFF_MASK);
  f.dlc = cf.len > 8 ? 8 : cf.len;
  std::memcpy(f.data.data(), cf.data, f.dlc);
  f.stamp_ns = stamp_ns;
  return f;
}

ErrorFrameInfo classify_error_frame(const struct can_frame& cf) {
  const canid_t c = cf.can_id;
  ErrorFrameInfo e;
  e.tx_timeout = (c & CAN_ERR_TX_TIMEOUT) != 0;
  e.lost_arbitration = (c & CAN_ERR_LOSTARB) != 0;
  e.controller = (c & CAN_ERR_CRTL) != 0;
  e.protocol = (c & CAN_ERR_PROT) != 0;
  e.transceiver = (c & CAN_ERR_TRX) != 0;
  e.no_ack = (c & CAN_ERR_ACK) != 0;
  e.bus_off = (c & CAN_ERR_BUSOFF) != 0;
  e.bus_error = (c & CAN_ERR_BUSERROR) != 0;
  e.restarted = (c & CAN_ERR_RESTARTED) != 0;
  return e;
}

void count_error_frame(const ErrorFrameInfo& e, TransportStats& s) {
  ++s.error_frames;
  s.tx_timeouts += e.tx_timeout ? 1 : 0;
  s.controller_problems += e.controller ? 1 : 0;
  s.protocol_violations += e.protocol ? 1 : 0;
  s.no_ack += e.no_ack ? 1 : 0;
  s.bus_off += e.bus_off ? 1 : 0;
  s.bus_errors += e.bus_error ? 1 : 0;
  s.restarted += e.restarted ? 1 : 0;
}

SocketCanBus::SocketCanBus(const std::string& interface_name, const SocketCanOptions& options)
    : name_(interface_name) {
  if (name_.empty() || name_.size() >= IFNAMSIZ) {
    throw_errno(EINVAL, name_, "interface name is empty or too long");
  }
  fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0) throw_errno(errno, name_, "socket(PF_CAN, SOCK_RAW, CAN_RAW) failed");
  try {
    ifreq ifr{};
    std::memcpy(ifr.ifr_name, name_.c_str(), name_.size() + 1);
    if (::ioctl(fd_, SIOCGIFINDEX, &ifr) < 0) throw_errno(errno, name_, "SIOCGIFINDEX failed");

    std::vector<struct can_filter> kernel_filters;
    kernel_filters.reserve(options.filters.size());
    for (const RxFilter& f : options.filters) kernel_filters.push_back(to_kernel_filter(f));
    if (!kernel_filters.empty() &&
        ::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, kernel_filters.data(),
                     static_cast<socklen_t>(kernel_filters.size() * sizeof(struct can_filter))) <
            0) {
      throw_errno(errno, name_, "setsockopt(CAN_RAW_FILTER) failed");
    }
    const can_err_mask_t err_mask = options.error_mask;
    if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof(err_mask)) < 0) {
      throw_errno(errno, name_, "setsockopt(CAN_RAW_ERR_FILTER) failed");
    }
    const int own = options.receive_own_messages ? 1 : 0;
    if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &own, sizeof(own)) < 0) {
      throw_errno(errno, name_, "setsockopt(CAN_RAW_RECV_OWN_MSGS) failed");
    }
    const int on = 1;
    if (::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof(on)) < 0) {
      throw_errno(errno, name_, "setsockopt(SO_TIMESTAMPNS) failed");
    }
    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) < 0) {
      throw_errno(errno, name_, "bind failed");
    }
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
}

SocketCanBus::~SocketCanBus() {
  if (fd_ >= 0) ::close(fd_);
}

SendStatus SocketCanBus::send(const Frame& frame) {
  if (!is_well_formed(frame)) return SendStatus::kInvalid;
  const struct can_frame cf = to_can_frame(frame);
  const ssize_t n = ::send(fd_, &cf, sizeof(cf), MSG_DONTWAIT);
  if (n == static_cast<ssize_t>(sizeof(cf))) {
    ++stats_.frames_sent;
    return SendStatus::kOk;
  }
  if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS)) {
    ++stats_.send_would_block;
    return SendStatus::kWouldBlock;
  }
  ++stats_.send_errors;
  stats_.last_errno = n < 0 ? errno : EIO;
  return SendStatus::kError;
}

bool SocketCanBus::receive(Frame& frame) {
  for (;;) {
    struct can_frame cf {};
    iovec iov{&cf, sizeof(cf)};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec))];
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof(control);
    const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (n < 0) {
      if (errno != EAGAIN && errno != EWOULDBLOCK) {
        ++stats_.receive_errors;
        stats_.last_errno = errno;
      }
      return false;
    }
    if (n != static_cast<ssize_t>(sizeof(cf))) {  // CAN FD or truncated: not ours
      ++stats_.receive_errors;
      continue;
    }
    if (cf.can_id & CAN_ERR_FLAG) {
      count_error_frame(classify_error_frame(cf), stats_);
      continue;
    }
    int64_t stamp = 0;
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
        timespec ts{};
        std::memcpy(&ts, CMSG_DATA(c), sizeof(ts));
        stamp = static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
      }
    }
    if (stamp == 0) stamp = realtime_now_ns();
    frame = from_can_frame(cf, stamp);
    ++stats_.frames_received;
    return true;
  }
}

}  // namespace dozer::can
