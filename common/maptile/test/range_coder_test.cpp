#include "dozer/maptile/range_coder.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace dozer::maptile::rc {
namespace {

struct Sym {
  unsigned ctx;
  unsigned bit;
  bool direct;
};

// Bits from 8 contexts of different skew, some direct bits between them.
std::vector<Sym> random_symbols(std::mt19937& rng, std::size_t n) {
  const double p1[8] = {0.5, 0.02, 0.98, 0.3, 0.001, 0.75, 0.1, 0.9};
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Sym> s(n);
  for (auto& x : s) {
    x.ctx = static_cast<unsigned>(rng() % 8);
    x.direct = rng() % 7 == 0;
    x.bit = u(rng) < (x.direct ? 0.5 : p1[x.ctx]) ? 1U : 0U;
  }
  return s;
}

std::vector<std::uint8_t> encode_all(const std::vector<Sym>& s) {
  std::vector<std::uint8_t> out;
  Encoder enc(out);
  Bit ctx[8];
  for (const Sym& x : s) {
    if (x.direct) {
      enc.encode_direct(x.bit);
    } else {
      enc.encode(ctx[x.ctx], x.bit);
    }
  }
  enc.flush();
  return out;
}

TEST(RangeCoder, RoundTripsAndEndsExactly) {
  std::mt19937 rng(42);
  for (std::size_t n : {0UL, 1UL, 7UL, 1000UL, 100000UL}) {
    const auto s = random_symbols(rng, n);
    const auto bytes = encode_all(s);
    Decoder dec(bytes);
    Bit ctx[8];
    for (std::size_t i = 0; i < s.size(); ++i) {
      const unsigned b = s[i].direct ? dec.decode_direct() : dec.decode(ctx[s[i].ctx]);
      ASSERT_EQ(b, s[i].bit) << "symbol " << i << " of " << n;
    }
    EXPECT_TRUE(dec.finished()) << n << " symbols, " << dec.left() << " bytes left, overrun " << dec.overrun();
  }
}

TEST(RangeCoder, CompressesToNearTheEntropy) {
  // 200 000 bits with P(1) = 0.05: entropy 0.2864 bits/bit → 7160 bytes. The estimate keeps
  // adapting at 1/(kBitCountLimit + 2) per bit, whose noise costs ≈ 1–2.5 % here; the coder
  // itself adds a few bytes only.
  std::mt19937 rng(1);
  std::bernoulli_distribution b(0.05);
  std::vector<std::uint8_t> out;
  Encoder enc(out);
  Bit ctx;
  std::vector<unsigned> bits(200000);
  for (auto& x : bits) {
    x = b(rng) ? 1U : 0U;
    enc.encode(ctx, x);
  }
  enc.flush();
  const double h = -(0.05 * std::log2(0.05) + 0.95 * std::log2(0.95));
  const double ideal = h * 200000.0 / 8.0;
  EXPECT_LT(static_cast<double>(out.size()), ideal * 1.04) << out.size() << " bytes, entropy " << ideal;
  EXPECT_GT(static_cast<double>(out.size()), ideal * 0.97);
  Decoder dec(out);
  Bit dctx;
  for (std::size_t i = 0; i < bits.size(); ++i) ASSERT_EQ(dec.decode(dctx), bits[i]) << i;
  EXPECT_TRUE(dec.finished());
}

TEST(RangeCoder, CarriesPropagateThroughRunsOfFF) {
  // Long runs of very likely bits then an unlikely one drive low towards 2^32 and force carries
  // through pending 0xFF bytes; the round trip must still hold.
  std::vector<Sym> s;
  std::mt19937 rng(9);
  for (int rep = 0; rep < 200; ++rep) {
    for (int k = 0; k < 300; ++k) s.push_back({4, 1, false});  // P(1) learns → high, cheap
    s.push_back({4, 0, false});
    for (int k = 0; k < static_cast<int>(rng() % 40); ++k) s.push_back({0, static_cast<unsigned>(rng() & 1U), true});
  }
  const auto bytes = encode_all(s);
  Decoder dec(bytes);
  Bit ctx[8];
  for (std::size_t i = 0; i < s.size(); ++i) {
    ASSERT_EQ(s[i].direct ? dec.decode_direct() : dec.decode(ctx[s[i].ctx]), s[i].bit) << i;
  }
  EXPECT_TRUE(dec.finished());
}

TEST(RangeCoder, MultiBitDirectValues) {
  std::vector<std::uint8_t> out;
  Encoder enc(out);
  enc.encode_direct(0x2AF5ULL, 14);
  enc.encode_direct(0ULL, 0);
  enc.encode_direct(0x1FFFFFFFFULL, 33);
  enc.flush();
  Decoder dec(out);
  EXPECT_EQ(dec.decode_direct(14), 0x2AF5ULL);
  EXPECT_EQ(dec.decode_direct(0), 0ULL);
  EXPECT_EQ(dec.decode_direct(33), 0x1FFFFFFFFULL);
  EXPECT_TRUE(dec.finished());
}

TEST(RangeCoder, TruncatedOrPaddedStreamsAreNotFinished) {
  std::mt19937 rng(3);
  const auto s = random_symbols(rng, 5000);
  const auto bytes = encode_all(s);
  auto decode_all = [&](const std::vector<std::uint8_t>& b) {
    Decoder dec(b);
    Bit ctx[8];
    for (const Sym& x : s) (void)(x.direct ? dec.decode_direct() : dec.decode(ctx[x.ctx]));
    return dec.finished();
  };
  EXPECT_TRUE(decode_all(bytes));
  auto shorter = bytes;
  shorter.pop_back();
  EXPECT_FALSE(decode_all(shorter));
  auto longer = bytes;
  longer.push_back(0);
  EXPECT_FALSE(decode_all(longer));
  auto bad_first = bytes;
  bad_first[0] = 1;  // the encoder's first byte is always 0
  EXPECT_FALSE(decode_all(bad_first));
  // An empty input decodes (to zeros) without reading out of bounds, and is not finished.
  Decoder dec(std::span<const std::uint8_t>{});
  Bit c;
  for (int k = 0; k < 1000; ++k) (void)dec.decode(c);
  EXPECT_FALSE(dec.finished());
  EXPECT_GT(dec.overrun(), 0U);
}

TEST(RangeCoder, ProbabilityAdaptsByCountThenStaysBounded) {
  Bit b;
  b.update(0);  // n = 0: rate 1/2 → p0 = 0.5 + 0.5/2 = 0.75
  EXPECT_EQ(b.p0, 49152);
  EXPECT_EQ(b.n, 1);
  // A long run pushes p0 as far as the step (65536 − p0)/(limit + 2) stays ≥ 1, never past the bound.
  for (int k = 0; k < 10000; ++k) b.update(0);
  EXPECT_GT(b.p0, kProbOne - 2 * (kBitCountLimit + 2));
  EXPECT_LE(b.p0, kProbOne - kProbMin);
  EXPECT_EQ(b.n, kBitCountLimit);
  for (int k = 0; k < 10000; ++k) b.update(1);
  EXPECT_EQ(b.p0, kProbMin);
}

}  // namespace
}  // namespace dozer::maptile::rc
