#include "dozer/spy/cdr_json.hpp"

#include "dozer/maptile/crc32c.hpp"

#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>

namespace dozer::spy {

namespace {

constexpr int kMaxDepth = 64;

// Bounds-checked reader over the CDR body (after the encapsulation header).
class CdrReader {
 public:
  CdrReader(std::span<const uint8_t> body, bool little_endian)
      : body_(body), little_(little_endian) {}

  // Aligns to `n` bytes relative to the body start (XCDR1: n is the primitive's size, max 8).
  bool align(std::size_t n) {
    const std::size_t aligned = (pos_ + n - 1) / n * n;
    if (aligned > body_.size()) return fail("alignment past the end");
    pos_ = aligned;
    return true;
  }

  template <typename T>
  bool read(T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    if (!align(sizeof(T) > 8 ? 8 : sizeof(T))) return false;
    if (body_.size() - pos_ < sizeof(T)) return fail("value past the end");
    std::array<uint8_t, sizeof(T)> raw;
    std::memcpy(raw.data(), body_.data() + pos_, sizeof(T));
    const bool host_little = std::endian::native == std::endian::little;
    if (host_little != little_) {
      for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(raw[i], raw[sizeof(T) - 1 - i]);
    }
    std::memcpy(&value, raw.data(), sizeof(T));
    pos_ += sizeof(T);
    return true;
  }

  bool bytes(std::size_t n, std::span<const uint8_t>& out) {
    if (body_.size() - pos_ < n) return fail("byte run of " + std::to_string(n) + " past the end");
    out = body_.subspan(pos_, n);
    pos_ += n;
    return true;
  }

  std::size_t remaining() const { return body_.size() - pos_; }
  std::size_t pos() const { return pos_; }
  bool fail(const std::string& what) {
    if (error_.empty()) error_ = what + " at body offset " + std::to_string(pos_);
    return false;
  }
  const std::string& error() const { return error_; }

 private:
  std::span<const uint8_t> body_;
  bool little_;
  std::size_t pos_ = 0;
  std::string error_;
};

template <typename T>
void append_number(std::string& out, T value) {
  if constexpr (std::is_floating_point_v<T>) {
    if (std::isnan(value)) {
      out += "\"nan\"";
      return;
    }
    if (std::isinf(value)) {
      out += value > 0 ? "\"inf\"" : "\"-inf\"";
      return;
    }
  }
  std::array<char, 64> buf;
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), value);
  out.append(buf.data(), res.ptr);
}

// Smallest encoded size of one element, so a sequence count can be checked against the bytes left
// before anything is allocated or looped over.
std::size_t min_wire_size(const TypeNode& t, int depth = 0) {
  if (depth > kMaxDepth) return 1;
  switch (t.kind) {
    case Kind::kBool:
    case Kind::kByte:
    case Kind::kChar8: return 1;
    case Kind::kInt16:
    case Kind::kUInt16: return 2;
    case Kind::kInt32:
    case Kind::kUInt32:
    case Kind::kFloat32:
    case Kind::kChar16:
    case Kind::kString:
    case Kind::kWString:
    case Kind::kSequence: return 4;
    case Kind::kInt64:
    case Kind::kUInt64:
    case Kind::kFloat64: return 8;
    case Kind::kFloat128: return 16;
    case Kind::kEnum: return t.enum_bits / 8;
    case Kind::kArray: {
      std::size_t n = min_wire_size(*t.element, depth + 1);
      for (uint32_t d : t.dims) n *= d;
      return n;
    }
    case Kind::kStruct: {
      std::size_t n = 0;
      for (const Member& m : t.members) n += min_wire_size(*m.type, depth + 1);
      return n;
    }
  }
  return 1;
}

class Walker {
 public:
  Walker(CdrReader& in, const JsonOptions& options) : in_(in), options_(options) {}

  bool value(const TypeNode& t, std::string& out, int depth) {
    if (depth > kMaxDepth) return in_.fail("type nesting deeper than 64");
    switch (t.kind) {
      case Kind::kBool: {
        uint8_t v = 0;
        if (!in_.read(v)) return false;
        out += v != 0 ? "true" : "false";
        return true;
      }
      case Kind::kByte: return number<uint8_t>(out);
      case Kind::kInt16: return number<int16_t>(out);
      case Kind::kUInt16: return number<uint16_t>(out);
      case Kind::kInt32: return number<int32_t>(out);
      case Kind::kUInt32: return number<uint32_t>(out);
      case Kind::kInt64: return number<int64_t>(out);
      case Kind::kUInt64: return number<uint64_t>(out);
      case Kind::kFloat32: return number<float>(out);
      case Kind::kFloat64: return number<double>(out);
      case Kind::kFloat128: {
        // Not representable portably; shown as its 16 raw bytes.
        if (!in_.align(8)) return false;
        std::span<const uint8_t> raw;
        if (!in_.bytes(16, raw)) return false;
        out += "\"" + base64(raw) + "\"";
        return true;
      }
      case Kind::kChar8: {
        char c = 0;
        if (!in_.read(c)) return false;
        out += json_escape(std::string(1, c));
        return true;
      }
      case Kind::kChar16: {
        // Fast CDR 1.x writes wchar as 4 bytes.
        uint32_t c = 0;
        if (!in_.read(c)) return false;
        append_number(out, c);
        return true;
      }
      case Kind::kString: return string(t, out);
      case Kind::kWString: return wstring(t, out);
      case Kind::kEnum: return enumeration(t, out);
      case Kind::kStruct: return structure(t, out, depth);
      case Kind::kSequence: {
        uint32_t count = 0;
        if (!in_.read(count)) return false;
        if (t.bound != 0 && count > t.bound) {
          return in_.fail("sequence count " + std::to_string(count) + " exceeds bound " +
                          std::to_string(t.bound));
        }
        return elements(*t.element, count, out, depth);
      }
      case Kind::kArray: return array(t, 0, out, depth);
    }
    return in_.fail("unknown type kind");
  }

 private:
  template <typename T>
  bool number(std::string& out) {
    T v{};
    if (!in_.read(v)) return false;
    append_number(out, v);
    return true;
  }

  bool string(const TypeNode& t, std::string& out) {
    uint32_t length = 0;
    if (!in_.read(length)) return false;
    if (length > in_.remaining()) {
      return in_.fail("string length " + std::to_string(length) + " past the end");
    }
    std::span<const uint8_t> raw;
    if (!in_.bytes(length, raw)) return false;
    std::size_t n = raw.size();
    if (n > 0 && raw[n - 1] == 0) --n;  // the terminating NUL counts in the length
    if (t.bound != 0 && n > t.bound) {
      return in_.fail("string of " + std::to_string(n) + " chars exceeds bound " +
                      std::to_string(t.bound));
    }
    out += json_escape(std::string(reinterpret_cast<const char*>(raw.data()), n));
    return true;
  }

  bool wstring(const TypeNode& t, std::string& out) {
    // Fast CDR 1.x: uint32 count of characters (no terminator), each 4 bytes.
    uint32_t count = 0;
    if (!in_.read(count)) return false;
    if (t.bound != 0 && count > t.bound) return in_.fail("wstring exceeds its bound");
    if (count > in_.remaining() / 4) return in_.fail("wstring length past the end");
    std::string text;
    for (uint32_t i = 0; i < count; ++i) {
      uint32_t c = 0;
      if (!in_.read(c)) return false;
      text += c < 0x80 ? static_cast<char>(c) : '?';
    }
    out += json_escape(text);
    return true;
  }

  bool enumeration(const TypeNode& t, std::string& out) {
    int64_t value = 0;
    if (t.enum_bits <= 8) {
      uint8_t v = 0;
      if (!in_.read(v)) return false;
      value = v;
    } else if (t.enum_bits <= 16) {
      uint16_t v = 0;
      if (!in_.read(v)) return false;
      value = v;
    } else {
      int32_t v = 0;
      if (!in_.read(v)) return false;
      value = v;
    }
    for (const auto& [v, name] : t.enumerators) {
      if (v == value) {
        out += json_escape(name);
        return true;
      }
    }
    append_number(out, value);  // a value the type does not name: shown as the number
    return true;
  }

  bool structure(const TypeNode& t, std::string& out, int depth) {
    out += '{';
    bool first = true;
    for (const Member& m : t.members) {
      if (!first) out += ',';
      first = false;
      out += json_escape(m.name);
      out += ':';
      if (!value(*m.type, out, depth + 1)) return false;
    }
    out += '}';
    return true;
  }

  bool byte_run(std::size_t count, std::string& out) {
    std::span<const uint8_t> raw;
    if (!in_.bytes(count, raw)) return false;
    if (raw.size() <= options_.max_inline_bytes) {
      out += "\"" + base64(raw) + "\"";
    } else {
      std::array<char, 9> hex;
      std::snprintf(hex.data(), hex.size(), "%08x", maptile::crc32c(raw));
      out += "{\"len\":" + std::to_string(raw.size()) + ",\"crc32c\":\"" + hex.data() + "\"}";
    }
    return true;
  }

  bool elements(const TypeNode& element, std::size_t count, std::string& out, int depth) {
    const std::size_t min = min_wire_size(element);
    if (min > 0 && count > in_.remaining() / min) {
      return in_.fail("collection of " + std::to_string(count) + " elements past the end");
    }
    if (element.kind == Kind::kByte) return byte_run(count, out);
    out += '[';
    for (std::size_t i = 0; i < count; ++i) {
      if (i != 0) out += ',';
      if (!value(element, out, depth + 1)) return false;
    }
    out += ']';
    return true;
  }

  bool array(const TypeNode& t, std::size_t dim, std::string& out, int depth) {
    if (dim + 1 == t.dims.size()) return elements(*t.element, t.dims[dim], out, depth);
    out += '[';
    for (uint32_t i = 0; i < t.dims[dim]; ++i) {
      if (i != 0) out += ',';
      if (!array(t, dim + 1, out, depth + 1)) return false;
    }
    out += ']';
    return true;
  }

  CdrReader& in_;
  const JsonOptions& options_;
};

}  // namespace

DecodeResult decode_to_json(const TypeNode& type, std::span<const uint8_t> payload,
                            const JsonOptions& options) {
  DecodeResult result;
  if (payload.size() < 4) {
    result.error = "payload of " + std::to_string(payload.size()) + " bytes has no encapsulation";
    return result;
  }
  const unsigned scheme = (static_cast<unsigned>(payload[0]) << 8) | payload[1];
  if (scheme > 1) {
    char hex[8];
    std::snprintf(hex, sizeof hex, "0x%04x", scheme);
    result.error = std::string("unsupported encapsulation ") + hex + " (only plain CDR BE/LE)";
    return result;
  }
  CdrReader in(payload.subspan(4), scheme == 1);
  Walker walker(in, options);
  std::string json;
  json.reserve(256);
  if (!walker.value(type, json, 0)) {
    result.error = in.error();
    return result;
  }
  result.ok = true;
  result.json = std::move(json);
  return result;
}

std::string json_escape(const std::string& text) {
  std::string out;
  out.reserve(text.size() + 2);
  out += '"';
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += ch;
        }
    }
  }
  out += '"';
  return out;
}

std::string base64(std::span<const uint8_t> bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 3 <= bytes.size(); i += 3) {
    const uint32_t v = (uint32_t{bytes[i]} << 16) | (uint32_t{bytes[i + 1]} << 8) | bytes[i + 2];
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  if (const std::size_t rest = bytes.size() - i; rest > 0) {
    uint32_t v = uint32_t{bytes[i]} << 16;
    if (rest == 2) v |= uint32_t{bytes[i + 1]} << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += rest == 2 ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}


}  // namespace dozer::spy
