// SocketCAN without a CAN stack: the conversions to the kernel's structs are checked byte by
// byte, and opening an interface here must fail loudly (never a faked success).
#include "dozer/can/socketcan.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <linux/can/error.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <system_error>

#include "dozer/can/messages.hpp"

namespace dozer::can {
namespace {

bool kernel_has_can() {
  const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd < 0) return false;
  ::close(fd);
  return true;
}

TEST(SocketCanEncoding, ExtendedFrameToKernelStruct) {
  Frame f;
  encode(TrackSpeed{1.0, -1.0}, f);
  const can_frame cf = to_can_frame(f);
  EXPECT_EQ(cf.can_id, 0x0CFF1082u | CAN_EFF_FLAG);
  EXPECT_EQ(cf.len, 8);
  for (int i = 0; i < 8; ++i) EXPECT_EQ(cf.data[i], f.data[i]) << i;

  const Frame back = from_can_frame(cf, 123456789);
  EXPECT_EQ(back, (Frame{f.id, true, false, 8, f.data, 123456789}));
}

TEST(SocketCanEncoding, StandardAndRtrFrames) {
  Frame f;
  f.id = 0x123;
  f.extended = false;
  f.rtr = true;
  f.dlc = 2;
  const can_frame cf = to_can_frame(f);
  EXPECT_EQ(cf.can_id, 0x123u | CAN_RTR_FLAG);
  EXPECT_EQ(cf.len, 2);
  const Frame back = from_can_frame(cf, 0);
  EXPECT_FALSE(back.extended);
  EXPECT_TRUE(back.rtr);
  EXPECT_EQ(back.id, 0x123u);
}

TEST(SocketCanFilters, PgnFilterIgnoresPriorityAndSource) {
  const RxFilter pdu2 = pgn_filter(0xFF30);
  EXPECT_EQ(pdu2.id, 0x00FF3000u);
  EXPECT_EQ(pdu2.mask, 0x03FFFF00u);
  const can_filter k = to_kernel_filter(pdu2);
  EXPECT_EQ(k.can_id, 0x00FF3000u | CAN_EFF_FLAG);
  EXPECT_EQ(k.can_mask, 0x03FFFF00u | CAN_EFF_FLAG | CAN_RTR_FLAG);
  // The kernel's match rule: (received & mask) == (can_id & mask).
  const auto passes = [&](uint32_t raw_can_id) {
    return (raw_can_id & k.can_mask) == (k.can_id & k.can_mask);
  };
  EXPECT_TRUE(passes(spec::kLiftValveCommand.id | CAN_EFF_FLAG));
  EXPECT_TRUE(passes(((spec::kLiftValveCommand.id & ~0xFFu) | 0x11u) | CAN_EFF_FLAG));
  EXPECT_TRUE(passes(((spec::kLiftValveCommand.id & ~(7u << 26)) | (7u << 26)) | CAN_EFF_FLAG));
  EXPECT_FALSE(passes(spec::kLiftValveStatus.id | CAN_EFF_FLAG));
  EXPECT_FALSE(passes(spec::kLiftValveCommand.id & 0x7FFu));                       // standard frame
  EXPECT_FALSE(passes(spec::kLiftValveCommand.id | CAN_EFF_FLAG | CAN_RTR_FLAG));  // remote

  const RxFilter pdu1 = pgn_filter(0xEA00);  // request PGN: PS is a destination address
  EXPECT_EQ(pdu1.mask, 0x03FF0000u);
}

TEST(SocketCanFilters, ExactIdAnyPriority) {
  const RxFilter f = id_filter_any_priority(spec::kAngularRate.id);
  EXPECT_EQ(f.mask, 0x03FFFFFFu);
  EXPECT_EQ(f.id & f.mask, spec::kAngularRate.id & 0x03FFFFFFu);
}

TEST(SocketCanErrors, ClassifiesAndCountsErrorFrames) {
  can_frame cf{};
  cf.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF | CAN_ERR_CRTL;
  cf.len = CAN_ERR_DLC;
  const ErrorFrameInfo e = classify_error_frame(cf);
  EXPECT_TRUE(e.bus_off);
  EXPECT_TRUE(e.controller);
  EXPECT_FALSE(e.no_ack);
  TransportStats s;
  count_error_frame(e, s);
  cf.can_id = CAN_ERR_FLAG | CAN_ERR_ACK;
  count_error_frame(classify_error_frame(cf), s);
  EXPECT_EQ(s.error_frames, 2u);
  EXPECT_EQ(s.bus_off, 1u);
  EXPECT_EQ(s.controller_problems, 1u);
  EXPECT_EQ(s.no_ack, 1u);
}

TEST(SocketCanBus, OpeningFailsWithInterfaceNameAndReason) {
  // This machine's kernel has no CAN (no AF_CAN, no vcan); on one with CAN but without a vcan0
  // interface, the failure is ENODEV instead. Either way: an exception naming the interface.
  try {
    SocketCanBus bus("vcan0");
    FAIL() << "opening vcan0 succeeded; this test expects a machine without vcan0";
  } catch (const std::system_error& e) {
    const std::string what = e.what();
    EXPECT_THAT(what, ::testing::HasSubstr("'vcan0'"));
    if (!kernel_has_can()) {
      EXPECT_EQ(e.code().value(), EAFNOSUPPORT);
      EXPECT_THAT(what, ::testing::HasSubstr("no SocketCAN support"));
      EXPECT_THAT(what, ::testing::HasSubstr(std::generic_category().message(EAFNOSUPPORT)));
    } else {
      EXPECT_EQ(e.code().value(), ENODEV);
    }
  }
}

TEST(SocketCanBus, RejectsBadInterfaceName) {
  EXPECT_THROW(SocketCanBus(""), std::system_error);
  EXPECT_THROW(SocketCanBus("an_interface_name_that_is_far_too_long"), std::system_error);
}

}  // namespace
}  // namespace dozer::can
