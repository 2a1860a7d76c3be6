// Tile codec version 3: context-modelled adaptive binary range coding (codec.hpp has the
// format, docs/mapping.md §Tile codec the measurements behind each choice).
//
// One template, run_cells<Side>(), holds the whole model — contexts, predictors, binarization —
// and is instantiated once for encoding and once for decoding, so the two cannot drift apart:
// Side::bit(ctx, v) codes v (encoder) or returns the decoded bit (decoder, v ignored).
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include "codec_internal.hpp"
#include "dozer/maptile/range_coder.hpp"

namespace dozer::maptile::internal {
namespace {

// Causal taps of the linear predictors, (dx, dy) from the cell; y grows with the row index.
constexpr int kTaps = 12;
struct Tap {
  int dx, dy;
};
constexpr Tap kTapXY[kTaps] = {{-1, 0},  {0, -1}, {-1, -1}, {1, -1}, {-2, 0},  {0, -2},
                               {-2, -1}, {2, -1}, {-1, -2}, {1, -2}, {0, -3}, {-3, 0}};
constexpr int kPadLeft = 3;   // WWW
constexpr int kPadRight = 2;  // SEE
constexpr int kPadBelow = 3;  // SSS
constexpr int kWeightBits = 6;  // weights in 1/64
using Weights = std::array<std::int8_t, kTaps>;

// Presets (id ≥ 1) the encoder may choose instead of its least-squares weights (id 0).
//   z:   1 plane-exact W + (SE − SW)/2, 2 row below (SW + 2S + SE)/4, 3 planar W + S − SW
//   var: 1 mean of W, S, SW, SE
constexpr Weights kZPresets[3] = {{64, 0, -32, 32, 0, 0, 0, 0, 0, 0, 0, 0},
                                  {0, 32, 16, 16, 0, 0, 0, 0, 0, 0, 0, 0},
                                  {64, 64, -64, 0, 0, 0, 0, 0, 0, 0, 0, 0}};
constexpr Weights kVarPresets[1] = {{16, 16, 16, 16, 0, 0, 0, 0, 0, 0, 0, 0}};

constexpr unsigned kClassMax = 40;  // Exp-Golomb classes: magnitudes < 2^41
constexpr std::int64_t kZQMax = 2 * kZMaxMm;  // [mm] above base: z ∈ ±2·10⁶ m

// A layer with padding (3 columns left, 2 right, 3 rows below) so that every tap of every cell
// reads defined memory. Padding: before row y, its left pad takes the row below's first value
// (0 for row 0); after row y, its right pad takes its last value; after row 0, the pads below
// become copies of row 0 (so rows 1–2 see row 0 where they reach below the tile).
class Grid {
 public:
  void reset(std::size_t nx, std::size_t ny) {
    nx_ = nx;
    stride_ = static_cast<std::ptrdiff_t>(nx) + kPadLeft + kPadRight;
    v_.assign(static_cast<std::size_t>(stride_) * (ny + kPadBelow), 0);
  }
  std::int64_t* row(std::size_t y) {
    return v_.data() + (static_cast<std::ptrdiff_t>(y) + kPadBelow) * stride_ + kPadLeft;
  }
  std::ptrdiff_t stride() const { return stride_; }
  void begin_row(std::size_t y) {
    std::int64_t* r = row(y);
    const std::int64_t fill = y > 0 ? row(y - 1)[0] : 0;
    for (int k = 1; k <= kPadLeft; ++k) r[-k] = fill;
  }
  void end_row(std::size_t y) {
    std::int64_t* r = row(y);
    const auto last = static_cast<std::ptrdiff_t>(nx_) - 1;
    for (int k = 1; k <= kPadRight; ++k) r[last + k] = r[last];
    if (y != 0) return;
    for (int k = 1; k <= kPadLeft; ++k) r[-k] = r[0];
    for (int b = 1; b <= kPadBelow; ++b) std::memcpy(r - kPadLeft - b * stride_, r - kPadLeft, sizeof(std::int64_t) * static_cast<std::size_t>(stride_));
  }

 private:
  std::size_t nx_ = 0;
  std::ptrdiff_t stride_ = 0;
  std::vector<std::int64_t> v_;
};

// The presence bitmap with 2 cells of zeros (unobserved) around it, for the contexts.
class Mask {
 public:
  void reset(std::size_t nx, std::size_t ny) {
    stride_ = static_cast<std::ptrdiff_t>(nx) + 4;
    v_.assign(static_cast<std::size_t>(stride_) * (ny + 4), 0);
  }
  std::uint8_t* at(std::size_t x, std::size_t y) {
    return v_.data() + (static_cast<std::ptrdiff_t>(y) + 2) * stride_ + 2 + static_cast<std::ptrdiff_t>(x);
  }
  std::ptrdiff_t stride() const { return stride_; }

 private:
  std::ptrdiff_t stride_ = 0;
  std::vector<std::uint8_t> v_;
};

struct Offsets {
  std::ptrdiff_t off[kTaps];
  explicit Offsets(std::ptrdiff_t stride) {
    for (int k = 0; k < kTaps; ++k) off[k] = kTapXY[k].dx + kTapXY[k].dy * stride;
  }
};

// Linear prediction at `c` (a pointer into a Grid row), rows ≥ 1; row 0 uses W alone.
[[gnu::always_inline]] inline std::int64_t predict_linear(const std::int64_t* c, std::size_t y, const Offsets& o,
                                                          const Weights& w, std::int64_t hi) {
  if (y == 0) return c[-1];
  std::int64_t s = 0;
  for (int k = 0; k < kTaps; ++k) s += std::int64_t{w[static_cast<std::size_t>(k)]} * c[o.off[k]];
  return std::clamp<std::int64_t>((s + (1 << (kWeightBits - 1))) >> kWeightBits, 0, hi);
}

// Median of W, S, SW, SE, WW (the age predictor); row 0: W.
[[gnu::always_inline]] inline std::int64_t predict_median(const std::int64_t* c, std::size_t y, std::ptrdiff_t stride) {
  if (y == 0) return c[-1];
  const std::int64_t a = c[-1], b = c[-stride], d0 = c[-stride - 1], d1 = c[-stride + 1], e = c[-2];
  const std::int64_t f = std::max(std::min(a, b), std::min(d0, d1));
  const std::int64_t g = std::min(std::max(a, b), std::max(d0, d1));
  return std::max(std::min(e, f), std::min(std::max(e, f), g));
}

// Contexts of one signed residual (the zero flag's contexts live with the caller).
struct SignedModel {
  rc::Bit sign;
  rc::Bit cls[kClassMax];
  rc::Bit top[kClassMax + 1];
};

constexpr int kAgeZeroCtx = 12;  // observed 8-neighbours (3 buckets) × W, S age residual ≠ 0
constexpr int kVarCtx = 4;       // |age residual|: 0, 1, 2–3, ≥ 4
constexpr int kZCtx = 4;         // Σ |elevation residual| of W, S, SW, SE, WW: ≤ 32, ≤ 128, ≤ 512, more [mm]

struct Model {
  rc::Bit weight_zero;
  SignedModel weight;
  rc::Bit presence[256];
  rc::Bit age_zero[kAgeZeroCtx];
  SignedModel age;
  rc::Bit var_zero[kVarCtx];
  SignedModel var[kVarCtx];
  rc::Bit z_zero[kZCtx];
  SignedModel z[kZCtx];
};

constexpr int kStreamBitmap = 0, kStreamZ = 1, kStreamVar = 2, kStreamAge = 3, kStreamHeader = 4;

class EncodeSide {
 public:
  static constexpr bool kEncoding = true;
  EncodeSide(std::vector<std::uint8_t>& out, EncodeStats* stats) : enc_(out), stats_(stats) {}
  unsigned bit(rc::Bit& b, unsigned v) {
    if (stats_ != nullptr && stream_ == kStreamHeader) {
      stats_->header_coded -= std::log2(v != 0 ? 1.0 - static_cast<double>(b.p0) / rc::kProbOne : static_cast<double>(b.p0) / rc::kProbOne) / 8.0;
    } else if (stats_ != nullptr) {
      const double p0 = static_cast<double>(b.p0) / rc::kProbOne;
      stats_->compressed[stream_] -= std::log2(v != 0 ? 1.0 - p0 : p0) / 8.0;
      ++stats_->raw[stream_];
    }
    enc_.encode(b, v);
    return v;
  }
  unsigned direct(unsigned v) {
    if (stats_ != nullptr && stream_ == kStreamHeader) {
      stats_->header_coded += 1.0 / 8.0;
    } else if (stats_ != nullptr) {
      stats_->compressed[stream_] += 1.0 / 8.0;
      ++stats_->raw[stream_];
    }
    enc_.encode_direct(v);
    return v;
  }
  void stream(int k) { stream_ = k; }
  void flush() { enc_.flush(); }

 private:
  rc::Encoder enc_;
  EncodeStats* stats_;
  int stream_ = 0;
};

class DecodeSide {
 public:
  static constexpr bool kEncoding = false;
  explicit DecodeSide(std::span<const std::uint8_t> in) : dec_(in) {}
  unsigned bit(rc::Bit& b, unsigned) { return dec_.decode(b); }
  unsigned direct(unsigned) { return dec_.decode_direct(); }
  void stream(int) {}
  const rc::Decoder& decoder() const { return dec_; }

 private:
  rc::Decoder dec_;
};

// Zero flag, sign, Exp-Golomb class of |r| in unary (bounded by kClassMax), the class's top
// mantissa bit in its context, the remaining mantissa bits direct. `r` is read by the encoder
// only; the decoder's result is the residual.
template <class Side>
[[gnu::always_inline]] inline std::int64_t code_signed(Side& c, rc::Bit& zero, SignedModel& m, std::int64_t r) {
  if (c.bit(zero, r == 0 ? 1U : 0U) != 0) return 0;
  const bool neg = c.bit(m.sign, r < 0 ? 1U : 0U) != 0;
  const std::uint64_t mag = r < 0 ? static_cast<std::uint64_t>(-r) : static_cast<std::uint64_t>(r);
  const unsigned k_enc = mag != 0 ? static_cast<unsigned>(std::bit_width(mag)) - 1U : 0U;
  unsigned k = 0;
  while (k < kClassMax && c.bit(m.cls[k], k < k_enc ? 1U : 0U) != 0) ++k;
  std::uint64_t u = 1;
  for (unsigned j = k; j-- > 0;) {
    const auto want = static_cast<unsigned>((mag >> j) & 1U);
    const unsigned b = j + 1 == k ? c.bit(m.top[k], want) : c.direct(want);
    u = (u << 1) | b;
  }
  return neg ? -static_cast<std::int64_t>(u) : static_cast<std::int64_t>(u);
}

struct Header {
  std::size_t nx = 0, ny = 0, n = 0;
  std::uint32_t observed = 0;
  std::int64_t base_mm = 0;
  std::int64_t age_base = 0;
  unsigned cpo = 16;
  Weights wz{}, wv{};
  unsigned age_flat = 0;  // 1: age predicted as the tile's base (residual = code above base)
};

struct Work {
  Model model;
  Grid gz, gv, ga, rz, fa;  // values (z, variance, age), |z residual|, age residual ≠ 0
  Mask seen;
  std::vector<std::int64_t> age_res;  // encoder: age residual per cell
};
Work& work() {
  thread_local Work w;
  return w;
}

int bucket3(int n8) { return n8 <= 2 ? 0 : n8 <= 5 ? 1 : 2; }
int age_bucket(std::int64_t r) {
  const std::int64_t a = r < 0 ? -r : r;
  return a == 0 ? 0 : a == 1 ? 1 : a <= 3 ? 2 : 3;
}
int z_activity(std::int64_t s) { return s <= 32 ? 0 : s <= 128 ? 1 : s <= 512 ? 2 : 3; }

// The whole model, shared by encoder and decoder. Encoder: `q` holds the values, `out` is
// null. Decoder: `q` is null, `out` receives the layers. Returns a failure only when decoding.
template <class Side>
Result run_cells(Side& c, Header& h, const Quantized* q, TileLayers* out) {
  Work& w = work();
  Model& m = w.model;
  m = Model{};
  const std::size_t nx = h.nx, ny = h.ny;
  // The age predictor (median or flat), then the weights: 12 for elevation, 12 for variance,
  // signed, in 1/64.
  c.stream(kStreamHeader);
  h.age_flat = c.direct(h.age_flat);
  for (Weights* wt : {&h.wz, &h.wv}) {
    for (std::int8_t& wk : *wt) {
      const std::int64_t v = code_signed(c, m.weight_zero, m.weight, wk);
      if constexpr (!Side::kEncoding) {
        if (v < -128 || v > 127) return fail(Error::kValueOutOfRange, format("predictor weight %lld outside int8", static_cast<long long>(v)));
      }
      wk = static_cast<std::int8_t>(v);
    }
  }
  // Pass 1: presence bitmap; contexts from the 8 causal neighbours (outside = unobserved).
  c.stream(kStreamBitmap);
  w.seen.reset(nx, ny);
  const std::ptrdiff_t ms = w.seen.stride();
  std::size_t count = 0;
  for (std::size_t y = 0, i = 0; y < ny; ++y) {
    std::uint8_t* o = w.seen.at(0, y);
    for (std::size_t x = 0; x < nx; ++x, ++i, ++o) {
      const unsigned ctx = o[-1] | o[-ms] << 1 | o[-ms - 1] << 2 | o[-ms + 1] << 3 | o[-2] << 4 | o[-2 * ms] << 5 |
                           o[-ms - 2] << 6 | o[-ms + 2] << 7;
      *o = static_cast<std::uint8_t>(c.bit(m.presence[ctx], Side::kEncoding ? q->seen[i] : 0U));
      count += *o;
    }
    if constexpr (!Side::kEncoding) {
      // A valid stream is never read past its end (the decoder's look-ahead ends with it).
      if (c.decoder().overrun() != 0) return fail(Error::kTruncatedFrame, format("range-coded stream ends in row %zu of the presence bitmap", y));
    }
  }
  if constexpr (!Side::kEncoding) {
    if (count != h.observed) return fail(Error::kCellCountMismatch, format("%zu cells marked observed, header says %u", count, h.observed));
  }
  // Pass 2: age, variance, elevation of each observed cell.
  w.gz.reset(nx, ny);
  w.gv.reset(nx, ny);
  w.ga.reset(nx, ny);
  w.rz.reset(nx, ny);
  w.fa.reset(nx, ny);
  const std::ptrdiff_t st = w.gz.stride();
  const Offsets off(st);
  const auto var_max = static_cast<std::int64_t>(variance_code_max(h.cpo));
  const std::int64_t age_max = std::int64_t{kAgeCodeMax} - h.age_base;
  const std::vector<float>* var_table = nullptr;
  if constexpr (!Side::kEncoding) var_table = &variance_table(h.cpo);
  for (std::size_t y = 0, i = 0; y < ny; ++y) {
    w.gz.begin_row(y);
    w.gv.begin_row(y);
    w.ga.begin_row(y);
    std::int64_t* z = w.gz.row(y);
    std::int64_t* v = w.gv.row(y);
    std::int64_t* a = w.ga.row(y);
    std::int64_t* rz = w.rz.row(y);
    std::int64_t* fa = w.fa.row(y);
    const std::uint8_t* o = w.seen.at(0, y);
    for (std::size_t x = 0; x < nx; ++x, ++i, ++o) {
      const std::int64_t pz = predict_linear(z + x, y, off, h.wz, kZQMax);
      const std::int64_t pv = predict_linear(v + x, y, off, h.wv, var_max);
      const std::int64_t pa = h.age_flat != 0 ? 0 : predict_median(a + x, y, st);
      if (*o == 0) {
        z[x] = pz;
        v[x] = pv;
        a[x] = pa;
        continue;
      }
      const auto xi = static_cast<std::ptrdiff_t>(x);
      const int n8 = o[-ms - 1] + o[-ms] + o[-ms + 1] + o[-1] + o[1] + o[ms - 1] + o[ms] + o[ms + 1];
      // Age.
      c.stream(kStreamAge);
      const int actx = bucket3(n8) * 4 + static_cast<int>(fa[xi - 1] + 2 * fa[xi - st]);
      const std::int64_t ra = code_signed(c, m.age_zero[actx], m.age, Side::kEncoding ? q->age[i] - pa : 0);
      const std::int64_t av = pa + ra;
      if constexpr (!Side::kEncoding) {
        if (av < 0 || av > age_max) return fail(Error::kValueOutOfRange, format("cell %zu: age code %lld outside [0, %lld] above base %lld", i, static_cast<long long>(av), static_cast<long long>(age_max), static_cast<long long>(h.age_base)));
        out->age[i] = static_cast<float>(age_from_code(static_cast<std::uint32_t>(av + h.age_base)));
      }
      a[x] = av;
      fa[x] = ra != 0 ? 1 : 0;
      // Variance.
      c.stream(kStreamVar);
      const int vctx = age_bucket(ra);
      const std::int64_t rv = code_signed(c, m.var_zero[vctx], m.var[vctx], Side::kEncoding ? q->var[i] - pv : 0);
      const std::int64_t vv = pv + rv;
      if constexpr (!Side::kEncoding) {
        if (vv < 0 || vv > var_max) return fail(Error::kValueOutOfRange, format("cell %zu: variance code %lld outside [0, %lld]", i, static_cast<long long>(vv), static_cast<long long>(var_max)));
        out->variance[i] = (*var_table)[static_cast<std::size_t>(vv)];
      }
      v[x] = ra != 0 ? pv : vv;  // an off-age cell does not steer its neighbours' predictions
      // Elevation.
      c.stream(kStreamZ);
      const std::int64_t act = rz[xi - 1] + rz[xi - st] + rz[xi - st - 1] + rz[xi - st + 1] + rz[xi - 2];
      const int zctx = z_activity(act);
      const std::int64_t r = code_signed(c, m.z_zero[zctx], m.z[zctx], Side::kEncoding ? q->z[i] - pz : 0);
      const std::int64_t zv = pz + r;
      if constexpr (!Side::kEncoding) {
        const std::int64_t mm = h.base_mm + zv;
        if (zv < 0 || zv > kZQMax || mm > kZMaxMm || mm < -kZMaxMm) return fail(Error::kValueOutOfRange, format("cell %zu: elevation %lld mm (%lld above base)", i, static_cast<long long>(mm), static_cast<long long>(zv)));
        out->z[i] = static_cast<float>(static_cast<double>(mm) * 1e-3);
      }
      z[x] = zv;
      rz[x] = r < 0 ? -r : r;
    }
    w.gz.end_row(y);
    w.gv.end_row(y);
    w.ga.end_row(y);
    if constexpr (!Side::kEncoding) {
      // A truncated or corrupt stream runs past its end; stop instead of decoding zeros.
      if (c.decoder().overrun() != 0) return fail(Error::kTruncatedFrame, format("range-coded stream ends in row %zu of %zu", y, ny));
    }
  }
  return {};
}

// --- Encoder: choice of the predictor weights ---------------------------------------------

// Cost estimate of a residual stream [bits]: its zero-order entropy over residuals clamped to
// ±kHistHalf, plus an Exp-Golomb length for the part beyond.
constexpr int kHistHalf = 255;
class CostEstimate {
 public:
  void add(std::int64_t r) {
    const std::int64_t c = std::clamp<std::int64_t>(r, -kHistHalf, kHistHalf);
    ++hist_[static_cast<std::size_t>(c + kHistHalf)];
    ++n_;
    if (c != r) {
      const std::uint64_t u = static_cast<std::uint64_t>(r < 0 ? -r : r);
      extra_ += 2.0 * static_cast<double>(std::bit_width(u));
    }
  }
  double bits() const {
    double h = extra_;
    for (std::uint32_t c : hist_) {
      if (c != 0) h += static_cast<double>(c) * std::log2(static_cast<double>(n_) / static_cast<double>(c));
    }
    return h;
  }

 private:
  std::array<std::uint32_t, 2 * kHistHalf + 1> hist_{};
  std::uint64_t n_ = 0;
  double extra_ = 0.0;
};

// Age residuals of the observed cells as the coder will see them (median predictor).
void age_residuals(const Quantized& q, bool flat, Grid& g, std::vector<std::int64_t>& res) {
  g.reset(q.nx, q.ny);
  res.assign(q.n, 0);
  const std::ptrdiff_t st = g.stride();
  for (std::size_t y = 0, i = 0; y < q.ny; ++y) {
    g.begin_row(y);
    std::int64_t* a = g.row(y);
    for (std::size_t x = 0; x < q.nx; ++x, ++i) {
      const std::int64_t p = flat ? 0 : predict_median(a + x, y, st);
      a[x] = q.seen[i] ? q.age[i] : p;
      if (q.seen[i]) res[i] = q.age[i] - p;
    }
    g.end_row(y);
  }
}

// Proxy cost of coding `val` with weights `w` along the coder's path (fill-ins included).
// `hold` marks cells that enter the grid with their prediction although observed.
double pass_cost(const Quantized& q, const std::vector<std::int64_t>& val, const std::vector<std::int64_t>* hold,
                        const Weights& w, std::int64_t hi, Grid& g) {
  g.reset(q.nx, q.ny);
  const Offsets off(g.stride());
  CostEstimate cost[2];  // held cells apart (the coder codes them in other contexts)
  for (std::size_t y = 0, i = 0; y < q.ny; ++y) {
    g.begin_row(y);
    std::int64_t* r = g.row(y);
    for (std::size_t x = 0; x < q.nx; ++x, ++i) {
      const std::int64_t p = predict_linear(r + x, y, off, w, hi);
      if (!q.seen[i]) {
        r[x] = p;
        continue;
      }
      cost[hold != nullptr && (*hold)[i] != 0 ? 1 : 0].add(val[i] - p);
      r[x] = hold != nullptr && (*hold)[i] != 0 ? p : val[i];
    }
    g.end_row(y);
  }
  return cost[0].bits() + cost[1].bits();
}

// Least-squares weights over the cells whose 12 taps all lie in the tile and are observed (and,
// with `hold`, are not held), constrained to sum to 1 (exactly 64 after rounding, so that a
// flat layer is predicted exactly at any level): t − f₀ = Σₖ₌₁ wₖ (fₖ − f₀), w₀ = 1 − Σ wₖ.
// False when fewer than 4·kTaps such cells exist or the weights do not fit int8.
bool fit_weights(const Quantized& q, const std::vector<std::int64_t>& val, const std::vector<std::int64_t>* hold, Weights& w) {
  constexpr int K = kTaps - 1;
  double A[K][K] = {};
  double b[K] = {};
  std::size_t rows = 0;
  for (std::size_t y = kPadBelow; y < q.ny; ++y) {
    for (std::size_t x = kPadLeft; x + kPadRight < q.nx; ++x) {
      const std::size_t i = y * q.nx + x;
      if (!q.seen[i] || (hold != nullptr && (*hold)[i] != 0)) continue;
      double f[kTaps];
      bool ok = true;
      for (int k = 0; k < kTaps && ok; ++k) {
        const std::size_t j = static_cast<std::size_t>(static_cast<std::ptrdiff_t>(i) + kTapXY[k].dx + kTapXY[k].dy * static_cast<std::ptrdiff_t>(q.nx));
        ok = q.seen[j] != 0 && (hold == nullptr || (*hold)[j] == 0);
        f[k] = static_cast<double>(val[j]);
      }
      if (!ok) continue;
      const double t = static_cast<double>(val[i]) - f[0];
      double d[K];
      for (int k = 0; k < K; ++k) d[k] = f[k + 1] - f[0];
      for (int r = 0; r < K; ++r) {
        b[r] += d[r] * t;
        for (int s = r; s < K; ++s) A[r][s] += d[r] * d[s];  // upper triangle; mirrored below
      }
      ++rows;
    }
  }
  if (rows < 4 * kTaps) return false;
  for (int r = 0; r < K; ++r) {
    for (int s = 0; s < r; ++s) A[r][s] = A[s][r];
    A[r][r] += 1e-6 * A[r][r] + 1e-9;
  }
  // Gauss–Jordan with partial pivoting (encoder only; the result is rounded to int8).
  for (int col = 0; col < K; ++col) {
    int piv = col;
    for (int r = col + 1; r < K; ++r) {
      if (std::fabs(A[r][col]) > std::fabs(A[piv][col])) piv = r;
    }
    if (!(std::fabs(A[piv][col]) > 0.0)) return false;
    for (int s = 0; s < K; ++s) std::swap(A[col][s], A[piv][s]);
    std::swap(b[col], b[piv]);
    for (int r = 0; r < K; ++r) {
      if (r == col) continue;
      const double f = A[r][col] / A[col][col];
      for (int s = 0; s < K; ++s) A[r][s] -= f * A[col][s];
      b[r] -= f * b[col];
    }
  }
  long sum = 0;
  for (int k = 1; k < kTaps; ++k) {
    const double wk = b[k - 1] / A[k - 1][k - 1] * (1 << kWeightBits);
    if (!std::isfinite(wk) || std::fabs(wk) > 127.0) return false;
    const long wi = std::lround(wk);
    w[static_cast<std::size_t>(k)] = static_cast<std::int8_t>(wi);
    sum += wi;
  }
  const long w0 = (1L << kWeightBits) - sum;
  if (w0 < -128 || w0 > 127) return false;
  w[0] = static_cast<std::int8_t>(w0);
  return true;
}

// The cheapest of the least-squares weights and the presets; `id` 0 = least squares.
template <std::size_t P>
Weights choose(const Quantized& q, const std::vector<std::int64_t>& val, const std::vector<std::int64_t>* hold,
               const Weights (&presets)[P], std::int64_t hi, Grid& g, std::uint8_t& id) {
  Weights best = presets[0];
  id = 1;
  double best_cost = pass_cost(q, val, hold, best, hi, g);
  for (std::size_t k = 1; k < P; ++k) {
    const double c = pass_cost(q, val, hold, presets[k], hi, g);
    if (c < best_cost) {
      best_cost = c;
      best = presets[k];
      id = static_cast<std::uint8_t>(k + 1);
    }
  }
  Weights ls{};
  const bool fitted = fit_weights(q, val, hold, ls);
  if (fitted) {
    const double c = pass_cost(q, val, hold, ls, hi, g);
    if (c < best_cost) {
      best = ls;
      id = 0;
    }
  }
  return best;
}

}  // namespace

Result encode_v3(const Quantized& q, std::vector<std::uint8_t>& data, EncodeStats* stats) {
  Work& w = work();
  Header h;
  h.nx = q.nx;
  h.ny = q.ny;
  h.n = q.n;
  h.observed = q.observed;
  h.base_mm = q.base_mm;
  h.age_base = q.age_base;
  h.cpo = q.var_codes_per_octave;
  std::uint8_t z_id = 1, v_id = 1;
  if (q.observed > 0) {
    // Age: median or flat, whichever has the smaller estimate (residuals zero vs not, and
    // their values).
    double age_cost[2];
    for (int flat = 0; flat < 2; ++flat) {
      age_residuals(q, flat != 0, w.ga, w.age_res);
      CostEstimate e;
      for (std::size_t i = 0; i < q.n; ++i) {
        if (q.seen[i]) e.add(w.age_res[i]);
      }
      age_cost[flat] = e.bits();
    }
    h.age_flat = age_cost[1] < age_cost[0] ? 1U : 0U;
    age_residuals(q, h.age_flat != 0, w.ga, w.age_res);
    h.wz = choose(q, q.z, nullptr, kZPresets, kZQMax, w.gz, z_id);
    h.wv = choose(q, q.var, &w.age_res, kVarPresets, static_cast<std::int64_t>(variance_code_max(h.cpo)), w.gv, v_id);
  } else {
    h.wz = kZPresets[0];
    h.wv = kVarPresets[0];
  }
  data.assign(kHeaderBytes, 0);
  std::uint8_t* p = data.data();
  std::memcpy(p, kMagic, 4);
  p[4] = 3;
  p[5] = static_cast<std::uint8_t>(h.cpo);
  put_u16(p + 6, static_cast<std::uint16_t>(q.nx));
  put_u16(p + 8, static_cast<std::uint16_t>(q.ny));
  put_u16(p + 10, static_cast<std::uint16_t>(q.age_base));
  put_u32(p + 12, static_cast<std::uint32_t>(static_cast<std::int32_t>(q.base_mm)));
  put_u32(p + 16, q.observed);
  put_u32(p + 20, 0);
  EncodeSide side(data, stats);
  (void)run_cells(side, h, &q, nullptr);
  side.flush();
  if (stats != nullptr) {
    stats->header = kHeaderBytes;
    stats->z_predictor = z_id;
    stats->var_predictor = v_id;
    stats->age_predictor = static_cast<std::uint8_t>(h.age_flat);
  }
  return {};
}

Result decode_v3(std::span<const std::uint8_t> data, TileLayers& out, std::uint16_t expected_x,
                 std::uint16_t expected_y) {
  const std::uint8_t* p = data.data();
  Header h;
  h.cpo = p[5];
  if (h.cpo != 8 && h.cpo != 16) return fail(Error::kBadHeader, format("%u variance codes per octave, decoder knows 8 and 16", h.cpo));
  const std::uint16_t cx = get_u16(p + 6);
  const std::uint16_t cy = get_u16(p + 8);
  h.nx = cx;
  h.ny = cy;
  h.n = h.nx * h.ny;
  if (h.n == 0 || h.n > kMaxCells) return fail(Error::kBadHeader, format("%ux%u cells", cx, cy));
  if ((expected_x != 0 && cx != expected_x) || (expected_y != 0 && cy != expected_y)) {
    return fail(Error::kWrongSize, format("%ux%u cells, expected %ux%u", cx, cy, expected_x, expected_y));
  }
  h.age_base = get_u16(p + 10);
  h.base_mm = static_cast<std::int64_t>(static_cast<std::int32_t>(get_u32(p + 12)));
  h.observed = get_u32(p + 16);
  if (get_u32(p + 20) != 0) return fail(Error::kBadHeader, format("reserved word 0x%08x, must be 0", get_u32(p + 20)));
  if (h.observed > h.n) return fail(Error::kCellCountMismatch, format("%u observed of %zu cells", h.observed, h.n));
  out.resize(cx, cy);
  DecodeSide side(data.subspan(kHeaderBytes));
  if (Result r = run_cells(side, h, nullptr, &out); !r) return r;
  const rc::Decoder& d = side.decoder();
  if (!d.ok() && d.overrun() == 0) return fail(Error::kTruncatedFrame, "range-coded stream does not start with 0");
  if (d.overrun() != 0) return fail(Error::kTruncatedFrame, format("range-coded stream %zu bytes short", d.overrun()));
  if (d.left() != 0) return fail(Error::kTruncatedFrame, format("%zu bytes after the range-coded stream", d.left()));
  return {};
}

}  // namespace dozer::maptile::internal
