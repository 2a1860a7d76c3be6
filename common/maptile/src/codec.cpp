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

#include "codec_internal.hpp"
#include "dozer/maptile/crc32c.hpp"

namespace dozer::maptile {
namespace {

using internal::fail;
using internal::format;
using internal::get_u16;
using internal::get_u32;
using internal::kMagic;
using internal::kZMaxMm;
using internal::put_u16;
using internal::put_u32;
constexpr std::int64_t kResidualMax = std::int64_t{1} << 40;
constexpr std::size_t kMaxVarintBytes = 10;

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

// Version 1 elevation predictor: planar left + below − below-left, the first row/column falling
// back to their one neighbour; clamped so that unobserved regions (which take their prediction)
// stay bounded whatever the input.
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

// Version 2 elevation predictors, chosen per tile (header flags). Interior cells:
//   kPlaneExact  W + (SE − SW)/2           exact on any plane, noise gain 1.5 (planar: 3)
//   kRowBelow    (SW + 2·S + SE)/4          exact on planes sloping along x only, gain 0.375
//   kRowLeft     (W + WW)/2                 exact on planes sloping along y only, gain 0.5
// Edges fall back to the planar predictor / the one neighbour there is. Clamped like v1.
constexpr std::uint8_t kZPredictors = 3;
[[gnu::always_inline]] inline std::int64_t predict_z2(const std::vector<std::int64_t>& q, std::size_t nx, std::size_t ix,
                        std::size_t iy, std::uint8_t kind) {
  const std::size_t i = iy * nx + ix;
  std::int64_t p = 0;
  if (kind == 0 && ix > 0 && iy > 0 && ix + 1 < nx) {
    p = q[i - 1] + (q[i - nx + 1] - q[i - nx - 1]) / 2;
  } else if (kind == 1 && ix > 0 && iy > 0 && ix + 1 < nx) {
    p = (q[i - nx - 1] + 2 * q[i - nx] + q[i - nx + 1] + 2) >> 2;
  } else if (kind == 2 && ix > 1) {
    p = (q[i - 1] + q[i - 2] + 1) >> 1;
  } else if (ix > 0 && iy > 0) {
    p = q[i - 1] + q[i - nx] - q[i - nx - 1];
  } else if (ix > 0) {
    p = q[i - 1];
  } else if (iy > 0) {
    p = q[i - nx];
  }
  return std::clamp<std::int64_t>(p, -2 * kZMaxMm, 2 * kZMaxMm);
}

// Version 2 predictor of the variance and age codes: the median of W, S, SW, SE and WW in the
// interior, else W, else S, else 0. A median of in-range codes stays in range.
[[gnu::always_inline]] inline std::int64_t predict_code(const std::vector<std::int64_t>& c, std::size_t nx, std::size_t ix,
                          std::size_t iy) {
  const std::size_t i = iy * nx + ix;
  if (ix > 1 && iy > 0 && ix + 1 < nx) {
    // median5(a..e) = median3(e, max(min(a,b), min(c,d)), min(max(a,b), max(c,d)))
    const std::int64_t a = c[i - 1], b = c[i - nx], d0 = c[i - nx - 1], d1 = c[i - nx + 1];
    const std::int64_t f = std::max(std::min(a, b), std::min(d0, d1));
    const std::int64_t g = std::min(std::max(a, b), std::max(d0, d1));
    const std::int64_t e = c[i - 2];
    return std::max(std::min(e, f), std::min(std::max(e, f), g));
  }
  if (ix > 0) return c[i - 1];
  if (iy > 0) return c[i - nx];
  return 0;
}

// Cost estimate of one residual as a varint-ish bit count (for choosing the predictor).
unsigned cost_bits(std::int64_t r) {
  return static_cast<unsigned>(std::bit_width(zigzag(r)));
}

struct ZstdDeleter {
  void operator()(ZSTD_CCtx* c) const { ZSTD_freeCCtx(c); }
  void operator()(ZSTD_DCtx* d) const { ZSTD_freeDCtx(d); }
};

struct Scratch {
  internal::Quantized quantized;
  std::vector<std::int64_t> q;
  std::vector<std::int64_t> c, vc, ac;  // encoder: codes of the observed cells
  std::vector<std::uint8_t> zs, vs, as;  // v2 streams before concatenation
  std::vector<std::uint8_t> body;
  std::unique_ptr<ZSTD_CCtx, ZstdDeleter> cctx{ZSTD_createCCtx()};
  std::unique_ptr<ZSTD_DCtx, ZstdDeleter> dctx{ZSTD_createDCtx()};
};
Scratch& scratch() {
  thread_local Scratch s;
  return s;
}

}  // namespace

// variance_from_code() as float for every code (decode looks it up instead of calling exp2).
const std::vector<float>& internal::variance_table(unsigned codes_per_octave) {
  auto make = [](unsigned k) {
    std::vector<float> t(variance_code_max(k) + 1U);
    for (std::size_t c = 0; c < t.size(); ++c) t[c] = static_cast<float>(variance_from_code(static_cast<std::uint32_t>(c), k));
    return t;
  };
  static const std::vector<float> t8 = make(8);
  static const std::vector<float> t16 = make(16);
  return codes_per_octave == 8 ? t8 : t16;
}

Result internal::quantize(const TileLayers& tile, unsigned var_codes_per_octave, Quantized& q) {
  const std::size_t n = tile.cells();
  if (n == 0 || n > kMaxCells) {
    return fail(Error::kBadInput, format("%ux%u cells", tile.cells_x, tile.cells_y));
  }
  if (tile.z.size() != n || tile.variance.size() != n || tile.age.size() != n) {
    return fail(Error::kBadInput, format("layers of %zu/%zu/%zu values for %zu cells",
                                         tile.z.size(), tile.variance.size(), tile.age.size(), n));
  }
  if (var_codes_per_octave != 8 && var_codes_per_octave != 16) {
    return fail(Error::kBadInput, format("%u variance codes per octave, supported 8 and 16", var_codes_per_octave));
  }
  double z_min = std::numeric_limits<double>::infinity();
  std::uint32_t observed = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const float z = tile.z[i];
    if (std::isnan(z)) continue;
    if (!(std::fabs(static_cast<double>(z)) <= internal::kZMax)) return fail(Error::kBadInput, format("cell %zu: z = %g", i, static_cast<double>(z)));
    if (!(tile.variance[i] >= 0.0F) || !(tile.age[i] >= 0.0F)) {
      return fail(Error::kBadInput, format("cell %zu: variance %g, age %g", i,
                                           static_cast<double>(tile.variance[i]), static_cast<double>(tile.age[i])));
    }
    z_min = std::min(z_min, static_cast<double>(z));
    ++observed;
  }
  q.nx = tile.cells_x;
  q.ny = tile.cells_y;
  q.n = n;
  q.observed = observed;
  q.var_codes_per_octave = var_codes_per_octave;
  q.base_mm = observed ? std::llround(z_min * 1000.0) : 0;
  q.seen.assign(n, 0);
  q.z.assign(n, 0);
  q.var.assign(n, 0);
  q.age.assign(n, 0);
  std::int64_t age_base = kAgeCodeMax;
  for (std::size_t i = 0; i < n; ++i) {
    if (std::isnan(tile.z[i])) continue;
    q.seen[i] = 1;
    q.z[i] = std::llround(static_cast<double>(tile.z[i]) * 1000.0) - q.base_mm;
    q.var[i] = static_cast<std::int64_t>(variance_code(static_cast<double>(tile.variance[i]), var_codes_per_octave));
    q.age[i] = static_cast<std::int64_t>(age_code(static_cast<double>(tile.age[i])));
    age_base = std::min(age_base, q.age[i]);
  }
  q.age_base = observed ? age_base : 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (q.seen[i]) q.age[i] -= q.age_base;
  }
  return {};
}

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
    case Error::kTruncatedFrame: return "truncated or corrupt frame";
    case Error::kValueOutOfRange: return "value out of range";
    case Error::kBadInput: return "bad input";
  }
  return "?";
}

std::uint32_t variance_code(double variance, unsigned codes_per_octave) {
  const double v = std::clamp(variance, kVarMin, kVarMax);
  return static_cast<std::uint32_t>(std::lround(static_cast<double>(codes_per_octave) * std::log2(v / kVarMin)));
}
double variance_from_code(std::uint32_t code, unsigned codes_per_octave) {
  return kVarMin * std::exp2(static_cast<double>(code) / static_cast<double>(codes_per_octave));
}
std::uint32_t variance_code_max(unsigned codes_per_octave) { return variance_code(kVarMax, codes_per_octave); }
std::uint32_t age_code(double age) {
  const double c = std::round(std::max(age, 0.0) / kAgeStep);
  return c >= kAgeCodeMax ? kAgeCodeMax : static_cast<std::uint32_t>(c);
}
double age_from_code(std::uint32_t code) { return kAgeStep * static_cast<double>(code); }

Result encode(const TileLayers& tile, std::vector<std::uint8_t>& data, std::uint32_t& checksum,
              int zstd_level, EncodeStats* stats) {
  (void)zstd_level;  // version 3 has no zstd stage
  return encode(tile, data, checksum, EncodeOptions{}, stats);
}

Result encode(const TileLayers& tile, std::vector<std::uint8_t>& data, std::uint32_t& checksum,
              const EncodeOptions& options, EncodeStats* stats) {
  if (options.version != 2 && options.version != 3) {
    return fail(Error::kBadInput, format("version %u, encoder writes 2 and 3", options.version));
  }
  if (options.version == 2 && options.var_codes_per_octave != 16) {
    return fail(Error::kBadInput, format("version 2 has 16 variance codes per octave, not %u", options.var_codes_per_octave));
  }
  Scratch& s = scratch();
  internal::Quantized& qt = s.quantized;
  if (Result r = internal::quantize(tile, options.var_codes_per_octave, qt); !r) return r;
  if (stats != nullptr) *stats = EncodeStats{};
  if (options.version == 3) {
    Result r = internal::encode_v3(qt, data, stats);
    if (!r) return r;
    checksum = crc32c(data);
    return {};
  }
  const int zstd_level = options.zstd_level;
  const std::size_t n = qt.n;
  const std::size_t nx = qt.nx;
  const std::int64_t base_mm = qt.base_mm;
  const std::int64_t age_base = qt.age_base;
  const std::uint32_t observed = qt.observed;
  // The codes of the observed cells: elevation [mm] above base, variance, age (v2 encodes the
  // age codes above age_base, as quantize() gives them).
  s.c = qt.z;
  s.vc = qt.var;
  s.ac = qt.age;
  const std::size_t ny = tile.cells_y;
  // Stream 1: the presence bitmap.
  std::vector<std::uint8_t>& body = s.body;
  const std::size_t mask_bytes = (n + 7) / 8;
  body.assign(mask_bytes, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isnan(tile.z[i])) body[i / 8] = static_cast<std::uint8_t>(body[i / 8] | (1U << (i % 8)));
  }
  // Stream 2: elevation residuals [mm] against the predictor that costs least on this tile.
  s.q.assign(n, 0);
  // Choose the predictor on the interior cells whose neighbours were all observed (one pass,
  // no fill-in), which is where the three differ.
  std::uint64_t cost[kZPredictors] = {};
  const std::uint8_t* const mask = body.data();
  auto seen = [mask](std::size_t i) { return ((mask[i / 8] >> (i % 8)) & 1U) != 0; };
  for (std::size_t iy = 1; iy < ny; ++iy) {
    for (std::size_t ix = 2; ix + 1 < nx; ++ix) {
      const std::size_t i = iy * nx + ix;
      if (!seen(i) || !seen(i - 1) || !seen(i - 2) || !seen(i - nx) || !seen(i - nx - 1) || !seen(i - nx + 1)) continue;
      const std::int64_t* c = s.c.data();
      cost[0] += cost_bits(c[i] - (c[i - 1] + (c[i - nx + 1] - c[i - nx - 1]) / 2));
      cost[1] += cost_bits(c[i] - ((c[i - nx - 1] + 2 * c[i - nx] + c[i - nx + 1] + 2) >> 2));
      cost[2] += cost_bits(c[i] - ((c[i - 1] + c[i - 2] + 1) >> 1));
    }
  }
  std::uint8_t kind = 0;
  for (std::uint8_t k = 1; k < kZPredictors; ++k) {
    if (cost[k] < cost[kind]) kind = k;
  }
  // Streams 2–4 in one scan. The code arrays hold the observed cells' codes; an unobserved
  // cell gets its prediction written in, so that the predictors are defined everywhere.
  // Stream 3: variance codes against the median of their neighbours. Stream 4: age codes −
  // age_base against the same median, as (run of zero residuals, non-zero residual) pairs and
  // a final run, so a scan band of one age costs a few bytes.
  s.zs.clear();
  s.vs.clear();
  s.as.clear();
  std::uint64_t run = 0;
  for (std::size_t iy = 0, i = 0; iy < ny; ++iy) {
    for (std::size_t ix = 0; ix < nx; ++ix, ++i) {
      const std::int64_t pz = predict_z2(s.c, nx, ix, iy, kind);
      const std::int64_t pv = predict_code(s.vc, nx, ix, iy);
      const std::int64_t pa = predict_code(s.ac, nx, ix, iy);
      if (!seen(i)) {
        s.c[i] = pz;
        s.vc[i] = pv;
        s.ac[i] = pa;
        continue;
      }
      put_varint(s.zs, zigzag(s.c[i] - pz));
      put_varint(s.vs, zigzag(s.vc[i] - pv));
      const std::int64_t r = s.ac[i] - pa;
      if (r == 0) {
        ++run;
        continue;
      }
      put_varint(s.as, run);
      put_varint(s.as, zigzag(r > 0 ? r - 1 : r));
      run = 0;
    }
  }
  put_varint(s.as, run);

  const std::size_t raw_size = body.size() + s.zs.size() + s.vs.size() + s.as.size();
  data.resize(kHeaderBytes + ZSTD_compressBound(raw_size) + 64);
  std::uint8_t* h = data.data();
  std::memcpy(h, kMagic, 4);
  h[4] = 2;
  h[5] = kind;
  put_u16(h + 6, tile.cells_x);
  put_u16(h + 8, tile.cells_y);
  put_u16(h + 10, static_cast<std::uint16_t>(age_base));
  put_u32(h + 12, static_cast<std::uint32_t>(static_cast<std::int32_t>(base_mm)));
  put_u32(h + 16, observed);
  put_u32(h + 20, static_cast<std::uint32_t>(raw_size));
  // One zstd frame; a flush after each stream ends the block, so every stream gets its own
  // entropy tables instead of sharing one over bytes of different statistics.
  ZSTD_CCtx* cctx = s.cctx.get();
  ZSTD_CCtx_reset(cctx, ZSTD_reset_session_only);
  ZSTD_CCtx_setParameter(cctx, ZSTD_c_compressionLevel, zstd_level);
  ZSTD_CCtx_setPledgedSrcSize(cctx, raw_size);
  ZSTD_outBuffer zout{data.data() + kHeaderBytes, data.size() - kHeaderBytes, 0};
  const std::vector<std::uint8_t>* parts[4] = {&body, &s.zs, &s.vs, &s.as};
  for (int k = 0; k < 4; ++k) {
    ZSTD_inBuffer zin{parts[k]->data(), parts[k]->size(), 0};
    const std::size_t before = zout.pos;
    const ZSTD_EndDirective mode = k == 3 ? ZSTD_e_end : ZSTD_e_flush;
    for (;;) {
      const std::size_t left = ZSTD_compressStream2(cctx, &zout, &zin, mode);
      if (ZSTD_isError(left)) return fail(Error::kBadInput, std::string("zstd: ") + ZSTD_getErrorName(left));
      if (left == 0) break;
      if (zout.pos == zout.size) return fail(Error::kBadInput, "zstd: output bound exceeded");
    }
    if (stats != nullptr) {
      stats->raw[k] = parts[k]->size();
      stats->compressed[k] = zout.pos - before;
    }
  }
  if (stats != nullptr) {
    stats->z_predictor = kind;
    stats->header = kHeaderBytes;
  }
  data.resize(kHeaderBytes + zout.pos);
  checksum = crc32c(data);
  return {};
}

namespace {

// What decode needs of a version 1 or 2 header (the wire layout: codec.hpp).
struct HeaderV12 {
  std::uint8_t version = 0;
  std::uint8_t kind = 0;      // v2 elevation predictor (0 in v1)
  std::int64_t age_base = 0;  // v2: age codes are stored above it (0 in v1)
  std::uint16_t cx = 0, cy = 0;
  std::size_t n = 0;           // cx·cy cells
  std::int64_t base_mm = 0;    // [mm] elevation of code 0
  std::uint32_t observed = 0;  // cells with data
  std::uint32_t raw_size = 0;  // body bytes inside the zstd frame
  std::size_t mask_bytes = 0;  // presence bitmap
};

// Reads and bounds-checks the header: predictor, cell counts, expected size, and a body size
// that the observed cells can fill (so a forged size cannot make the decoder allocate).
Result read_header_v12(std::span<const std::uint8_t> data,
                       std::uint16_t expected_x,
                       std::uint16_t expected_y,
                       HeaderV12& hd) {
  const std::uint8_t* h = data.data();
  hd.version = h[4];
  hd.kind = h[5];
  hd.age_base = get_u16(h + 10);
  if (hd.version == 1 && (hd.kind != 0 || hd.age_base != 0))
    return fail(Error::kBadHeader, "v1 flags/reserved not zero");
  if (hd.kind >= kZPredictors) {
    return fail(Error::kBadHeader,
                format("elevation predictor %u, decoder knows 0..%u", hd.kind, kZPredictors - 1U));
  }
  hd.cx = get_u16(h + 6);
  hd.cy = get_u16(h + 8);
  hd.n = static_cast<std::size_t>(hd.cx) * hd.cy;
  if (hd.n == 0 || hd.n > kMaxCells)
    return fail(Error::kBadHeader, format("%ux%u cells", hd.cx, hd.cy));
  if ((expected_x != 0 && hd.cx != expected_x) || (expected_y != 0 && hd.cy != expected_y)) {
    return fail(Error::kWrongSize,
                format("%ux%u cells, expected %ux%u", hd.cx, hd.cy, expected_x, expected_y));
  }
  hd.base_mm = static_cast<std::int64_t>(static_cast<std::int32_t>(get_u32(h + 12)));
  hd.observed = get_u32(h + 16);
  hd.raw_size = get_u32(h + 20);
  hd.mask_bytes = (hd.n + 7) / 8;
  if (hd.observed > hd.n)
    return fail(Error::kCellCountMismatch, format("%u observed of %zu cells", hd.observed, hd.n));
  // v1: three varints per observed cell; v2: two, plus the age stream's (run, residual) pairs
  // and its final run.
  const std::size_t observed = hd.observed;
  const std::size_t min_body =
      hd.version == 1 ? hd.mask_bytes + 3U * observed : hd.mask_bytes + 2U * observed + 1U;
  const std::size_t max_body =
      hd.version == 1 ? hd.mask_bytes + (kMaxVarintBytes + 2 * 3) * observed
                      : hd.mask_bytes + (2 * kMaxVarintBytes + 2 * 3) * observed + kMaxVarintBytes;
  if (hd.raw_size < min_body || hd.raw_size > max_body) {
    return fail(Error::kCellCountMismatch,
                format("body of %u bytes for %u observed cells (%zu..%zu)", hd.raw_size,
                       hd.observed, min_body, max_body));
  }
  return {};
}

// The body: exactly one zstd frame after the header, holding raw_size bytes, into `body`.
Result inflate_body(std::span<const std::uint8_t> data,
                    const HeaderV12& hd,
                    ZSTD_DCtx* dctx,
                    std::vector<std::uint8_t>& body) {
  const std::span<const std::uint8_t> frame = data.subspan(kHeaderBytes);
  const std::size_t frame_size = ZSTD_findFrameCompressedSize(frame.data(), frame.size());
  if (ZSTD_isError(frame_size)) {
    return fail(Error::kTruncatedFrame, std::string("zstd: ") + ZSTD_getErrorName(frame_size));
  }
  if (frame_size != frame.size()) {
    return fail(Error::kTruncatedFrame,
                format("%zu bytes after the zstd frame", frame.size() - frame_size));
  }
  const unsigned long long content = ZSTD_getFrameContentSize(frame.data(), frame.size());
  if (content != hd.raw_size) {
    return fail(Error::kTruncatedFrame,
                format("frame holds %llu bytes, header says %u", content, hd.raw_size));
  }
  body.resize(hd.raw_size);
  const std::size_t got =
      ZSTD_decompressDCtx(dctx, body.data(), body.size(), frame.data(), frame.size());
  if (ZSTD_isError(got))
    return fail(Error::kTruncatedFrame, std::string("zstd: ") + ZSTD_getErrorName(got));
  if (got != hd.raw_size)
    return fail(Error::kTruncatedFrame,
                format("frame gave %zu bytes, header says %u", got, hd.raw_size));
  return {};
}

// The presence bitmap agrees with the header: no bit past the last cell, `observed` bits set.
Result check_presence(const std::uint8_t* mask, const HeaderV12& hd) {
  std::size_t count = 0;
  for (std::size_t b = 0; b < hd.mask_bytes; ++b)
    count += static_cast<std::size_t>(std::popcount(mask[b]));
  if (hd.n % 8 != 0 && (mask[hd.mask_bytes - 1] >> (hd.n % 8)) != 0) {
    return fail(Error::kCellCountMismatch, "presence bits set past the last cell");
  }
  if (count != hd.observed) {
    return fail(Error::kCellCountMismatch,
                format("%zu cells marked observed, header says %u", count, hd.observed));
  }
  return {};
}

[[gnu::always_inline]] inline bool is_observed(const std::uint8_t* mask, std::size_t i) {
  return ((mask[i / 8] >> (i % 8)) & 1U) != 0;
}

// Version 2: the elevation, variance and age streams follow the bitmap back to back. Finds
// where the variance and age streams start (the end byte of every varint has its top bit
// clear), then decodes the three layers in one scan, each against its predictor; unobserved
// cells take their predictions, so that the predictors are defined everywhere.
Result decode_cells_v2(const HeaderV12& hd,
                       const std::uint8_t* p,
                       const std::uint8_t* end,
                       const std::uint8_t* mask,
                       Scratch& s,
                       TileLayers& out) {
  auto skip_varints = [end](const std::uint8_t* q, std::size_t varints) -> const std::uint8_t* {
    for (; varints > 0 && q != end; ++q) {
      if ((*q & 0x80U) == 0) --varints;
    }
    return varints == 0 ? q : nullptr;
  };
  const std::uint32_t observed = hd.observed;
  const std::uint8_t* pv = skip_varints(p, observed);
  const std::uint8_t* pa = pv == nullptr ? nullptr : skip_varints(pv, observed);
  if (pa == nullptr)
    return fail(Error::kCellCountMismatch,
                format("body ends before %u elevation and variance codes", observed));
  const std::uint8_t* const z_end = pv;
  const std::uint8_t* const v_end = pa;
  const std::size_t n = hd.n;
  const std::size_t nx = hd.cx;
  const std::uint8_t kind = hd.kind;
  const std::int64_t age_base = hd.age_base;
  const std::vector<float>& var_table = internal::variance_table(16);
  std::vector<std::int64_t>& qz = s.q;
  std::vector<std::int64_t>& qv = s.c;
  std::vector<std::int64_t>& qa = s.vc;
  qv.assign(n, 0);
  qa.assign(n, 0);
  const auto var_max = static_cast<std::int64_t>(variance_code_max());
  const std::int64_t age_max = std::int64_t{kAgeCodeMax} - age_base;
  std::uint64_t run = 0;
  if (!get_varint(pa, end, run))
    return fail(Error::kCellCountMismatch, "body ends before the age stream");
  for (std::size_t iy = 0, i = 0; iy < hd.cy; ++iy) {
    for (std::size_t ix = 0; ix < nx; ++ix, ++i) {
      const std::int64_t pz = predict_z2(qz, nx, ix, iy, kind);
      const std::int64_t pvar = predict_code(qv, nx, ix, iy);
      const std::int64_t page = predict_code(qa, nx, ix, iy);
      if (!is_observed(mask, i)) {
        qz[i] = pz;
        qv[i] = pvar;
        qa[i] = page;
        continue;
      }
      std::uint64_t u = 0;
      if (!get_varint(p, z_end, u))
        return fail(Error::kCellCountMismatch, format("body ends in the elevation of cell %zu", i));
      const std::int64_t r = unzigzag(u);
      if (r > kResidualMax || r < -kResidualMax)
        return fail(Error::kValueOutOfRange,
                    format("cell %zu: elevation residual %lld", i, static_cast<long long>(r)));
      qz[i] = pz + r;
      const std::int64_t mm = hd.base_mm + qz[i];
      if (mm > kZMaxMm || mm < -kZMaxMm)
        return fail(Error::kValueOutOfRange,
                    format("cell %zu: elevation %lld mm", i, static_cast<long long>(mm)));
      out.z[i] = static_cast<float>(static_cast<double>(mm) * 1e-3);

      if (!get_varint(pv, v_end, u))
        return fail(Error::kCellCountMismatch, format("body ends in the variance of cell %zu", i));
      const std::int64_t d = unzigzag(u);
      if (d > var_max || d < -var_max)
        return fail(Error::kValueOutOfRange,
                    format("cell %zu: variance code step %lld", i, static_cast<long long>(d)));
      const std::int64_t c = pvar + d;
      if (c < 0 || c > var_max)
        return fail(Error::kValueOutOfRange,
                    format("cell %zu: variance code %lld outside [0, %lld]", i,
                           static_cast<long long>(c), static_cast<long long>(var_max)));
      qv[i] = c;
      out.variance[i] = var_table[static_cast<std::size_t>(c)];

      std::int64_t ra = 0;
      if (run > 0) {
        --run;
      } else {
        if (!get_varint(pa, end, u))
          return fail(Error::kCellCountMismatch, format("body ends in the age of cell %zu", i));
        ra = unzigzag(u);
        if (ra > age_max || ra < -age_max)
          return fail(Error::kValueOutOfRange,
                      format("cell %zu: age code step %lld", i, static_cast<long long>(ra)));
        ra = ra >= 0 ? ra + 1 : ra;
        if (!get_varint(pa, end, run))
          return fail(Error::kCellCountMismatch,
                      format("body ends in the age run after cell %zu", i));
        if (run > observed)
          return fail(Error::kValueOutOfRange,
                      format("cell %zu: age run of %llu cells, %u observed", i,
                             static_cast<unsigned long long>(run), observed));
      }
      const std::int64_t ca = page + ra;
      if (ca < 0 || ca > age_max)
        return fail(Error::kValueOutOfRange,
                    format("cell %zu: age code %lld outside [0, %lld] above base %lld", i,
                           static_cast<long long>(ca), static_cast<long long>(age_max),
                           static_cast<long long>(age_base)));
      qa[i] = ca;
      out.age[i] = static_cast<float>(age_from_code(static_cast<std::uint32_t>(ca + age_base)));
    }
  }
  if (run != 0)
    return fail(Error::kCellCountMismatch, format("age runs cover %llu cells more than observed",
                                                  static_cast<unsigned long long>(run)));
  if (p != z_end || pv != v_end)
    return fail(Error::kCellCountMismatch, "elevation/variance streams not consumed exactly");
  if (pa != end)
    return fail(Error::kCellCountMismatch,
                format("%zu bytes left after the last cell", static_cast<std::size_t>(end - pa)));
  return {};
}

// Version 1 (stores written before v2): planar elevation predictor over the grid, then the
// variance and age codes of the observed cells as differences from the previous one.
Result decode_cells_v1(const HeaderV12& hd,
                       const std::uint8_t* p,
                       const std::uint8_t* end,
                       const std::uint8_t* mask,
                       Scratch& s,
                       TileLayers& out) {
  const std::size_t n = hd.n;
  const std::size_t nx = hd.cx;
  const std::vector<float>& var_table = internal::variance_table(16);
  for (std::size_t iy = 0, i = 0; iy < hd.cy; ++iy) {
    for (std::size_t ix = 0; ix < nx; ++ix, ++i) {
      const std::int64_t pred = predict(s.q, nx, ix, iy);
      if (!is_observed(mask, i)) {
        s.q[i] = pred;
        continue;
      }
      std::uint64_t u = 0;
      if (!get_varint(p, end, u))
        return fail(Error::kCellCountMismatch, format("body ends in the elevation of cell %zu", i));
      const std::int64_t r = unzigzag(u);
      if (r > kResidualMax || r < -kResidualMax)
        return fail(Error::kValueOutOfRange,
                    format("cell %zu: elevation residual %lld", i, static_cast<long long>(r)));
      s.q[i] = pred + r;
      const std::int64_t mm = hd.base_mm + s.q[i];
      if (mm > kZMaxMm || mm < -kZMaxMm)
        return fail(Error::kValueOutOfRange,
                    format("cell %zu: elevation %lld mm", i, static_cast<long long>(mm)));
      out.z[i] = static_cast<float>(static_cast<double>(mm) * 1e-3);
    }
  }
  const auto var_max = static_cast<std::int64_t>(variance_code_max());
  for (int layer = 0; layer < 2; ++layer) {
    std::int64_t prev = 0;
    const std::int64_t max = layer == 0 ? var_max : std::int64_t{kAgeCodeMax};
    for (std::size_t i = 0; i < n; ++i) {
      if (!is_observed(mask, i)) continue;
      std::uint64_t u = 0;
      if (!get_varint(p, end, u))
        return fail(Error::kCellCountMismatch,
                    format("body ends in layer %d of cell %zu", layer + 1, i));
      const std::int64_t d = unzigzag(u);
      if (d > max || d < -max)
        return fail(Error::kValueOutOfRange,
                    format("cell %zu: code step %lld", i, static_cast<long long>(d)));
      const std::int64_t c = prev + d;
      if (c < 0 || c > max)
        return fail(
            Error::kValueOutOfRange,
            format("cell %zu: %s code %lld outside [0, %lld]", i, layer == 0 ? "variance" : "age",
                   static_cast<long long>(c), static_cast<long long>(max)));
      prev = c;
      if (layer == 0) {
        out.variance[i] = var_table[static_cast<std::size_t>(c)];
      } else {
        out.age[i] = static_cast<float>(age_from_code(static_cast<std::uint32_t>(c)));
      }
    }
  }
  if (p != end)
    return fail(Error::kCellCountMismatch,
                format("%zu bytes left after the last cell", static_cast<std::size_t>(end - p)));
  return {};
}

}  // namespace

Result decode(std::span<const std::uint8_t> data,
              std::uint32_t checksum,
              TileLayers& out,
              std::uint16_t expected_x,
              std::uint16_t expected_y) {
  if (data.size() < kHeaderBytes) {
    return fail(Error::kWrongSize,
                format("%zu bytes, header needs %zu", data.size(), kHeaderBytes));
  }
  const std::uint32_t crc = crc32c(data);
  if (crc != checksum)
    return fail(Error::kBadChecksum, format("crc32c 0x%08x, expected 0x%08x", crc, checksum));
  const std::uint8_t* h = data.data();
  if (std::memcmp(h, kMagic, 4) != 0) return fail(Error::kBadHeader, "magic is not DZMT");
  const std::uint8_t version = h[4];
  if (version != 1 && version != 2 && version != 3) {
    return fail(Error::kBadVersion, format("version %u, decoder knows 1, 2 and 3", version));
  }
  if (version == 3) return internal::decode_v3(data, out, expected_x, expected_y);

  HeaderV12 hd;
  if (Result r = read_header_v12(data, expected_x, expected_y, hd); !r) return r;
  Scratch& s = scratch();
  if (Result r = inflate_body(data, hd, s.dctx.get(), s.body); !r) return r;
  const std::uint8_t* const mask = s.body.data();
  if (Result r = check_presence(mask, hd); !r) return r;
  const std::uint8_t* const cells = mask + hd.mask_bytes;
  const std::uint8_t* const end = s.body.data() + s.body.size();
  out.resize(hd.cx, hd.cy);
  s.q.assign(hd.n, 0);
  return version == 2 ? decode_cells_v2(hd, cells, end, mask, s, out)
                      : decode_cells_v1(hd, cells, end, mask, s, out);
}

}  // namespace dozer::maptile
