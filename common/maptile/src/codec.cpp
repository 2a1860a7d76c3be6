#include "dozer/maptile/codec.hpp"

#include <zstd.h>

#include <algorithm>
#include <cstdarg>
#include <cstdio>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>

#include "dozer/maptile/crc32c.hpp"

namespace dozer::maptile {
namespace {

constexpr std::uint8_t kMagic[4] = {'D', 'Z', 'M', 'T'};
constexpr double kZMax = 2e6;                 // [m] |z| accepted by the encoder
constexpr std::int64_t kZMaxMm = 2'000'000'000;
constexpr std::int64_t kResidualMax = std::int64_t{1} << 40;
constexpr std::size_t kMaxVarintBytes = 10;

__attribute__((format(printf, 1, 2))) std::string format(const char* fmt, ...) {
  char buf[160];
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, args);
  va_end(args);
  return buf;
}

Result fail(Error e, std::string detail) { return Result{e, std::move(detail)}; }

std::uint64_t zigzag(std::int64_t v) {
  return (static_cast<std::uint64_t>(v) << 1) ^ static_cast<std::uint64_t>(v >> 63);
}
std::int64_t unzigzag(std::uint64_t u) {
  return static_cast<std::int64_t>(u >> 1) ^ -static_cast<std::int64_t>(u & 1U);
}

void put_varint(std::vector<std::uint8_t>& out, std::uint64_t v) {
  while (v >= 0x80U) {
    out.push_back(static_cast<std::uint8_t>(v | 0x80U));
    v >>= 7;
  }
  out.push_back(static_cast<std::uint8_t>(v));
}

// Reads one varint from [p, end); false when it runs off the end or exceeds 64 bits.
bool get_varint(const std::uint8_t*& p, const std::uint8_t* end, std::uint64_t& v) {
  v = 0;
  for (unsigned shift = 0; shift < 64; shift += 7) {
    if (p == end) return false;
    const std::uint8_t b = *p++;
    if (shift == 63 && b > 1U) return false;
    v |= static_cast<std::uint64_t>(b & 0x7FU) << shift;
    if ((b & 0x80U) == 0) return true;
  }
  return false;
}

void put_u16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
void put_u32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint16_t get_u16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
std::uint32_t get_u32(const std::uint8_t* p) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(p[i]) << (8 * i);
  return v;
}

// Planar prediction left + below − below-left, with the first row/column falling back to
// their one neighbour; clamped so that unobserved regions (which take their prediction) stay
// bounded whatever the input.
std::int64_t predict(const std::vector<std::int64_t>& q, std::size_t nx, std::size_t ix,
                     std::size_t iy) {
  const std::size_t i = iy * nx + ix;
  std::int64_t p = 0;
  if (ix > 0 && iy > 0) {
    p = q[i - 1] + q[i - nx] - q[i - nx - 1];
  } else if (ix > 0) {
    p = q[i - 1];
  } else if (iy > 0) {
    p = q[i - nx];
  }
  return std::clamp<std::int64_t>(p, -2 * kZMaxMm, 2 * kZMaxMm);
}

struct ZstdDeleter {
  void operator()(ZSTD_CCtx* c) const { ZSTD_freeCCtx(c); }
  void operator()(ZSTD_DCtx* d) const { ZSTD_freeDCtx(d); }
};

struct Scratch {
  std::vector<std::int64_t> q;
  std::vector<std::uint8_t> body;
  std::unique_ptr<ZSTD_CCtx, ZstdDeleter> cctx{ZSTD_createCCtx()};
  std::unique_ptr<ZSTD_DCtx, ZstdDeleter> dctx{ZSTD_createDCtx()};
};
Scratch& scratch() {
  thread_local Scratch s;
  return s;
}

}  // namespace

void TileLayers::resize(std::uint16_t nx, std::uint16_t ny) {
  cells_x = nx;
  cells_y = ny;
  z.assign(cells(), std::numeric_limits<float>::quiet_NaN());
  variance.assign(cells(), 0.0F);
  age.assign(cells(), 0.0F);
}

std::string_view to_string(Error e) {
  switch (e) {
    case Error::kNone: return "ok";
    case Error::kBadChecksum: return "bad checksum";
    case Error::kWrongSize: return "wrong size";
    case Error::kBadHeader: return "bad header";
    case Error::kBadVersion: return "bad version";
    case Error::kCellCountMismatch: return "cells count mismatch";
    case Error::kTruncatedFrame: return "truncated or corrupt zstd frame";
    case Error::kValueOutOfRange: return "value out of range";
    case Error::kBadInput: return "bad input";
  }
  return "?";
}

std::uint32_t variance_code(double variance) {
  const double v = std::clamp(variance, kVarMin, kVarMax);
  return static_cast<std::uint32_t>(std::lround(kVarCodesPerOctave * std::log2(v / kVarMin)));
}
double variance_from_code(std::uint32_t code) {
  return kVarMin * std::exp2(static_cast<double>(code) / kVarCodesPerOctave);
}
std::uint32_t variance_code_max() { return variance_code(kVarMax); }
std::uint32_t age_code(double age) {
  const double c = std::round(std::max(age, 0.0) / kAgeStep);
  return c >= kAgeCodeMax ? kAgeCodeMax : static_cast<std::uint32_t>(c);
}
double age_from_code(std::uint32_t code) { return kAgeStep * static_cast<double>(code); }

Result encode(const TileLayers& tile, std::vector<std::uint8_t>& data, std::uint32_t& checksum,
              int zstd_level) {
  const std::size_t n = tile.cells();
  const std::size_t nx = tile.cells_x;
  if (n == 0 || n > kMaxCells) {
    return fail(Error::kBadInput, format("%ux%u cells", tile.cells_x, tile.cells_y));
  }
  if (tile.z.size() != n || tile.variance.size() != n || tile.age.size() != n) {
    return fail(Error::kBadInput, format("layers of %zu/%zu/%zu values for %zu cells",
                                         tile.z.size(), tile.variance.size(), tile.age.size(), n));
  }
  // Base elevation and validation.
  double z_min = std::numeric_limits<double>::infinity();
  std::uint32_t observed = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const float z = tile.z[i];
    if (std::isnan(z)) continue;
    if (!(std::fabs(static_cast<double>(z)) <= kZMax)) return fail(Error::kBadInput, format("cell %zu: z = %g", i, double{z}));
    if (!(tile.variance[i] >= 0.0F) || !(tile.age[i] >= 0.0F)) {
      return fail(Error::kBadInput, format("cell %zu: variance %g, age %g", i,
                                           double{tile.variance[i]}, double{tile.age[i]}));
    }
    z_min = std::min(z_min, static_cast<double>(z));
    ++observed;
  }
  const std::int64_t base_mm = observed ? std::llround(z_min * 1000.0) : 0;

  Scratch& s = scratch();
  s.q.assign(n, 0);
  std::vector<std::uint8_t>& body = s.body;
  body.clear();
  const std::size_t mask_bytes = (n + 7) / 8;
  body.resize(mask_bytes, 0);
  body.reserve(mask_bytes + 3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isnan(tile.z[i])) body[i / 8] = static_cast<std::uint8_t>(body[i / 8] | (1U << (i % 8)));
  }
  for (std::size_t iy = 0, i = 0; iy < tile.cells_y; ++iy) {
    for (std::size_t ix = 0; ix < nx; ++ix, ++i) {
      const std::int64_t pred = predict(s.q, nx, ix, iy);
      if (std::isnan(tile.z[i])) {
        s.q[i] = pred;
        continue;
      }
      s.q[i] = std::llround(static_cast<double>(tile.z[i]) * 1000.0) - base_mm;
      put_varint(body, zigzag(s.q[i] - pred));
    }
  }
  std::int64_t prev = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (std::isnan(tile.z[i])) continue;
    const auto c = static_cast<std::int64_t>(variance_code(tile.variance[i]));
    put_varint(body, zigzag(c - prev));
    prev = c;
  }
  prev = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (std::isnan(tile.z[i])) continue;
    const auto c = static_cast<std::int64_t>(age_code(tile.age[i]));
    put_varint(body, zigzag(c - prev));
    prev = c;
  }

  data.resize(kHeaderBytes + ZSTD_compressBound(body.size()));
  std::uint8_t* h = data.data();
  std::memcpy(h, kMagic, 4);
  h[4] = kVersion;
  h[5] = 0;
  put_u16(h + 6, tile.cells_x);
  put_u16(h + 8, tile.cells_y);
  put_u16(h + 10, 0);
  put_u32(h + 12, static_cast<std::uint32_t>(static_cast<std::int32_t>(base_mm)));
  put_u32(h + 16, observed);
  put_u32(h + 20, static_cast<std::uint32_t>(body.size()));
  const std::size_t z = ZSTD_compressCCtx(s.cctx.get(), data.data() + kHeaderBytes,
                                          data.size() - kHeaderBytes, body.data(), body.size(),
                                          zstd_level);
  if (ZSTD_isError(z)) return fail(Error::kBadInput, std::string("zstd: ") + ZSTD_getErrorName(z));
  data.resize(kHeaderBytes + z);
  checksum = crc32c(data);
  return {};
}

Result decode(std::span<const std::uint8_t> data, std::uint32_t checksum, TileLayers& out,
              std::uint16_t expected_x, std::uint16_t expected_y) {
  if (data.size() < kHeaderBytes) {
    return fail(Error::kWrongSize, format("%zu bytes, header needs %zu", data.size(), kHeaderBytes));
  }
  const std::uint32_t crc = crc32c(data);
  if (crc != checksum) return fail(Error::kBadChecksum, format("crc32c 0x%08x, expected 0x%08x", crc, checksum));
  const std::uint8_t* h = data.data();
  if (std::memcmp(h, kMagic, 4) != 0) return fail(Error::kBadHeader, "magic is not DZMT");
  if (h[4] != kVersion) return fail(Error::kBadVersion, format("version %u, decoder knows %u", h[4], kVersion));
  if (h[5] != 0 || get_u16(h + 10) != 0) return fail(Error::kBadHeader, "flags/reserved not zero");
  const std::uint16_t cx = get_u16(h + 6);
  const std::uint16_t cy = get_u16(h + 8);
  const std::size_t n = static_cast<std::size_t>(cx) * cy;
  if (n == 0 || n > kMaxCells) return fail(Error::kBadHeader, format("%ux%u cells", cx, cy));
  if ((expected_x != 0 && cx != expected_x) || (expected_y != 0 && cy != expected_y)) {
    return fail(Error::kWrongSize, format("%ux%u cells, expected %ux%u", cx, cy, expected_x, expected_y));
  }
  const auto base_mm = static_cast<std::int64_t>(static_cast<std::int32_t>(get_u32(h + 12)));
  const std::uint32_t observed = get_u32(h + 16);
  const std::uint32_t raw_size = get_u32(h + 20);
  const std::size_t mask_bytes = (n + 7) / 8;
  if (observed > n) return fail(Error::kCellCountMismatch, format("%u observed of %zu cells", observed, n));
  const std::size_t min_body = mask_bytes + 3U * observed;
  const std::size_t max_body = mask_bytes + (kMaxVarintBytes + 2 * 3) * static_cast<std::size_t>(observed);
  if (raw_size < min_body || raw_size > max_body) {
    return fail(Error::kCellCountMismatch,
                format("body of %u bytes for %u observed cells (%zu..%zu)", raw_size, observed, min_body, max_body));
  }
  const std::span<const std::uint8_t> frame = data.subspan(kHeaderBytes);
  const std::size_t frame_size = ZSTD_findFrameCompressedSize(frame.data(), frame.size());
  if (ZSTD_isError(frame_size)) {
    return fail(Error::kTruncatedFrame, std::string("zstd: ") + ZSTD_getErrorName(frame_size));
  }
  if (frame_size != frame.size()) {
    return fail(Error::kTruncatedFrame, format("%zu bytes after the zstd frame", frame.size() - frame_size));
  }
  const unsigned long long content = ZSTD_getFrameContentSize(frame.data(), frame.size());
  if (content != raw_size) return fail(Error::kTruncatedFrame, format("frame holds %llu bytes, header says %u", content, raw_size));

  Scratch& s = scratch();
  s.body.resize(raw_size);
  const std::size_t got = ZSTD_decompressDCtx(s.dctx.get(), s.body.data(), s.body.size(), frame.data(), frame.size());
  if (ZSTD_isError(got)) return fail(Error::kTruncatedFrame, std::string("zstd: ") + ZSTD_getErrorName(got));
  if (got != raw_size) return fail(Error::kTruncatedFrame, format("frame gave %zu bytes, header says %u", got, raw_size));

  const std::uint8_t* p = s.body.data();
  const std::uint8_t* const end = p + s.body.size();
  const std::uint8_t* const mask = p;
  auto is_observed = [&](std::size_t i) { return ((mask[i / 8] >> (i % 8)) & 1U) != 0; };
  std::size_t count = 0;
  for (std::size_t b = 0; b < mask_bytes; ++b) count += static_cast<std::size_t>(std::popcount(mask[b]));
  if (n % 8 != 0 && (mask[mask_bytes - 1] >> (n % 8)) != 0) {
    return fail(Error::kCellCountMismatch, "presence bits set past the last cell");
  }
  if (count != observed) return fail(Error::kCellCountMismatch, format("%zu cells marked observed, header says %u", count, observed));
  p += mask_bytes;

  out.resize(cx, cy);
  s.q.assign(n, 0);
  const std::size_t nx = cx;
  for (std::size_t iy = 0, i = 0; iy < cy; ++iy) {
    for (std::size_t ix = 0; ix < nx; ++ix, ++i) {
      const std::int64_t pred = predict(s.q, nx, ix, iy);
      if (!is_observed(i)) {
        s.q[i] = pred;
        continue;
      }
      std::uint64_t u = 0;
      if (!get_varint(p, end, u)) return fail(Error::kCellCountMismatch, format("body ends in the elevation of cell %zu", i));
      const std::int64_t r = unzigzag(u);
      if (r > kResidualMax || r < -kResidualMax) return fail(Error::kValueOutOfRange, format("cell %zu: elevation residual %lld", i, static_cast<long long>(r)));
      s.q[i] = pred + r;
      const std::int64_t mm = base_mm + s.q[i];
      if (mm > kZMaxMm || mm < -kZMaxMm) return fail(Error::kValueOutOfRange, format("cell %zu: elevation %lld mm", i, static_cast<long long>(mm)));
      out.z[i] = static_cast<float>(static_cast<double>(mm) * 1e-3);
    }
  }
  const auto var_max = static_cast<std::int64_t>(variance_code_max());
  for (int layer = 0; layer < 2; ++layer) {
    std::int64_t prev = 0;
    const std::int64_t max = layer == 0 ? var_max : std::int64_t{kAgeCodeMax};
    for (std::size_t i = 0; i < n; ++i) {
      if (!is_observed(i)) continue;
      std::uint64_t u = 0;
      if (!get_varint(p, end, u)) return fail(Error::kCellCountMismatch, format("body ends in layer %d of cell %zu", layer + 1, i));
      const std::int64_t d = unzigzag(u);
      if (d > max || d < -max) return fail(Error::kValueOutOfRange, format("cell %zu: code step %lld", i, static_cast<long long>(d)));
      const std::int64_t c = prev + d;
      if (c < 0 || c > max) return fail(Error::kValueOutOfRange, format("cell %zu: %s code %lld outside [0, %lld]", i, layer == 0 ? "variance" : "age", static_cast<long long>(c), static_cast<long long>(max)));
      prev = c;
      if (layer == 0) {
        out.variance[i] = static_cast<float>(variance_from_code(static_cast<std::uint32_t>(c)));
      } else {
        out.age[i] = static_cast<float>(age_from_code(static_cast<std::uint32_t>(c)));
      }
    }
  }
  if (p != end) return fail(Error::kCellCountMismatch, format("%zu bytes left after the last cell", static_cast<std::size_t>(end - p)));
  return {};
}

}  // namespace dozer::maptile
