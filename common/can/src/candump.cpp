#include "dozer/can/candump.hpp"

#include <cinttypes>
#include <cstdio>
#include <stdexcept>

namespace dozer::can {

namespace {

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

}  // namespace

std::size_t format_candump(const Frame& f, std::string_view iface, char* out, std::size_t cap) {
  if (!is_well_formed(f) || f.stamp_ns < 0 || iface.size() > 15 || cap < kCandumpLineMax) return 0;
  const std::int64_t us = f.stamp_ns / 1000;
  const std::int64_t sec = us / 1'000'000;
  const std::int64_t frac = us % 1'000'000;
  int n = std::snprintf(out, cap, "(%" PRId64 ".%06" PRId64 ") %.*s %0*" PRIX32 "#", sec, frac,
                        static_cast<int>(iface.size()), iface.data(), f.extended ? 8 : 3, f.id);
  if (n <= 0 || static_cast<std::size_t>(n) >= cap) return 0;
  std::size_t len = static_cast<std::size_t>(n);
  static constexpr char kHex[] = "0123456789ABCDEF";
  if (f.rtr) {
    out[len++] = 'R';
  } else {
    for (std::uint8_t i = 0; i < f.dlc; ++i) {
      out[len++] = kHex[f.data[i] >> 4];
      out[len++] = kHex[f.data[i] & 0x0F];
    }
  }
  out[len++] = '\n';
  return len;
}

std::optional<Frame> parse_candump(std::string_view line, std::string* iface) {
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.remove_suffix(1);
  if (line.size() < 4 || line.front() != '(') return std::nullopt;
  const auto close = line.find(')');
  if (close == std::string_view::npos) return std::nullopt;
  const std::string_view stamp = line.substr(1, close - 1);
  const auto dot = stamp.find('.');
  if (dot == std::string_view::npos || dot == 0 || stamp.size() - dot - 1 != 6) return std::nullopt;
  std::int64_t sec = 0, us = 0;
  std::size_t i = 0;
  for (; i < dot; ++i) {
    if (stamp[i] < '0' || stamp[i] > '9' || sec > 100'000'000'000LL) return std::nullopt;
    sec = sec * 10 + (stamp[i] - '0');
  }
  for (i = dot + 1; i < stamp.size(); ++i) {
    if (stamp[i] < '0' || stamp[i] > '9') return std::nullopt;
    us = us * 10 + (stamp[i] - '0');
  }
  std::string_view rest = line.substr(close + 1);
  if (rest.empty() || rest.front() != ' ') return std::nullopt;
  rest.remove_prefix(1);
  const auto sp = rest.find(' ');
  if (sp == std::string_view::npos || sp == 0) return std::nullopt;
  if (iface != nullptr) *iface = std::string(rest.substr(0, sp));
  rest.remove_prefix(sp + 1);
  const auto hash = rest.find('#');
  if (hash != 3 && hash != 8) return std::nullopt;
  Frame f;
  f.extended = hash == 8;
  for (std::size_t k = 0; k < hash; ++k) {
    const int v = hex_value(rest[k]);
    if (v < 0) return std::nullopt;
    f.id = (f.id << 4) | static_cast<std::uint32_t>(v);
  }
  std::string_view data = rest.substr(hash + 1);
  if (data == "R") {
    f.rtr = true;
  } else {
    if (data.size() % 2 != 0 || data.size() > 16) return std::nullopt;
    for (std::size_t k = 0; k < data.size(); k += 2) {
      const int hi = hex_value(data[k]), lo = hex_value(data[k + 1]);
      if (hi < 0 || lo < 0) return std::nullopt;
      f.data[k / 2] = static_cast<std::uint8_t>(hi * 16 + lo);
    }
    f.dlc = static_cast<std::uint8_t>(data.size() / 2);
  }
  if (!is_well_formed(f)) return std::nullopt;
  f.stamp_ns = (sec * 1'000'000 + us) * 1000;
  return f;
}

CandumpWriter::CandumpWriter(const std::string& path) : file_(path) {
  if (!file_) throw std::runtime_error("cannot write the CAN log " + path);
}

void CandumpWriter::write(const Frame& f, std::string_view iface) {
  char line[kCandumpLineMax];
  const std::size_t n = format_candump(f, iface, line, sizeof line);
  if (n == 0) return;
  file_.write(line, static_cast<std::streamsize>(n));
  ++frames_;
}

}  // namespace dozer::can
