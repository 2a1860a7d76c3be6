#include "dozer/nmea/nmea.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

namespace dozer::nmea {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

template <class T>
T parse_as(std::string_view line) {
  Sentence s;
  const ParseError e = parse(line, s);
  EXPECT_EQ(e, ParseError::kOk) << line << ": " << to_string(e);
  EXPECT_TRUE(std::holds_alternative<T>(s)) << line;
  return std::holds_alternative<T>(s) ? std::get<T>(s) : T{};
}

ParseError reason(std::string_view line) {
  Sentence s;
  return parse(line, s);
}

/// Recomputes the checksum of "$body*" so rejection tests change exactly one thing.
std::string with_checksum(const std::string& dollar_body) {
  char hex[3];
  const uint8_t c = checksum(std::string_view(dollar_body).substr(1));
  std::snprintf(hex, sizeof(hex), "%02X", c);
  return dollar_body + "*" + hex;
}

// --- real-looking sentences with their published checksums ---------------------------------

TEST(Parse, ClassicGgaExample) {
  // The NMEA reference example: 12:35:19 UTC, 48°07.038' N, 11°31.000' E, GPS fix, 8 sats.
  const Gga g = parse_as<Gga>("$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47");
  EXPECT_EQ(g.talker, (Talker{'G', 'P'}));
  EXPECT_DOUBLE_EQ(*g.time_of_day_s, 12 * 3600 + 35 * 60 + 19);
  ASSERT_TRUE(g.has_position);
  EXPECT_NEAR(g.lat_deg, 48.0 + 7.038 / 60.0, 1e-12);
  EXPECT_NEAR(g.lon_deg, 11.0 + 31.0 / 60.0, 1e-12);
  EXPECT_EQ(g.quality, FixQuality::kGps);
  EXPECT_EQ(g.satellites, 8);
  EXPECT_DOUBLE_EQ(*g.hdop, 0.9);
  EXPECT_DOUBLE_EQ(*g.altitude_msl_m, 545.4);
  EXPECT_DOUBLE_EQ(*g.geoid_separation_m, 46.9);
  EXPECT_FALSE(g.age_of_differential_s);
  EXPECT_FALSE(g.reference_station_id);
}

TEST(Parse, WesternHemisphereNegativeSeparationCrLf) {
  const Gga g = parse_as<Gga>(
      "$GNGGA,001043.00,4404.14036,N,12118.85961,W,1,12,0.98,1113.0,M,-21.3,M,,*47\r\n");
  EXPECT_EQ(g.talker, (Talker{'G', 'N'}));
  EXPECT_DOUBLE_EQ(*g.time_of_day_s, 643.0);
  EXPECT_NEAR(g.lon_deg, -(121.0 + 18.85961 / 60.0), 1e-12);
  EXPECT_DOUBLE_EQ(*g.geoid_separation_m, -21.3);
}

TEST(Parse, GgaWithoutFix) {
  const Gga g = parse_as<Gga>("$GPGGA,,,,,,0,00,99.99,,,,,,*48");
  EXPECT_EQ(g.quality, FixQuality::kInvalid);
  EXPECT_FALSE(g.has_position);
  EXPECT_FALSE(g.time_of_day_s);
  EXPECT_DOUBLE_EQ(*g.hdop, 99.99);
  EXPECT_FALSE(g.altitude_msl_m);
}

TEST(Parse, RtkFixedGgaWithDifferentialAge) {
  const Gga g = parse_as<Gga>(
      "$GNGGA,092725.00,6128.51234567,N,02351.23456789,E,4,14,0.62,123.456,M,18.234,M,1.2,0031*64");
  EXPECT_EQ(g.quality, FixQuality::kRtkFixed);
  EXPECT_NEAR(g.lat_deg, 61.0 + 28.51234567 / 60.0, 1e-12);
  EXPECT_DOUBLE_EQ(*g.age_of_differential_s, 1.2);
  EXPECT_EQ(*g.reference_station_id, 31);
}

TEST(Parse, HdtAndEmptyHdt) {
  const Hdt h = parse_as<Hdt>("$GPHDT,274.07,T*03");
  EXPECT_NEAR(*h.heading_rad, 274.07 * kDeg, 1e-12);
  const Hdt none = parse_as<Hdt>("$GNHDT,,T*05");
  EXPECT_FALSE(none.heading_rad);
}

TEST(Parse, GstExample) {
  const Gst g = parse_as<Gst>("$GPGST,172814.0,0.006,0.023,0.020,273.6,0.023,0.020,0.031*6A");
  EXPECT_DOUBLE_EQ(g.time_of_day_s, 17 * 3600 + 28 * 60 + 14);
  EXPECT_DOUBLE_EQ(*g.rms_m, 0.006);
  EXPECT_DOUBLE_EQ(*g.sigma_major_m, 0.023);
  EXPECT_DOUBLE_EQ(*g.sigma_minor_m, 0.020);
  EXPECT_NEAR(*g.orientation_rad, 273.6 * kDeg, 1e-12);
  EXPECT_DOUBLE_EQ(*g.sigma_lat_m, 0.023);
  EXPECT_DOUBLE_EQ(*g.sigma_lon_m, 0.020);
  EXPECT_DOUBLE_EQ(*g.sigma_alt_m, 0.031);
  const Gst gl = parse_as<Gst>("$GLGST,092725.00,0.012,0.010,0.008,45.2,0.009,0.008,0.015*7C");
  EXPECT_EQ(gl.talker, (Talker{'G', 'L'}));
}

TEST(Parse, LowerCaseChecksumAccepted) {
  EXPECT_EQ(reason("$GPGST,172814.0,0.006,0.023,0.020,273.6,0.023,0.020,0.031*6a"),
            ParseError::kOk);
}

// --- every rejection reason ------------------------------------------------------------------

TEST(Reject, EveryReasonIsCounted) {
  Parser p;
  Sentence s;
  const std::string good = "$GPHDT,274.07,T*03";
  EXPECT_EQ(p.parse(good, s), ParseError::kOk);
  EXPECT_EQ(p.parse("$GPHDT,274.07,T*04", s), ParseError::kBadChecksum);
  EXPECT_EQ(p.parse("$GPHDT,274.07,T*0", s), ParseError::kBadChecksum);
  EXPECT_EQ(p.parse("$GPHDT,274.07,T*0G", s), ParseError::kBadChecksum);
  EXPECT_EQ(p.parse("$GPHDT,274.08,T*03", s), ParseError::kBadChecksum);  // corrupted payload
  EXPECT_EQ(p.parse("$GPHDT,274.07,T", s), ParseError::kMissingChecksum);
  EXPECT_EQ(p.parse(with_checksum("$GPHDT,274.07"), s), ParseError::kWrongFieldCount);
  EXPECT_EQ(
      p.parse(with_checksum("$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,"), s),
      ParseError::kWrongFieldCount);
  EXPECT_EQ(p.parse(with_checksum("$GPHDT,27x.07,T"), s), ParseError::kBadNumber);
  EXPECT_EQ(p.parse(with_checksum("$GPHDT,361.0,T"), s), ParseError::kBadNumber);
  EXPECT_EQ(p.parse(with_checksum("$GPHDT,1e2,T"), s), ParseError::kBadNumber);
  EXPECT_EQ(
      p.parse(with_checksum("$GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W"),
              s),
      ParseError::kUnknownSentence);
  EXPECT_EQ(p.parse(with_checksum("$PUBX,00"), s), ParseError::kUnknownSentence);
  EXPECT_EQ(p.parse("$GPHDT," + std::string(120, '1') + ",T*00", s), ParseError::kTooLong);
  EXPECT_EQ(p.parse("GPHDT,274.07,T*03", s), ParseError::kBadFraming);
  EXPECT_EQ(p.parse(with_checksum("$gpHDT,274.07,T"), s), ParseError::kBadFraming);
  EXPECT_EQ(p.parse(with_checksum("$GPHDT,274.07,M"), s), ParseError::kBadField);
  EXPECT_EQ(p.parse(with_checksum("$GPGGA,123519,,,,,1,08,0.9,545.4,M,46.9,M,,"), s),
            ParseError::kMissingField);
  EXPECT_EQ(p.accepted(), 1u);
  EXPECT_EQ(p.rejected(ParseError::kBadChecksum), 4u);
  EXPECT_EQ(p.rejected(ParseError::kMissingChecksum), 1u);
  EXPECT_EQ(p.rejected(ParseError::kWrongFieldCount), 2u);
  EXPECT_EQ(p.rejected(ParseError::kBadNumber), 3u);
  EXPECT_EQ(p.rejected(ParseError::kUnknownSentence), 2u);
  EXPECT_EQ(p.rejected(ParseError::kTooLong), 1u);
  EXPECT_EQ(p.rejected(ParseError::kBadFraming), 2u);
  EXPECT_EQ(p.rejected(ParseError::kBadField), 1u);
  EXPECT_EQ(p.rejected(ParseError::kMissingField), 1u);
  EXPECT_EQ(p.rejected_total(), 17u);
}

TEST(Reject, GgaFieldRanges) {
  const std::string head = "$GPGGA,123519,";
  const std::string tail = ",1,08,0.9,545.4,M,46.9,M,,";
  EXPECT_EQ(reason(with_checksum(head + "4807.038,N,01131.000,E" + tail)), ParseError::kOk);
  EXPECT_EQ(reason(with_checksum(head + "4860.000,N,01131.000,E" + tail)), ParseError::kBadNumber);
  EXPECT_EQ(reason(with_checksum(head + "9100.000,N,01131.000,E" + tail)), ParseError::kBadNumber);
  EXPECT_EQ(reason(with_checksum(head + "4807.038,N,18100.000,E" + tail)), ParseError::kBadNumber);
  EXPECT_EQ(reason(with_checksum(head + "4807.038,X,01131.000,E" + tail)), ParseError::kBadField);
  EXPECT_EQ(reason(with_checksum(head + "4807.038,N,01131.000,E,9,08,0.9,545.4,M,46.9,M,,")),
            ParseError::kBadNumber);  // quality 9 undefined
  EXPECT_EQ(reason(with_checksum("$GPGGA,246000,4807.038,N,01131.000,E" + tail)),
            ParseError::kBadNumber);  // hour 24
  EXPECT_EQ(reason(with_checksum(head + "4807.038,N,01131.000,E,1,08,0.9,545.4,F,46.9,M,,")),
            ParseError::kBadField);  // altitude unit
  EXPECT_EQ(reason(with_checksum(head + "4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,2000")),
            ParseError::kBadNumber);  // station id > 1023
}

// Finite but absurd numbers (issue 12: an altitude of 1e49 m was accepted, the fields checked
// for sign only) are refused with the limits of nmea.hpp.
TEST(Reject, HugeNumbersOutsideThePhysicalLimits) {
  const std::string gga = "$GPGGA,123519,4807.038,N,01131.000,E,1,08,";
  const std::string huge = "100000000000000000000000000000000000000000000000000.0";
  EXPECT_EQ(reason(with_checksum(gga + "0.9,545.4,M,46.9,M,,")), ParseError::kOk);
  EXPECT_EQ(reason(with_checksum(gga + "0.9," + huge + ",M,46.9,M,,")), ParseError::kBadNumber);
  // The altitude of issue 13's fuzzing campaign, 1e49 m, in both spellings.
  EXPECT_EQ(reason(with_checksum(gga + "0.9,1" + std::string(49, '0') + ",M,46.9,M,,")),
            ParseError::kBadNumber);
  EXPECT_EQ(reason(with_checksum(gga + "0.9,1e49,M,46.9,M,,")), ParseError::kBadNumber);
  EXPECT_EQ(reason(with_checksum(gga + "0.9,-1001.0,M,46.9,M,,")), ParseError::kBadNumber);
  EXPECT_EQ(reason(with_checksum(gga + "0.9,20001.0,M,46.9,M,,")), ParseError::kBadNumber);
  EXPECT_EQ(reason(with_checksum(gga + "0.9,545.4,M,201.0,M,,")), ParseError::kBadNumber);
  EXPECT_EQ(reason(with_checksum(gga + "0.9,545.4,M,-201.0,M,,")), ParseError::kBadNumber);
  EXPECT_EQ(reason(with_checksum(gga + huge + ",545.4,M,46.9,M,,")), ParseError::kBadNumber);
  EXPECT_EQ(reason(with_checksum(gga + "0.9,545.4,M,46.9,M," + huge + ",")), ParseError::kBadNumber);
  EXPECT_EQ(reason(with_checksum("$GPGST,172814.0," + huge + ",0.023,0.020,273.6,0.023,0.020,0.031")),
            ParseError::kBadNumber);
  EXPECT_EQ(reason(with_checksum("$GPGST,172814.0,0.006,0.023,0.020,273.6,0.023,0.020," + huge)),
            ParseError::kBadNumber);
  EXPECT_EQ(reason(with_checksum("$GPGST,172814.0,nan,0.023,0.020,273.6,0.023,0.020,0.031")),
            ParseError::kBadNumber);
  EXPECT_EQ(reason(with_checksum("$GPHDT," + huge + ",T")), ParseError::kBadNumber);
  EXPECT_EQ(reason(with_checksum("$GPHDT,inf,T")), ParseError::kBadNumber);
}

// --- writer and round trips ------------------------------------------------------------------

TEST(Write, ReproducesTheClassicSentenceLayout) {
  Gga g;
  g.talker = {'G', 'P'};
  g.time_of_day_s = 12 * 3600 + 35 * 60 + 19;
  g.has_position = true;
  g.lat_deg = 48.0 + 7.038 / 60.0;
  g.lon_deg = 11.0 + 31.0 / 60.0;
  g.quality = FixQuality::kGps;
  g.satellites = 8;
  g.hdop = 0.9;
  g.altitude_msl_m = 545.4;
  g.geoid_separation_m = 46.9;
  std::array<char, 160> buf{};
  const std::size_t n = write(g, buf);
  const std::string_view text(buf.data(), n);
  EXPECT_EQ(text.substr(0, text.size() - 5),
            "$GPGGA,123519.00,4807.0380000,N,01131.0000000,E,1,08,0.90,545.400,M,46.900,M,,");
  EXPECT_EQ(text.substr(text.size() - 2), "\r\n");
  EXPECT_EQ(parse_as<Gga>(text).satellites, 8);

  Hdt h{{'G', 'N'}, 274.07 * kDeg};
  const std::size_t m = write(h, buf);
  EXPECT_EQ(std::string_view(buf.data(), m), "$GNHDT,274.070,T*2D\r\n");
}

TEST(Write, TooSmallBufferWritesNothing) {
  std::array<char, 10> small{};
  EXPECT_EQ(write(Hdt{{'G', 'N'}, 1.0}, small), 0u);
}

TEST(Write, MinuteAndDayRollOverWithoutSixtyOrTwentyFour) {
  Gga g;
  g.has_position = true;
  g.lat_deg = 10.0 - 1e-12;  // 09°59.99999999…' rounds to 10°00.0000000'
  g.lon_deg = -(20.0 - 1e-12);
  g.time_of_day_s = 86399.999;  // rounds to 24:00:00.00 → 00:00:00.00
  std::array<char, 160> buf{};
  const std::size_t n = write(g, buf);
  const std::string_view text(buf.data(), n);
  EXPECT_NE(text.find(",000000.00,1000.0000000,N,02000.0000000,W,"), std::string_view::npos)
      << text;
}

TEST(RoundTrip, RandomSentencesWithinPrintedPrecision) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> lat(-89.9, 89.9), lon(-179.9, 179.9), tod(0, 86399.99),
      alt(-100, 3000), small(0.001, 5.0), angle(0.0, 2.0 * std::numbers::pi - 0.001);
  std::array<char, 160> buf{};
  for (int i = 0; i < 500; ++i) {
    Gga g;
    g.time_of_day_s = tod(rng);
    g.has_position = true;
    g.lat_deg = lat(rng);
    g.lon_deg = lon(rng);
    g.quality = (i % 2) ? FixQuality::kRtkFixed : FixQuality::kRtkFloat;
    g.satellites = static_cast<uint8_t>(i % 40);
    g.hdop = small(rng);
    g.altitude_msl_m = alt(rng);
    g.geoid_separation_m = small(rng) - 2.5;
    g.age_of_differential_s = small(rng);
    g.reference_station_id = static_cast<uint16_t>(i % 1024);
    const std::size_t n = write(g, buf);
    ASSERT_GT(n, 0u);
    const Gga b = parse_as<Gga>(std::string_view(buf.data(), n));
    EXPECT_NEAR(*b.time_of_day_s, *g.time_of_day_s, 0.005 + 1e-9);
    EXPECT_NEAR(b.lat_deg, g.lat_deg, 0.5e-7 / 60.0 + 1e-12);
    EXPECT_NEAR(b.lon_deg, g.lon_deg, 0.5e-7 / 60.0 + 1e-12);
    EXPECT_EQ(b.quality, g.quality);
    EXPECT_EQ(b.satellites, g.satellites);
    EXPECT_NEAR(*b.hdop, *g.hdop, 0.005 + 1e-9);
    EXPECT_NEAR(*b.altitude_msl_m, *g.altitude_msl_m, 0.0005 + 1e-9);
    EXPECT_NEAR(*b.geoid_separation_m, *g.geoid_separation_m, 0.0005 + 1e-9);
    EXPECT_NEAR(*b.age_of_differential_s, *g.age_of_differential_s, 0.05 + 1e-9);
    EXPECT_EQ(b.reference_station_id, g.reference_station_id);

    const Hdt h{{'G', 'N'}, angle(rng)};
    const std::size_t hn = write(h, buf);
    const Hdt hb = parse_as<Hdt>(std::string_view(buf.data(), hn));
    EXPECT_NEAR(*hb.heading_rad, *h.heading_rad, 0.0005 * kDeg + 1e-12);

    Gst s;
    s.talker = {'G', 'L'};
    s.time_of_day_s = tod(rng);
    s.rms_m = small(rng);
    s.sigma_major_m = small(rng);
    s.sigma_minor_m = small(rng);
    s.orientation_rad = angle(rng);
    s.sigma_lat_m = small(rng);
    s.sigma_lon_m = small(rng);
    s.sigma_alt_m = small(rng);
    const std::size_t sn = write(s, buf);
    const Gst sb = parse_as<Gst>(std::string_view(buf.data(), sn));
    EXPECT_EQ(sb.talker, s.talker);
    EXPECT_NEAR(sb.time_of_day_s, s.time_of_day_s, 0.005 + 1e-9);
    EXPECT_NEAR(*sb.rms_m, *s.rms_m, 0.0005 + 1e-9);
    EXPECT_NEAR(*sb.sigma_major_m, *s.sigma_major_m, 0.0005 + 1e-9);
    EXPECT_NEAR(*sb.sigma_minor_m, *s.sigma_minor_m, 0.0005 + 1e-9);
    EXPECT_NEAR(*sb.orientation_rad, *s.orientation_rad, 0.05 * kDeg + 1e-12);
    EXPECT_NEAR(*sb.sigma_lat_m, *s.sigma_lat_m, 0.0005 + 1e-9);
    EXPECT_NEAR(*sb.sigma_lon_m, *s.sigma_lon_m, 0.0005 + 1e-9);
    EXPECT_NEAR(*sb.sigma_alt_m, *s.sigma_alt_m, 0.0005 + 1e-9);
  }
}

TEST(RoundTrip, EmptyOptionalsStayEmpty) {
  Gga g;  // no fix: everything optional empty
  std::array<char, 160> buf{};
  const std::size_t n = write(g, buf);
  EXPECT_EQ(std::string_view(buf.data(), n).substr(0, n - 5), "$GNGGA,,,,,,0,00,,,,,,,");
  const Gga b = parse_as<Gga>(std::string_view(buf.data(), n));
  EXPECT_FALSE(b.has_position);
  EXPECT_FALSE(b.hdop);
  Gst s;
  s.time_of_day_s = 1.0;
  const std::size_t sn = write(s, buf);
  const Gst sb = parse_as<Gst>(std::string_view(buf.data(), sn));
  EXPECT_FALSE(sb.rms_m);
  EXPECT_FALSE(sb.orientation_rad);
}

// --- line splitter ---------------------------------------------------------------------------

TEST(LineSplitter, CutsStreamInArbitraryChunks) {
  const std::string stream =
      "noise$GPHDT,274.07,T*03\r\n$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*"
      "47\r\n"
      "$GPHDT,274.07,T*03\n";
  for (std::size_t chunk : {1u, 3u, 7u, 1000u}) {
    LineSplitter split;
    std::vector<std::string> lines;
    for (std::size_t i = 0; i < stream.size(); i += chunk) {
      split.feed(std::string_view(stream).substr(i, chunk),
                 [&](std::string_view l) { lines.emplace_back(l); });
    }
    ASSERT_EQ(lines.size(), 3u) << chunk;
    EXPECT_EQ(lines[0], "$GPHDT,274.07,T*03");
    EXPECT_EQ(lines[1].substr(0, 6), "$GPGGA");
    EXPECT_EQ(split.noise_bytes(), 5u);
    EXPECT_EQ(split.sentences(), 3u);
  }
}

TEST(LineSplitter, OverflowIsDiscardedAndCounted) {
  LineSplitter split;
  std::vector<std::string> lines;
  auto sink = [&](std::string_view l) { lines.emplace_back(l); };
  split.feed("$GPHDT," + std::string(200, '9') + ",T*00\r\n", sink);
  split.feed(std::string_view("$GPHDT,274.07,T*03\r\n"), sink);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0], "$GPHDT,274.07,T*03");
  EXPECT_EQ(split.overflows(), 1u);
}

TEST(LineSplitter, RestartsOnDollarAndEndsAtDatagramBoundary) {
  LineSplitter split;
  std::vector<std::string> lines;
  auto sink = [&](std::string_view l) { lines.emplace_back(l); };
  split.feed(std::string_view("$GPHDT,27$GPHDT,274.07,T*03"), sink);
  EXPECT_TRUE(lines.empty());
  split.end_of_datagram(sink);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0], "$GPHDT,274.07,T*03");
  EXPECT_EQ(split.unterminated(), 1u);
}

}  // namespace
}  // namespace dozer::nmea
