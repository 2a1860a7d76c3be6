#include "dozer/maptile/crc32c.hpp"

#include <gtest/gtest.h>

#include <string_view>
#include <vector>

namespace dozer::maptile {
namespace {

std::span<const std::uint8_t> bytes(std::string_view s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

TEST(Crc32c, StandardCheckValues) {
  EXPECT_EQ(crc32c(bytes("123456789")), 0xE3069283U);  // the CRC catalogue's check value
  EXPECT_EQ(crc32c(bytes("")), 0x00000000U);
  const std::vector<std::uint8_t> zeros(32, 0);
  EXPECT_EQ(crc32c(zeros), 0x8A9136AAU);  // RFC 3720 B.4: 32 bytes of zeros
  const std::vector<std::uint8_t> ones(32, 0xFF);
  EXPECT_EQ(crc32c(ones), 0x62A8AB43U);   // RFC 3720 B.4: 32 bytes of 0xFF
}

TEST(Crc32c, ExtendEqualsOneShot) {
  const std::string_view s = "the quick brown fox jumps over the lazy dog";
  for (std::size_t cut = 0; cut <= s.size(); ++cut) {
    EXPECT_EQ(crc32c_extend(crc32c(bytes(s.substr(0, cut))), bytes(s.substr(cut))), crc32c(bytes(s)));
  }
}

}  // namespace
}  // namespace dozer::maptile
