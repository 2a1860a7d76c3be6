#include <gtest/gtest.h>

#include "dozer/nmea/nmea.hpp"
#include "dozer/rt/alloc_hook.hpp"

namespace dozer::nmea {
namespace {

TEST(NoAllocation, SplitParseAndWrite) {
  constexpr std::string_view kStream =
      "$GNGGA,092725.00,6128.51234567,N,02351.23456789,E,4,14,0.62,123.456,M,18.234,M,1.2,0031*"
      "64\r\n"
      "$GPHDT,274.07,T*03\r\n$GPGST,172814.0,0.006,0.023,0.020,273.6,0.023,0.020,0.031*6A\r\n"
      "$GPHDT,274.07,T*04\r\n";
  LineSplitter split;
  Parser parser;
  std::array<char, 160> buf{};
  std::size_t written = 0;
  const auto before = dozer::rt::allocation_count();
  for (int i = 0; i < 1000; ++i) {
    split.feed(kStream, [&](std::string_view line) {
      Sentence s;
      if (parser.parse(line, s) == ParseError::kOk && std::holds_alternative<Gga>(s)) {
        written += write(std::get<Gga>(s), buf);
      }
    });
  }
  EXPECT_EQ(dozer::rt::allocation_count() - before, 0u);
  EXPECT_EQ(parser.accepted(), 3000u);
  EXPECT_EQ(parser.rejected(ParseError::kBadChecksum), 1000u);
  // "$GNGGA,092725.00,6128.5123457,N,02351.2345679,E,4,14,0.62,123.456,M,18.234,M,1.2,0031*hh\r\n"
  EXPECT_EQ(written, 1000u * 90u);
}

}  // namespace
}  // namespace dozer::nmea
