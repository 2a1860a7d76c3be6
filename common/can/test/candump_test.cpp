// candump log lines: the format can-utils writes, both ways.
#include "dozer/can/candump.hpp"

#include <gtest/gtest.h>

#include <string>

namespace dozer::can {
namespace {

std::string line_of(const Frame& f, std::string_view iface = "can0") {
  char buf[kCandumpLineMax];
  const std::size_t n = format_candump(f, iface, buf, sizeof buf);
  return std::string(buf, n);
}

TEST(Candump, ExtendedStandardAndRemoteFramesAsCanUtilsWritesThem) {
  Frame f;
  f.id = 0x18FEF100;
  f.extended = true;
  f.dlc = 8;
  f.data = {0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0xAB, 0xFF};
  f.stamp_ns = 1'700'000'000'123'456'789;
  EXPECT_EQ(line_of(f), "(1700000000.123456) can0 18FEF100#010203040506ABFF\n");
  Frame s;
  s.id = 0x7E;
  s.dlc = 2;
  s.data[0] = 0x10;
  s.data[1] = 0x0A;
  s.stamp_ns = 5'000'001'000;
  EXPECT_EQ(line_of(s, "vcan1"), "(5.000001) vcan1 07E#100A\n");
  Frame r = s;
  r.rtr = true;
  EXPECT_EQ(line_of(r), "(5.000001) can0 07E#R\n");
  Frame empty = s;
  empty.dlc = 0;
  EXPECT_EQ(line_of(empty), "(5.000001) can0 07E#\n");
}

TEST(Candump, LinesParseBackToTheSameFrameAtMicrosecondResolution) {
  Frame f;
  f.id = 0x0CF00400;
  f.extended = true;
  f.dlc = 5;
  f.data = {9, 8, 7, 6, 5, 0, 0, 0};
  f.stamp_ns = 1'700'000'012'345'678'000;
  std::string iface;
  const auto back = parse_candump(line_of(f, "can1"), &iface);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(*back, f);
  EXPECT_EQ(iface, "can1");
}

TEST(Candump, MalformedFramesAndLinesAreRefused) {
  Frame bad;
  bad.id = 0x800;  // 12 bits: not a standard identifier
  bad.dlc = 1;
  EXPECT_EQ(line_of(bad), "");
  Frame before_epoch;
  before_epoch.stamp_ns = -1;
  EXPECT_EQ(line_of(before_epoch), "");
  for (const char* l : {"", "(1.000000) can0", "(1.00) can0 123#00", "1.000000 can0 123#00",
                        "(1.000000) can0 1234#00", "(1.000000) can0 123#0", "(1.000000) can0 123#GG",
                        "(1.000000) can0 123#000102030405060708", "(x.000000) can0 123#00",
                        "(1.000000)can0 123#00", "(1.000000) can0 FFFFFFFF#00"}) {
    EXPECT_FALSE(parse_candump(l).has_value()) << l;
  }
}

}  // namespace
}  // namespace dozer::can
