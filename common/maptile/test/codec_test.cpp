#include "dozer/maptile/codec.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "dozer/maptile/crc32c.hpp"

namespace dozer::maptile {
namespace {

TileLayers random_tile(std::mt19937& rng, std::uint16_t nx, std::uint16_t ny, double p_observed) {
  TileLayers t;
  t.resize(nx, ny);
  std::uniform_real_distribution<double> z(-50.0, 150.0);
  std::uniform_real_distribution<double> lv(-9.0, 5.9);  // log10 variance
  std::uniform_real_distribution<double> age(0.0, 7000.0);
  std::bernoulli_distribution obs(p_observed);
  for (std::size_t i = 0; i < t.cells(); ++i) {
    if (!obs(rng)) continue;
    t.z[i] = static_cast<float>(z(rng));
    t.variance[i] = static_cast<float>(std::pow(10.0, lv(rng)));
    t.age[i] = static_cast<float>(age(rng));
  }
  return t;
}

// Terrain like the `undulating` scenario: gentle gradients and bumps, a fused map's noise.
TileLayers terrain_tile(std::mt19937& rng) {
  TileLayers t;
  t.resize(64, 64);
  std::normal_distribution<double> noise(0.0, 0.003);
  for (int iy = 0; iy < 64; ++iy) {
    for (int ix = 0; ix < 64; ++ix) {
      const std::size_t i = static_cast<std::size_t>(iy * 64 + ix);
      const double x = 0.2 * ix;
      const double y = 0.2 * iy;
      if (ix > 50 && iy > 40) continue;  // a corner not yet seen
      t.z[i] = static_cast<float>(12.0 + 0.04 * x + 0.05 * std::exp(-std::pow((x - 6.0) / 1.2, 2)) +
                                  0.01 * std::sin(0.7 * y) + noise(rng));
      t.variance[i] = static_cast<float>(1e-5 * (1.0 + 0.05 * ix));
      t.age[i] = static_cast<float>(0.05 * (63 - ix));
    }
  }
  return t;
}

void expect_round_trip(const TileLayers& in, const TileLayers& out) {
  ASSERT_EQ(out.cells_x, in.cells_x);
  ASSERT_EQ(out.cells_y, in.cells_y);
  for (std::size_t i = 0; i < in.cells(); ++i) {
    if (std::isnan(in.z[i])) {
      EXPECT_TRUE(std::isnan(out.z[i])) << i;
      continue;
    }
    // 0.5 mm quantization plus float32 rounding of values up to 150 m (~8 µm)
    EXPECT_NEAR(out.z[i], in.z[i], 0.5e-3 + 2e-5) << i;
    const double v = std::clamp(double{in.variance[i]}, kVarMin, kVarMax);
    EXPECT_NEAR(double{out.variance[i]} / v, 1.0, 0.022) << i;
    EXPECT_NEAR(out.age[i], std::min(double{in.age[i]}, 6553.5), 0.05 + 1e-3) << i;
  }
}

TEST(TileCodec, RandomTilesRoundTripWithinQuantization) {
  std::mt19937 rng(7);
  for (double p : {0.0, 0.1, 0.5, 1.0}) {
    const TileLayers in = random_tile(rng, 64, 64, p);
    std::vector<std::uint8_t> data;
    std::uint32_t crc = 0;
    ASSERT_TRUE(encode(in, data, crc)) << p;
    TileLayers out;
    const Result r = decode(data, crc, out, 64, 64);
    ASSERT_TRUE(r) << r.detail;
    expect_round_trip(in, out);
  }
}

TEST(TileCodec, OddSizedTilesRoundTrip) {
  std::mt19937 rng(11);
  const TileLayers in = random_tile(rng, 7, 3, 0.6);
  std::vector<std::uint8_t> data;
  std::uint32_t crc = 0;
  ASSERT_TRUE(encode(in, data, crc));
  TileLayers out;
  ASSERT_TRUE(decode(data, crc, out));
  expect_round_trip(in, out);
}

TEST(TileCodec, TerrainTileRoundTripsAndCompressesEightfold) {
  std::mt19937 rng(3);
  const TileLayers in = terrain_tile(rng);
  std::vector<std::uint8_t> data;
  std::uint32_t crc = 0;
  ASSERT_TRUE(encode(in, data, crc));
  TileLayers out;
  ASSERT_TRUE(decode(data, crc, out, 64, 64));
  expect_round_trip(in, out);
  const double raw = 64.0 * 64.0 * 8.0;  // float32 elevation + variance
  EXPECT_GE(raw / static_cast<double>(data.size()), 8.0) << data.size() << " bytes";
}

TEST(TileCodec, QuantizersByHand) {
  EXPECT_EQ(variance_code(kVarMin), 0U);
  EXPECT_EQ(variance_code(2 * kVarMin), 16U);      // one octave = 16 codes
  EXPECT_EQ(variance_code(1e-12), 0U);             // clamped at the floor
  EXPECT_DOUBLE_EQ(variance_from_code(32), 4 * kVarMin);
  EXPECT_EQ(variance_code_max(), 850U);            // round(16 log2(1e16))
  EXPECT_EQ(age_code(1.26), 13U);
  EXPECT_EQ(age_code(1e9), kAgeCodeMax);
  EXPECT_DOUBLE_EQ(age_from_code(600), 60.0);
}

TEST(TileCodec, EncoderRejectsBadLayers) {
  TileLayers t;
  t.resize(4, 4);
  t.z.pop_back();
  std::vector<std::uint8_t> data;
  std::uint32_t crc = 0;
  EXPECT_EQ(encode(t, data, crc).error, Error::kBadInput);
  t.resize(4, 4);
  t.z[3] = 1.0F;
  t.variance[3] = -1.0F;
  EXPECT_EQ(encode(t, data, crc).error, Error::kBadInput);
  t.variance[3] = 1e-4F;
  t.z[3] = 3e6F;
  EXPECT_EQ(encode(t, data, crc).error, Error::kBadInput);
}

class Corrupt : public ::testing::Test {
 protected:
  void SetUp() override {
    std::mt19937 rng(5);
    tile_ = terrain_tile(rng);
    ASSERT_TRUE(encode(tile_, data_, crc_));
  }
  // Decodes `d` with a checksum recomputed over it (so the structural checks are reached).
  Result decode_resigned(const std::vector<std::uint8_t>& d) {
    TileLayers out;
    return decode(d, crc32c(d), out, 64, 64);
  }
  TileLayers tile_;
  std::vector<std::uint8_t> data_;
  std::uint32_t crc_ = 0;
};

TEST_F(Corrupt, FlippedBitFailsTheChecksum) {
  auto d = data_;
  d[d.size() / 2] ^= 0x10U;
  TileLayers out;
  const Result r = decode(d, crc_, out);
  EXPECT_EQ(r.error, Error::kBadChecksum);
  EXPECT_NE(r.detail.find("expected"), std::string::npos) << r.detail;
}

TEST_F(Corrupt, ShortBufferIsWrongSize) {
  const std::vector<std::uint8_t> d(data_.begin(), data_.begin() + 10);
  EXPECT_EQ(decode_resigned(d).error, Error::kWrongSize);
}

TEST_F(Corrupt, OtherDimensionsAreWrongSize) {
  TileLayers out;
  EXPECT_EQ(decode(data_, crc_, out, 32, 64).error, Error::kWrongSize);
}

TEST_F(Corrupt, MagicAndVersion) {
  auto d = data_;
  d[0] = 'X';
  EXPECT_EQ(decode_resigned(d).error, Error::kBadHeader);
  d = data_;
  d[4] = 3;  // the decoder knows 1 and 2
  EXPECT_EQ(decode_resigned(d).error, Error::kBadVersion);
}

TEST_F(Corrupt, ObservedCountMismatch) {
  auto d = data_;
  d[16] = static_cast<std::uint8_t>(d[16] + 1);  // observed count + 1
  EXPECT_EQ(decode_resigned(d).error, Error::kCellCountMismatch);
}

TEST_F(Corrupt, TruncatedFrame) {
  auto d = data_;
  d.resize(d.size() - 5);
  EXPECT_EQ(decode_resigned(d).error, Error::kTruncatedFrame);
  d = data_;
  d.push_back(0);  // trailing garbage after the frame
  EXPECT_EQ(decode_resigned(d).error, Error::kTruncatedFrame);
}

TEST_F(Corrupt, VarianceCodeOutOfRange) {
  TileLayers t;
  t.resize(2, 1);
  t.z[0] = 1.0F;
  t.variance[0] = 1e-4F;
  std::vector<std::uint8_t> d;
  std::uint32_t crc = 0;
  ASSERT_TRUE(encode(t, d, crc));
  // Hand-built body: mask 0b01, elevation residual 0, variance code step +4000 (> 850), age 0.
  std::vector<std::uint8_t> body{0x01, 0x00, 0xC0, 0x3E, 0x00};  // zigzag(4000) = 8000 = 0xC0 0x3E
  // A zstd frame holding the body as one raw block: magic, frame header descriptor 0x20
  // (single segment, 1-byte content size), content size 5, block header (last, raw, size 5).
  std::vector<std::uint8_t> frame{0x28, 0xB5, 0x2F, 0xFD, 0x20, 0x05, 0x29, 0x00, 0x00};
  frame.insert(frame.end(), body.begin(), body.end());
  std::vector<std::uint8_t> tile(d.begin(), d.begin() + kHeaderBytes);
  tile[20] = 5;  // raw_size
  tile[21] = tile[22] = tile[23] = 0;
  tile.insert(tile.end(), frame.begin(), frame.end());
  TileLayers out;
  const Result r = decode(tile, crc32c(tile), out, 2, 1);
  EXPECT_EQ(r.error, Error::kValueOutOfRange) << r.detail;
}

// A tile from a hand-built header and body; the body travels as one raw zstd block (magic,
// descriptor 0x20 = single segment with a 1-byte content size, block header last|raw|size).
std::vector<std::uint8_t> hand_tile(std::uint8_t version, std::uint8_t flags, std::uint16_t age_base,
                                    std::int32_t base_mm, std::uint32_t observed,
                                    const std::vector<std::uint8_t>& body) {
  std::vector<std::uint8_t> t{'D', 'Z', 'M', 'T', version, flags, 2, 0, 1, 0,
                              static_cast<std::uint8_t>(age_base), static_cast<std::uint8_t>(age_base >> 8)};
  for (int k = 0; k < 4; ++k) t.push_back(static_cast<std::uint8_t>(static_cast<std::uint32_t>(base_mm) >> (8 * k)));
  for (int k = 0; k < 4; ++k) t.push_back(static_cast<std::uint8_t>(observed >> (8 * k)));
  const auto size = static_cast<std::uint32_t>(body.size());
  for (int k = 0; k < 4; ++k) t.push_back(static_cast<std::uint8_t>(size >> (8 * k)));
  const std::uint32_t block = (size << 3) | 1U;
  const std::vector<std::uint8_t> frame{0x28, 0xB5, 0x2F, 0xFD, 0x20, static_cast<std::uint8_t>(size),
                                        static_cast<std::uint8_t>(block), static_cast<std::uint8_t>(block >> 8),
                                        static_cast<std::uint8_t>(block >> 16)};
  t.insert(t.end(), frame.begin(), frame.end());
  t.insert(t.end(), body.begin(), body.end());
  return t;
}

TEST(TileCodecVersions, Version1TilesStillDecode) {
  // 2×1 tile, cell 0 observed at 1.000 m: mask, elevation residual 0, variance code 319
  // (zigzag 638 = 0xFE 0x04), age code 0.
  const auto t = hand_tile(1, 0, 0, 1000, 1, {0x01, 0x00, 0xFE, 0x04, 0x00});
  TileLayers out;
  const Result r = decode(t, crc32c(t), out, 2, 1);
  ASSERT_TRUE(r) << r.detail;
  EXPECT_FLOAT_EQ(out.z[0], 1.0F);
  EXPECT_TRUE(std::isnan(out.z[1]));
  EXPECT_NEAR(double{out.variance[0]} / variance_from_code(319), 1.0, 1e-6);
  EXPECT_EQ(out.age[0], 0.0F);
  // v1 has no predictor choice or age base: non-zero flags/reserved are rejected.
  const auto bad = hand_tile(1, 1, 0, 1000, 1, {0x01, 0x00, 0xFE, 0x04, 0x00});
  EXPECT_EQ(decode(bad, crc32c(bad), out).error, Error::kBadHeader);
}

TEST(TileCodecVersions, Version2AgeRunsAndPredictorChecked) {
  // Same cell in v2: variance code 319 against prediction 0, age stream = one final run of 1
  // zero residual, age base 12 (1.2 s).
  auto t = hand_tile(2, 0, 12, 1000, 1, {0x01, 0x00, 0xFE, 0x04, 0x01});
  TileLayers out;
  Result r = decode(t, crc32c(t), out, 2, 1);
  ASSERT_TRUE(r) << r.detail;
  EXPECT_FLOAT_EQ(out.z[0], 1.0F);
  EXPECT_NEAR(out.age[0], 1.2F, 1e-6F);
  // A run covering more cells than observed.
  t = hand_tile(2, 0, 12, 1000, 1, {0x01, 0x00, 0xFE, 0x04, 0x02});
  r = decode(t, crc32c(t), out, 2, 1);
  EXPECT_EQ(r.error, Error::kCellCountMismatch) << r.detail;
  EXPECT_NE(r.detail.find("age runs"), std::string::npos) << r.detail;
  // A non-zero age residual that lands above the saturation code: base 65535, residual +1.
  t = hand_tile(2, 0, 65535, 1000, 1, {0x01, 0x00, 0xFE, 0x04, 0x00, 0x00, 0x00});
  r = decode(t, crc32c(t), out, 2, 1);
  EXPECT_EQ(r.error, Error::kValueOutOfRange) << r.detail;
  // An elevation predictor this decoder does not know.
  t = hand_tile(2, 3, 12, 1000, 1, {0x01, 0x00, 0xFE, 0x04, 0x01});
  r = decode(t, crc32c(t), out, 2, 1);
  EXPECT_EQ(r.error, Error::kBadHeader) << r.detail;
  EXPECT_NE(r.detail.find("predictor"), std::string::npos) << r.detail;
}

// Each of the three elevation predictors is chosen where it fits, and round-trips.
TEST(TileCodec, PredictorChosenPerTileAndRoundTrips) {
  std::mt19937 rng(21);
  std::normal_distribution<double> noise(0.0, 0.004);
  auto plane = [&](double gx, double gy, double sigma) {
    TileLayers t;
    t.resize(64, 64);
    for (int iy = 0; iy < 64; ++iy) {
      for (int ix = 0; ix < 64; ++ix) {
        const auto i = static_cast<std::size_t>(iy * 64 + ix);
        t.z[i] = static_cast<float>(5.0 + gx * 0.2 * ix + gy * 0.2 * iy + sigma * noise(rng));
        t.variance[i] = 1e-4F;
        t.age[i] = 2.0F;
      }
    }
    return t;
  };
  struct Case {
    double gx, gy, sigma;
    std::uint8_t kind;
  };
  // Noisy slope along x: the row below averages the noise; along y: the two cells to the
  // left; a steep diagonal plane without noise: only the plane-exact predictor is exact.
  for (const Case& c : {Case{0.05, 0.0, 1.0, 1}, Case{0.0, 0.05, 1.0, 2}, Case{0.3, 0.4, 0.0, 0}}) {
    const TileLayers in = plane(c.gx, c.gy, c.sigma);
    std::vector<std::uint8_t> data;
    std::uint32_t crc = 0;
    ASSERT_TRUE(encode(in, data, crc));
    EXPECT_EQ(data[5], c.kind) << c.gx << " " << c.gy;
    TileLayers out;
    ASSERT_TRUE(decode(data, crc, out, 64, 64));
    expect_round_trip(in, out);
  }
}

TEST(TileCodec, SaturatedAgesAboveTheTileBaseRoundTrip) {
  std::mt19937 rng(4);
  TileLayers in = random_tile(rng, 16, 16, 0.7);
  for (std::size_t i = 0; i < in.cells(); ++i) in.age[i] = static_cast<float>(7000.0 + static_cast<double>(i % 3));
  in.age[5] = 6553.3F;  // just below saturation: the base is one code below the rest
  std::vector<std::uint8_t> data;
  std::uint32_t crc = 0;
  ASSERT_TRUE(encode(in, data, crc));
  TileLayers out;
  ASSERT_TRUE(decode(data, crc, out));
  expect_round_trip(in, out);
}

TEST_F(Corrupt, RandomAndMutatedBuffersNeverCrash) {
  std::mt19937 rng(1234);
  std::uniform_int_distribution<int> byte(0, 255);
  int accepted = 0;
  for (int iter = 0; iter < 3000; ++iter) {
    std::vector<std::uint8_t> d;
    if (iter % 3 == 0) {
      d.resize(static_cast<std::size_t>(byte(rng)) * 4);
      for (auto& b : d) b = static_cast<std::uint8_t>(byte(rng));
      if (d.size() >= 4 && iter % 2 == 0) {  // give it the right magic now and then
        d[0] = 'D'; d[1] = 'Z'; d[2] = 'M'; d[3] = 'T';
      }
    } else {
      d = data_;
      const int flips = 1 + iter % 8;
      for (int k = 0; k < flips; ++k) {
        d[static_cast<std::size_t>(rng() % d.size())] = static_cast<std::uint8_t>(byte(rng));
      }
      if (iter % 5 == 0) d.resize(rng() % d.size());
    }
    TileLayers out;
    const Result r = decode(d, crc32c(d), out);
    if (r) {
      ++accepted;
      ASSERT_EQ(out.z.size(), out.cells());
    } else {
      EXPECT_NE(r.error, Error::kNone);
      EXPECT_FALSE(r.detail.empty());
    }
  }
  EXPECT_LT(accepted, 3000);
}

}  // namespace
}  // namespace dozer::maptile
