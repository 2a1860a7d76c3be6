// dozer::nmea — NMEA 0183 GGA, HDT and GST: writer (dozer-sim's GNSS receiver) and parser
// (dozer-control's GNSS intake), with checksum validation and rejection counters by reason.
//
// Units: latitude/longitude in degrees (WGS84, north/east positive), heights in metres,
// time of day in seconds since 00:00:00 UTC, angles (HDT heading, GST orientation) in radians
// measured clockwise from true north (the NMEA convention; note that a heading h is the ENU yaw
// π/2 − h of the antenna baseline).
//
// Real-time contract: parse(), Parser::parse(), write() and LineSplitter::feed() never allocate,
// lock or throw; they work on caller-owned buffers and std::string_view.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <variant>

namespace dozer::nmea {

/// Longest accepted sentence, from '$' to the checksum digits, without CR LF. NMEA 0183 allows
/// 82 characters including CR LF; RTK receivers printing extra decimals exceed that, so dozer
/// accepts up to 128.
inline constexpr std::size_t kMaxSentenceLength = 128;

/// Physical limits of the numbers a sentence may carry; a finite value outside them is
/// refused as kBadNumber like one that does not parse (a receiver never reports them).
namespace limits {
inline constexpr double kMinAltitude = -1000.0;   ///< [m] MSL (Dead Sea shore −430 m)
inline constexpr double kMaxAltitude = 20000.0;   ///< [m] MSL (above any ground vehicle)
inline constexpr double kMaxGeoidSeparation = 200.0;  ///< [m] |N| (EGM96 spans −107 … +86 m)
inline constexpr double kMaxHdop = 100.0;         ///< [1] (receivers print 99.99 for "none")
inline constexpr double kMaxDifferentialAge = 9999.0;  ///< [s] the field's 4 digits
inline constexpr double kMaxSigma = 100000.0;     ///< [m] GST RMS and σ (99999 = "unknown")
}  // namespace limits

/// Two-letter talker id: GP (GPS), GN (multi-constellation), GL (GLONASS), GA (Galileo),
/// GB/BD (BeiDou), GQ (QZSS), ... any two upper-case letters are accepted.
using Talker = std::array<char, 2>;

/// GGA quality indicator.
enum class FixQuality : uint8_t {
  kInvalid = 0,
  kGps = 1,   ///< autonomous (SPS)
  kDgps = 2,  ///< differential (SBAS/DGPS)
  kPps = 3,
  kRtkFixed = 4,
  kRtkFloat = 5,
  kDeadReckoning = 6,
  kManual = 7,
  kSimulation = 8,
};

/// GGA: position fix. Fields a receiver may leave empty are optional; a fix (quality != 0)
/// requires time, position and altitude.
struct Gga {
  Talker talker{'G', 'N'};
  std::optional<double> time_of_day_s;  ///< [s] UTC
  bool has_position = false;
  double lat_deg = 0.0;  ///< [deg] WGS84, north positive
  double lon_deg = 0.0;  ///< [deg] WGS84, east positive
  FixQuality quality = FixQuality::kInvalid;
  uint8_t satellites = 0;
  std::optional<double> hdop;                    ///< [1]
  std::optional<double> altitude_msl_m;          ///< antenna altitude above mean sea level [m]
  std::optional<double> geoid_separation_m;      ///< geoid above WGS84 ellipsoid [m]
  std::optional<double> age_of_differential_s;   ///< [s]
  std::optional<uint16_t> reference_station_id;  ///< 0..1023
};

/// HDT: true heading (dual-antenna receivers). Empty heading = no heading solution.
struct Hdt {
  Talker talker{'G', 'N'};
  std::optional<double> heading_rad;  ///< [rad] clockwise from true north, [0, 2π)
};

/// GST: pseudorange error statistics (1-sigma). Fields may be empty.
struct Gst {
  Talker talker{'G', 'N'};
  double time_of_day_s = 0.0;             ///< [s] UTC
  std::optional<double> rms_m;            ///< RMS of the pseudorange residuals [m]
  std::optional<double> sigma_major_m;    ///< error ellipse semi-major axis [m]
  std::optional<double> sigma_minor_m;    ///< error ellipse semi-minor axis [m]
  std::optional<double> orientation_rad;  ///< semi-major axis, clockwise from true north [rad]
  std::optional<double> sigma_lat_m;      ///< [m]
  std::optional<double> sigma_lon_m;      ///< [m]
  std::optional<double> sigma_alt_m;      ///< [m]
};

using Sentence = std::variant<Gga, Hdt, Gst>;

/// Why a sentence was rejected (kOk: accepted).
enum class ParseError : uint8_t {
  kOk,
  kTooLong,          ///< longer than kMaxSentenceLength
  kBadFraming,       ///< no leading '$', bad talker id, or a non-printable character
  kMissingChecksum,  ///< no "*hh"
  kBadChecksum,      ///< checksum mismatch, or not two hex digits after '*'
  kUnknownSentence,  ///< not GGA, HDT or GST (or proprietary)
  kWrongFieldCount,
  kBadNumber,     ///< a numeric field does not parse or is out of its range
  kBadField,      ///< a letter field (N/S, E/W, M, T) is wrong
  kMissingField,  ///< a field required by the fix quality is empty
};
inline constexpr std::size_t kParseErrorCount = 10;
const char* to_string(ParseError e);

/// Parses one sentence ("$GNGGA,...*hh", optional trailing CR/LF). `out` is written on kOk.
ParseError parse(std::string_view line, Sentence& out);

/// Checksum of the characters between '$' and '*' (XOR of their bytes).
uint8_t checksum(std::string_view body);

/// parse() with counters of accepted and rejected sentences by reason.
class Parser {
 public:
  ParseError parse(std::string_view line, Sentence& out) {
    const ParseError e = nmea::parse(line, out);
    ++counts_[static_cast<std::size_t>(e)];
    return e;
  }
  uint64_t accepted() const { return counts_[0]; }
  uint64_t rejected(ParseError reason) const { return counts_[static_cast<std::size_t>(reason)]; }
  uint64_t rejected_total() const {
    uint64_t n = 0;
    for (std::size_t i = 1; i < kParseErrorCount; ++i) n += counts_[i];
    return n;
  }

 private:
  std::array<uint64_t, kParseErrorCount> counts_{};
};

/// Writers: the sentence with checksum and CR LF into `out`; returns its length, or 0 when
/// `out` is too small. Precision: time 0.01 s, lat/lon 1e-7 arc-minute (≈ 0.2 mm), heights
/// 1 mm, HDOP 0.01, heading 0.001°, GST sigmas 1 mm, orientation 0.1°. Empty optionals (and
/// NaN values) are written as empty fields.
std::size_t write(const Gga& s, std::span<char> out);
std::size_t write(const Hdt& s, std::span<char> out);
std::size_t write(const Gst& s, std::span<char> out);

/// Cuts a byte stream (serial, TCP) or datagrams (UDP) into sentences: a sentence starts at
/// '$' and ends at CR or LF. The buffer is bounded; a sentence longer than kMaxSentenceLength
/// is discarded and counted as an overflow. Bytes outside sentences are counted and ignored.
class LineSplitter {
 public:
  /// Calls on_line(std::string_view) for every complete sentence (without CR/LF). The view is
  /// valid only during the call.
  template <class F>
  void feed(std::string_view bytes, F&& on_line) {
    for (const char c : bytes) {
      if (c == '$') {
        if (in_sentence_) ++unterminated_;
        in_sentence_ = true;
        overflowed_ = false;
        length_ = 0;
        buffer_[length_++] = c;
      } else if (c == '\r' || c == '\n') {
        finish(on_line);
      } else if (!in_sentence_) {
        ++noise_bytes_;
      } else if (length_ < buffer_.size()) {
        buffer_[length_++] = c;
      } else if (!overflowed_) {
        overflowed_ = true;
        ++overflows_;
      }
    }
  }

  /// Ends a pending sentence at a datagram boundary (a datagram may omit the final CR LF).
  template <class F>
  void end_of_datagram(F&& on_line) {
    finish(on_line);
  }

  uint64_t sentences() const { return sentences_; }
  uint64_t overflows() const { return overflows_; }
  uint64_t unterminated() const { return unterminated_; }  ///< a '$' arrived mid-sentence
  uint64_t noise_bytes() const { return noise_bytes_; }

 private:
  template <class F>
  void finish(F&& on_line) {
    if (in_sentence_ && !overflowed_) {
      ++sentences_;
      on_line(std::string_view(buffer_.data(), length_));
    }
    in_sentence_ = false;
    overflowed_ = false;
    length_ = 0;
  }

  std::array<char, kMaxSentenceLength> buffer_{};
  std::size_t length_ = 0;
  bool in_sentence_ = false;
  bool overflowed_ = false;
  uint64_t sentences_ = 0;
  uint64_t overflows_ = 0;
  uint64_t unterminated_ = 0;
  uint64_t noise_bytes_ = 0;
};

}  // namespace dozer::nmea
