#include "dozer/nmea/nmea.hpp"

#include <charconv>
#include <cmath>
#include <numbers>

namespace dozer::nmea {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

/// Fields of a sentence body (after the address field), split on ','.
struct Fields {
  static constexpr std::size_t kMax = 24;
  std::array<std::string_view, kMax> f{};
  std::size_t n = 0;
  bool overflow = false;
};

Fields split(std::string_view body) {
  Fields out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = body.find(',', start);
    const std::string_view field = body.substr(
        start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    if (out.n == Fields::kMax) {
      out.overflow = true;
      return out;
    }
    out.f[out.n++] = field;
    if (comma == std::string_view::npos) return out;
    start = comma + 1;
  }
}

bool is_digit(char c) {
  return c >= '0' && c <= '9';
}

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

/// A decimal number: optional '-', digits, optional '.' and digits. No exponent, no '+'.
bool parse_double(std::string_view s, double& out) {
  if (s.empty()) return false;
  bool digit = false;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (is_digit(c)) {
      digit = true;
    } else if (!(c == '.' || (c == '-' && i == 0))) {
      return false;
    }
  }
  if (!digit) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out, std::chars_format::fixed);
  return r.ec == std::errc() && r.ptr == s.data() + s.size() && std::isfinite(out);
}

bool parse_uint(std::string_view s, unsigned max, unsigned& out) {
  if (s.empty()) return false;
  for (const char c : s) {
    if (!is_digit(c)) return false;
  }
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size() && out <= max;
}

/// Optional numeric field: empty → nullopt; else must parse.
bool parse_optional(std::string_view s, std::optional<double>& out) {
  if (s.empty()) {
    out.reset();
    return true;
  }
  double v = 0.0;
  if (!parse_double(s, v)) return false;
  out = v;
  return true;
}

/// "hhmmss.ss" → seconds of day.
bool parse_time(std::string_view s, double& out) {
  if (s.size() < 6) return false;
  unsigned hh = 0, mm = 0;
  if (!parse_uint(s.substr(0, 2), 23, hh) || !parse_uint(s.substr(2, 2), 59, mm)) return false;
  double ss = 0.0;
  const std::string_view sec = s.substr(4);
  if (sec.size() < 2 || !is_digit(sec[0]) || !is_digit(sec[1]) || !parse_double(sec, ss) ||
      ss < 0.0 || ss >= 61.0) {
    return false;
  }
  out = hh * 3600.0 + mm * 60.0 + ss;
  return true;
}

/// "ddmm.mmmm" / "dddmm.mmmm" → degrees (unsigned).
bool parse_angle(std::string_view s, unsigned max_deg, double& out) {
  const std::size_t dot = s.find('.');
  const std::size_t int_len = dot == std::string_view::npos ? s.size() : dot;
  if (int_len < 3 || int_len > 5) return false;
  unsigned deg = 0;
  double minutes = 0.0;
  if (!parse_uint(s.substr(0, int_len - 2), max_deg, deg)) return false;
  const std::string_view min = s.substr(int_len - 2);
  if (min[0] == '-' || !parse_double(min, minutes) || minutes >= 60.0) return false;
  out = deg + minutes / 60.0;
  return out <= max_deg;
}

ParseError parse_gga(const Fields& f, Gga& g) {
  if (f.n != 14) return ParseError::kWrongFieldCount;
  // f: 0 time, 1 lat, 2 N/S, 3 lon, 4 E/W, 5 quality, 6 sats, 7 hdop, 8 alt, 9 M, 10 sep,
  //    11 M, 12 age, 13 station
  g = Gga{};
  if (!f.f[0].empty()) {
    double t = 0.0;
    if (!parse_time(f.f[0], t)) return ParseError::kBadNumber;
    g.time_of_day_s = t;
  }
  unsigned q = 0;
  if (!parse_uint(f.f[5], 8, q))
    return f.f[5].empty() ? ParseError::kMissingField : ParseError::kBadNumber;
  g.quality = static_cast<FixQuality>(q);
  const bool has_lat = !f.f[1].empty(), has_lon = !f.f[3].empty();
  if (has_lat != has_lon) return ParseError::kMissingField;
  if (has_lat) {
    if (!parse_angle(f.f[1], 90, g.lat_deg) || !parse_angle(f.f[3], 180, g.lon_deg)) {
      return ParseError::kBadNumber;
    }
    if (f.f[2] == "S") {
      g.lat_deg = -g.lat_deg;
    } else if (f.f[2] != "N") {
      return ParseError::kBadField;
    }
    if (f.f[4] == "W") {
      g.lon_deg = -g.lon_deg;
    } else if (f.f[4] != "E") {
      return ParseError::kBadField;
    }
    g.has_position = true;
  } else if (!f.f[2].empty() || !f.f[4].empty()) {
    return ParseError::kBadField;
  }
  if (!f.f[6].empty()) {
    unsigned sats = 0;
    if (!parse_uint(f.f[6], 99, sats)) return ParseError::kBadNumber;
    g.satellites = static_cast<uint8_t>(sats);
  }
  if (!parse_optional(f.f[7], g.hdop) || !parse_optional(f.f[8], g.altitude_msl_m) ||
      !parse_optional(f.f[10], g.geoid_separation_m) ||
      !parse_optional(f.f[12], g.age_of_differential_s)) {
    return ParseError::kBadNumber;
  }
  const auto outside = [](const std::optional<double>& v, double lo, double hi) { return v && !(*v >= lo && *v <= hi); };
  if (outside(g.hdop, 0.0, limits::kMaxHdop) || outside(g.age_of_differential_s, 0.0, limits::kMaxDifferentialAge) ||
      outside(g.altitude_msl_m, limits::kMinAltitude, limits::kMaxAltitude) ||
      outside(g.geoid_separation_m, -limits::kMaxGeoidSeparation, limits::kMaxGeoidSeparation)) {
    return ParseError::kBadNumber;
  }
  if ((!f.f[9].empty() && f.f[9] != "M") || (!f.f[11].empty() && f.f[11] != "M") ||
      (g.altitude_msl_m && f.f[9].empty()) || (g.geoid_separation_m && f.f[11].empty())) {
    return ParseError::kBadField;
  }
  if (!f.f[13].empty()) {
    unsigned id = 0;
    if (!parse_uint(f.f[13], 1023, id)) return ParseError::kBadNumber;
    g.reference_station_id = static_cast<uint16_t>(id);
  }
  if (g.quality != FixQuality::kInvalid &&
      (!g.time_of_day_s || !g.has_position || !g.altitude_msl_m)) {
    return ParseError::kMissingField;
  }
  return ParseError::kOk;
}

ParseError parse_hdt(const Fields& f, Hdt& h) {
  if (f.n != 2) return ParseError::kWrongFieldCount;
  h = Hdt{};
  if (f.f[1] != "T") return ParseError::kBadField;
  if (f.f[0].empty()) return ParseError::kOk;
  double deg = 0.0;
  if (!parse_double(f.f[0], deg) || deg < 0.0 || deg > 360.0) return ParseError::kBadNumber;
  if (deg == 360.0) deg = 0.0;
  h.heading_rad = deg * kDegToRad;
  return ParseError::kOk;
}

ParseError parse_gst(const Fields& f, Gst& g) {
  if (f.n != 8) return ParseError::kWrongFieldCount;
  g = Gst{};
  if (f.f[0].empty()) return ParseError::kMissingField;
  if (!parse_time(f.f[0], g.time_of_day_s)) return ParseError::kBadNumber;
  std::array<std::optional<double>*, 7> out{&g.rms_m,           &g.sigma_major_m, &g.sigma_minor_m,
                                            &g.orientation_rad, &g.sigma_lat_m,   &g.sigma_lon_m,
                                            &g.sigma_alt_m};
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (!parse_optional(f.f[i + 1], *out[i]) || (*out[i] && !(**out[i] >= 0.0 && **out[i] <= limits::kMaxSigma))) {
      return ParseError::kBadNumber;
    }
  }
  if (g.orientation_rad) {
    if (*g.orientation_rad > 360.0) return ParseError::kBadNumber;
    *g.orientation_rad *= kDegToRad;
  }
  return ParseError::kOk;
}

// --- writer -----------------------------------------------------------------------------------

/// Appends to a fixed buffer; remembers overflow instead of failing at every step.
class Out {
 public:
  explicit Out(std::span<char> buf) : buf_(buf) {}
  void put(char c) {
    if (n_ < buf_.size()) {
      buf_[n_++] = c;
    } else {
      ok_ = false;
    }
  }
  void put(std::string_view s) {
    for (const char c : s) put(c);
  }
  void uint_padded(uint64_t v, int width) {
    std::array<char, 24> tmp{};
    const auto r = std::to_chars(tmp.data(), tmp.data() + tmp.size(), v);
    const auto len = static_cast<int>(r.ptr - tmp.data());
    for (int i = len; i < width; ++i) put('0');
    put(std::string_view(tmp.data(), static_cast<std::size_t>(len)));
  }
  void fixed(double v, int decimals) {
    if (!std::isfinite(v)) return;  // empty field
    std::array<char, 48> tmp{};
    const auto r =
        std::to_chars(tmp.data(), tmp.data() + tmp.size(), v, std::chars_format::fixed, decimals);
    if (r.ec != std::errc()) {
      ok_ = false;
      return;
    }
    put(std::string_view(tmp.data(), static_cast<std::size_t>(r.ptr - tmp.data())));
  }
  void optional(const std::optional<double>& v, int decimals) {
    if (v) fixed(*v, decimals);
  }
  void time(double t) {
    if (!std::isfinite(t)) return;
    const int64_t cs = ((std::llround(t * 100.0) % 8'640'000) + 8'640'000) % 8'640'000;
    uint_padded(static_cast<uint64_t>(cs / 360'000), 2);
    uint_padded(static_cast<uint64_t>(cs / 6'000 % 60), 2);
    uint_padded(static_cast<uint64_t>(cs / 100 % 60), 2);
    put('.');
    uint_padded(static_cast<uint64_t>(cs % 100), 2);
  }
  /// |deg| as d..dmm.mmmmmmm with `deg_digits` degree digits.
  void angle(double deg, int deg_digits) {
    constexpr int64_t kUnitsPerMinute = 10'000'000;
    const int64_t units = std::llround(std::fabs(deg) * 60.0 * kUnitsPerMinute);
    const int64_t d = units / (60 * kUnitsPerMinute);
    const int64_t rem = units % (60 * kUnitsPerMinute);
    uint_padded(static_cast<uint64_t>(d), deg_digits);
    uint_padded(static_cast<uint64_t>(rem / kUnitsPerMinute), 2);
    put('.');
    uint_padded(static_cast<uint64_t>(rem % kUnitsPerMinute), 7);
  }
  /// Closes the sentence: "*hh\r\n"; returns its length or 0.
  std::size_t finish() {
    uint8_t sum = 0;
    for (std::size_t i = 1; i < n_ && i < buf_.size(); ++i) sum ^= static_cast<uint8_t>(buf_[i]);
    constexpr std::string_view kHex = "0123456789ABCDEF";
    put('*');
    put(kHex[sum >> 4]);
    put(kHex[sum & 0xF]);
    put("\r\n");
    return ok_ && n_ - 2 <= kMaxSentenceLength ? n_ : 0;
  }

 private:
  std::span<char> buf_;
  std::size_t n_ = 0;
  bool ok_ = true;
};

void address(Out& o, const Talker& t, std::string_view type) {
  o.put('$');
  o.put(t[0]);
  o.put(t[1]);
  o.put(type);
}

}  // namespace

const char* to_string(ParseError e) {
  switch (e) {
    case ParseError::kOk:
      return "ok";
    case ParseError::kTooLong:
      return "too long";
    case ParseError::kBadFraming:
      return "bad framing";
    case ParseError::kMissingChecksum:
      return "missing checksum";
    case ParseError::kBadChecksum:
      return "bad checksum";
    case ParseError::kUnknownSentence:
      return "unknown sentence";
    case ParseError::kWrongFieldCount:
      return "wrong field count";
    case ParseError::kBadNumber:
      return "bad number";
    case ParseError::kBadField:
      return "bad field";
    case ParseError::kMissingField:
      return "missing field";
  }
  return "?";
}

uint8_t checksum(std::string_view body) {
  uint8_t sum = 0;
  for (const char c : body) sum ^= static_cast<uint8_t>(c);
  return sum;
}

ParseError parse(std::string_view line, Sentence& out) {
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.remove_suffix(1);
  if (line.size() > kMaxSentenceLength) return ParseError::kTooLong;
  if (line.empty() || line[0] != '$') return ParseError::kBadFraming;
  for (const char c : line) {
    if (c < 0x20 || c > 0x7E) return ParseError::kBadFraming;
  }
  const std::size_t star = line.rfind('*');
  if (star == std::string_view::npos) return ParseError::kMissingChecksum;
  if (star + 3 != line.size()) return ParseError::kBadChecksum;
  const int hi = hex_value(line[star + 1]), lo = hex_value(line[star + 2]);
  if (hi < 0 || lo < 0) return ParseError::kBadChecksum;
  const std::string_view body = line.substr(1, star - 1);
  if (checksum(body) != static_cast<uint8_t>(hi * 16 + lo)) return ParseError::kBadChecksum;
  if (body.find('*') != std::string_view::npos) return ParseError::kBadFraming;

  const std::size_t comma = body.find(',');
  const std::string_view addr = body.substr(0, comma);
  if (addr.size() >= 1 && addr[0] == 'P') return ParseError::kUnknownSentence;  // proprietary
  if (addr.size() != 5) return ParseError::kUnknownSentence;
  for (const char c : addr) {
    if (c < 'A' || c > 'Z') return ParseError::kBadFraming;
  }
  const Talker talker{addr[0], addr[1]};
  const std::string_view type = addr.substr(2);
  if (type != "GGA" && type != "HDT" && type != "GST") return ParseError::kUnknownSentence;
  if (comma == std::string_view::npos) return ParseError::kWrongFieldCount;
  const Fields f = split(body.substr(comma + 1));
  if (f.overflow) return ParseError::kWrongFieldCount;

  if (type == "GGA") {
    Gga g;
    const ParseError e = parse_gga(f, g);
    if (e != ParseError::kOk) return e;
    g.talker = talker;
    out = g;
  } else if (type == "HDT") {
    Hdt h;
    const ParseError e = parse_hdt(f, h);
    if (e != ParseError::kOk) return e;
    h.talker = talker;
    out = h;
  } else {
    Gst g;
    const ParseError e = parse_gst(f, g);
    if (e != ParseError::kOk) return e;
    g.talker = talker;
    out = g;
  }
  return ParseError::kOk;
}

std::size_t write(const Gga& s, std::span<char> buf) {
  Out o(buf);
  address(o, s.talker, "GGA");
  o.put(',');
  if (s.time_of_day_s) o.time(*s.time_of_day_s);
  o.put(',');
  if (s.has_position) {
    o.angle(s.lat_deg, 2);
    o.put(s.lat_deg < 0.0 ? ",S," : ",N,");
    o.angle(s.lon_deg, 3);
    o.put(s.lon_deg < 0.0 ? ",W," : ",E,");
  } else {
    o.put(",,,,");
  }
  o.uint_padded(static_cast<uint8_t>(s.quality), 1);
  o.put(',');
  o.uint_padded(s.satellites, 2);
  o.put(',');
  o.optional(s.hdop, 2);
  o.put(',');
  o.optional(s.altitude_msl_m, 3);
  o.put(s.altitude_msl_m && std::isfinite(*s.altitude_msl_m) ? ",M," : ",,");
  o.optional(s.geoid_separation_m, 3);
  o.put(s.geoid_separation_m && std::isfinite(*s.geoid_separation_m) ? ",M," : ",,");
  o.optional(s.age_of_differential_s, 1);
  o.put(',');
  if (s.reference_station_id) o.uint_padded(*s.reference_station_id, 4);
  return o.finish();
}

std::size_t write(const Hdt& s, std::span<char> buf) {
  Out o(buf);
  address(o, s.talker, "HDT");
  o.put(',');
  if (s.heading_rad && std::isfinite(*s.heading_rad)) {
    double deg = std::fmod(*s.heading_rad / kDegToRad, 360.0);
    if (deg < 0.0) deg += 360.0;
    if (deg >= 359.9995) deg = 0.0;  // would print as 360.000
    o.fixed(deg, 3);
  }
  o.put(",T");
  return o.finish();
}

std::size_t write(const Gst& s, std::span<char> buf) {
  Out o(buf);
  address(o, s.talker, "GST");
  o.put(',');
  o.time(s.time_of_day_s);
  for (const auto* v : {&s.rms_m, &s.sigma_major_m, &s.sigma_minor_m}) {
    o.put(',');
    o.optional(*v, 3);
  }
  o.put(',');
  if (s.orientation_rad && std::isfinite(*s.orientation_rad)) {
    double deg = std::fmod(*s.orientation_rad / kDegToRad, 360.0);
    if (deg < 0.0) deg += 360.0;
    o.fixed(deg, 1);
  }
  for (const auto* v : {&s.sigma_lat_m, &s.sigma_lon_m, &s.sigma_alt_m}) {
    o.put(',');
    o.optional(*v, 3);
  }
  return o.finish();
}

}  // namespace dozer::nmea
