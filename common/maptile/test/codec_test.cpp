#include "dozer/maptile/codec.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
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

void expect_round_trip(const TileLayers& in, const TileLayers& out, unsigned codes_per_octave = 16) {
  // Half a code step in log2: 2^(1/(2K)) − 1 (2.19 % at K = 16, 4.43 % at K = 8), plus float.
  const double var_tol = std::exp2(0.5 / codes_per_octave) - 1.0 + 1e-4;
  ASSERT_EQ(out.cells_x, in.cells_x);
  ASSERT_EQ(out.cells_y, in.cells_y);
  for (std::size_t i = 0; i < in.cells(); ++i) {
    if (std::isnan(in.z[i])) {
      EXPECT_TRUE(std::isnan(out.z[i])) << i;
      continue;
    }
    // 0.5 mm quantization plus float32 rounding of values up to 150 m (~8 µm)
    EXPECT_NEAR(out.z[i], in.z[i], 0.5e-3 + 2e-5) << i;
    const double v = std::clamp(static_cast<double>(in.variance[i]), kVarMin, kVarMax);
    EXPECT_NEAR(static_cast<double>(out.variance[i]) / v, 1.0, var_tol) << i;
    EXPECT_NEAR(out.age[i], std::min(static_cast<double>(in.age[i]), 6553.5), 0.05 + 1e-3) << i;
  }
}

// The formats the encoder writes: default (v3, 16 codes/octave), v3 at 8, v2.
const EncodeOptions kFormats[] = {EncodeOptions{}, EncodeOptions{.version = 3, .var_codes_per_octave = 8},
                                  EncodeOptions{.version = 2}};

// Encodes with `opt`, checks the header's version and precision, decodes, compares.
void round_trip(const TileLayers& in, const EncodeOptions& opt, std::size_t* size = nullptr) {
  std::vector<std::uint8_t> data;
  std::uint32_t crc = 0;
  const Result e = encode(in, data, crc, opt);
  ASSERT_TRUE(e) << e.detail;
  ASSERT_GE(data.size(), kHeaderBytes);
  EXPECT_EQ(data[4], opt.version);
  if (opt.version == 3) {
    EXPECT_EQ(data[5], opt.var_codes_per_octave);
  }
  TileLayers out;
  const Result r = decode(data, crc, out, in.cells_x, in.cells_y);
  ASSERT_TRUE(r) << to_string(r.error) << ": " << r.detail;
  expect_round_trip(in, out, opt.var_codes_per_octave);
  if (size != nullptr) *size = data.size();
}

TEST(TileCodec, RandomTilesRoundTripWithinQuantization) {
  for (const EncodeOptions& opt : kFormats) {
    std::mt19937 rng(7);
    for (double p : {0.0, 0.1, 0.5, 0.9, 1.0}) {
      SCOPED_TRACE(testing::Message() << "v" << int{opt.version} << "/" << int{opt.var_codes_per_octave} << " p " << p);
      round_trip(random_tile(rng, 64, 64, p), opt);
    }
  }
}

TEST(TileCodec, DefaultFormatIsVersion3AtSixteenCodesPerOctave) {
  std::mt19937 rng(8);
  const TileLayers in = terrain_tile(rng);
  std::vector<std::uint8_t> data;
  std::uint32_t crc = 0;
  ASSERT_TRUE(encode(in, data, crc));
  EXPECT_EQ(data[4], 3);
  EXPECT_EQ(data[5], 16);
  EXPECT_EQ(kVersion, 3);
}

// Tiles at the edges of what the format holds, in every format.
TEST(TileCodec, EdgeCaseTilesRoundTrip) {
  std::vector<TileLayers> tiles;
  TileLayers t;
  t.resize(64, 64);  // nothing observed
  tiles.push_back(t);
  for (std::size_t i = 0; i < t.cells(); ++i) {  // every cell the same
    t.z[i] = 3.25F;
    t.variance[i] = 2.5e-5F;
    t.age[i] = 0.7F;
  }
  tiles.push_back(t);
  t.resize(16, 16);  // extremes: ±2·10⁶ m side by side, variances beyond both clamps, huge ages
  for (std::size_t i = 0; i < t.cells(); ++i) {
    t.z[i] = i % 2 == 0 ? -2e6F : 2e6F;
    t.variance[i] = i % 3 == 0 ? 0.0F : (i % 3 == 1 ? 1e12F : 1e-10F);
    t.age[i] = i % 5 == 0 ? 1e9F : static_cast<float>(i);
  }
  tiles.push_back(t);
  t.resize(1, 1);  // one cell
  t.z[0] = -7.5F;
  t.variance[0] = 1e-3F;
  t.age[0] = 6553.4F;
  tiles.push_back(t);
  std::mt19937 rng(17);
  tiles.push_back(random_tile(rng, 1, 50, 0.8));   // one column
  tiles.push_back(random_tile(rng, 50, 1, 0.8));   // one row
  tiles.push_back(random_tile(rng, 2, 3, 1.0));    // narrower than the taps
  tiles.push_back(random_tile(rng, 300, 200, 0.3));
  // Partially observed terrain: a corner, scattered holes, and a band never seen.
  TileLayers part = terrain_tile(rng);
  std::bernoulli_distribution hole(0.3);
  for (std::size_t i = 0; i < part.cells(); ++i) {
    if (hole(rng) || (i / 64 > 20 && i / 64 < 30)) part.z[i] = std::numeric_limits<float>::quiet_NaN();
  }
  tiles.push_back(part);
  for (const EncodeOptions& opt : kFormats) {
    for (std::size_t k = 0; k < tiles.size(); ++k) {
      SCOPED_TRACE(testing::Message() << "v" << int{opt.version} << "/" << int{opt.var_codes_per_octave} << " tile " << k);
      round_trip(tiles[k], opt);
    }
  }
}

// On terrain the context-modelled v3 is smaller than v2, and 8 codes per octave smaller again.
TEST(TileCodec, Version3SmallerThanVersion2OnTerrain) {
  std::mt19937 rng(12);
  const TileLayers in = terrain_tile(rng);
  std::size_t v3 = 0, v3_8 = 0, v2 = 0;
  round_trip(in, kFormats[0], &v3);
  round_trip(in, kFormats[1], &v3_8);
  round_trip(in, kFormats[2], &v2);
  EXPECT_LT(v3, v2);
  EXPECT_LT(v3_8, v3);
}

// v3 chooses its age predictor per tile: flat where nearly every cell has the base age and a
// few stragglers are older, the median where ages sweep across the tile (a moving machine).
TEST(TileCodec, Version3AgePredictorChosenPerTile) {
  std::mt19937 rng(44);
  TileLayers in = terrain_tile(rng);
  for (std::size_t i = 0; i < in.cells(); ++i) in.age[i] = i % 17 == 0 ? 1.0F + 0.1F * static_cast<float>(i % 13) : 1.0F;
  std::vector<std::uint8_t> data;
  std::uint32_t crc = 0;
  EncodeStats st;
  ASSERT_TRUE(encode(in, data, crc, EncodeOptions{}, &st));
  EXPECT_EQ(st.age_predictor, 1);
  TileLayers out;
  ASSERT_TRUE(decode(data, crc, out));
  expect_round_trip(in, out);
  for (std::size_t i = 0; i < in.cells(); ++i) in.age[i] = 0.1F * static_cast<float>(i % 64 + (i / 64) / 8);
  ASSERT_TRUE(encode(in, data, crc, EncodeOptions{}, &st));
  EXPECT_EQ(st.age_predictor, 0);
  ASSERT_TRUE(decode(data, crc, out));
  expect_round_trip(in, out);
  // The stream-size shares add up to the data size within the range coder's flush.
  double sum = static_cast<double>(st.header) + st.header_coded;
  for (double b : st.compressed) sum += b;
  EXPECT_NEAR(sum, static_cast<double>(data.size()), 6.0);
}

TEST(TileCodec, EncoderRejectsUnsupportedOptions) {
  std::mt19937 rng(2);
  const TileLayers in = random_tile(rng, 8, 8, 0.5);
  std::vector<std::uint8_t> data;
  std::uint32_t crc = 0;
  Result r = encode(in, data, crc, EncodeOptions{.version = 3, .var_codes_per_octave = 12});
  EXPECT_EQ(r.error, Error::kBadInput);
  EXPECT_NE(r.detail.find("12"), std::string::npos) << r.detail;
  EXPECT_EQ(encode(in, data, crc, EncodeOptions{.version = 2, .var_codes_per_octave = 8}).error, Error::kBadInput);
  EXPECT_EQ(encode(in, data, crc, EncodeOptions{.version = 1}).error, Error::kBadInput);
  EXPECT_EQ(encode(in, data, crc, EncodeOptions{.version = 4}).error, Error::kBadInput);
}

TEST(TileCodec, OddSizedTilesRoundTrip) {
  for (const EncodeOptions& opt : kFormats) {
    std::mt19937 rng(11);
    round_trip(random_tile(rng, 7, 3, 0.6), opt);
  }
}

TEST(TileCodec, TerrainTileRoundTripsAndCompressesEightfold) {
  std::mt19937 rng(3);
  const TileLayers in = terrain_tile(rng);
  std::size_t size = 0;
  round_trip(in, EncodeOptions{}, &size);
  const double raw = 64.0 * 64.0 * 8.0;  // float32 elevation + variance
  EXPECT_GE(raw / static_cast<double>(size), 8.0) << size << " bytes";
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
  // 8 codes per octave: half the codes, one octave = 8.
  EXPECT_EQ(variance_code(2 * kVarMin, 8), 8U);
  EXPECT_DOUBLE_EQ(variance_from_code(16, 8), 4 * kVarMin);
  EXPECT_EQ(variance_code_max(8), 425U);  // round(8 log2(1e16)) = round(425.2)
  EXPECT_EQ(variance_code(3e-5, 8), 146U);  // 8 log2(3e5) = 145.56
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
  d[4] = 4;  // the decoder knows 1, 2 and 3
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
  ASSERT_TRUE(encode(t, d, crc, EncodeOptions{.version = 2}));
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
  EXPECT_NEAR(static_cast<double>(out.variance[0]) / variance_from_code(319), 1.0, 1e-6);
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

// Version 2: each of the three elevation predictors is chosen where it fits, and round-trips.
TEST(TileCodecVersions, Version2PredictorChosenPerTileAndRoundTrips) {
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
    ASSERT_TRUE(encode(in, data, crc, EncodeOptions{.version = 2}));
    EXPECT_EQ(data[4], 2);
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

// Random buffers and mutations (byte changes, truncations) of an encoded tile, each with its
// checksum recomputed so that the structural checks are reached: never a crash or an
// out-of-bounds read (run under the sanitizer preset too), and a rejection always says why.
void fuzz(const std::vector<std::uint8_t>& good, int iterations, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> byte(0, 255);
  int accepted = 0;
  for (int iter = 0; iter < iterations; ++iter) {
    std::vector<std::uint8_t> d;
    if (iter % 3 == 0) {
      d.resize(static_cast<std::size_t>(byte(rng)) * 4);
      for (auto& b : d) b = static_cast<std::uint8_t>(byte(rng));
      if (d.size() >= 6 && iter % 2 == 0) {  // give it the right magic and a known version now and then
        d[0] = 'D'; d[1] = 'Z'; d[2] = 'M'; d[3] = 'T';
        d[4] = static_cast<std::uint8_t>(1 + iter % 3);
        if (d[4] == 3) d[5] = iter % 4 == 0 ? 8 : 16;
      }
    } else {
      d = good;
      const int flips = 1 + iter % 8;
      for (int k = 0; k < flips; ++k) {
        // Half of the changes inside the first 48 bytes (header, weights), half anywhere.
        const std::size_t at = k % 2 == 0 ? rng() % std::min<std::size_t>(d.size(), 48) : rng() % d.size();
        d[at] = static_cast<std::uint8_t>(byte(rng));
      }
      if (iter % 5 == 0) d.resize(rng() % d.size());
      if (iter % 7 == 0) d.push_back(static_cast<std::uint8_t>(byte(rng)));
    }
    TileLayers out;
    const Result r = decode(d, crc32c(d), out);
    if (r) {
      ++accepted;
      ASSERT_EQ(out.z.size(), out.cells());
      ASSERT_EQ(out.variance.size(), out.cells());
      ASSERT_EQ(out.age.size(), out.cells());
    } else {
      EXPECT_NE(r.error, Error::kNone);
      EXPECT_FALSE(r.detail.empty()) << to_string(r.error);
    }
  }
  EXPECT_LT(accepted, iterations);
}

TEST_F(Corrupt, RandomAndMutatedBuffersNeverCrash) {
  ASSERT_EQ(data_[4], 3);
  fuzz(data_, 3000, 1234);
}

TEST_F(Corrupt, RandomAndMutatedBuffersNeverCrashOtherFormats) {
  for (const EncodeOptions& opt : {kFormats[1], kFormats[2]}) {
    std::vector<std::uint8_t> d;
    std::uint32_t crc = 0;
    ASSERT_TRUE(encode(tile_, d, crc, opt));
    fuzz(d, 1000, 99U + opt.version);
  }
}

TEST_F(Corrupt, Version3HeaderChecks) {
  ASSERT_EQ(data_[4], 3);
  auto d = data_;
  d[5] = 12;  // codes per octave
  Result r = decode_resigned(d);
  EXPECT_EQ(r.error, Error::kBadHeader);
  EXPECT_NE(r.detail.find("codes per octave"), std::string::npos) << r.detail;
  d = data_;
  d[22] = 1;  // reserved
  EXPECT_EQ(decode_resigned(d).error, Error::kBadHeader);
  d = data_;
  d.resize(kHeaderBytes - 1);
  EXPECT_EQ(decode_resigned(d).error, Error::kWrongSize);
  d = data_;
  d[kHeaderBytes] = 1;  // the range coder's first byte is always 0
  r = decode_resigned(d);
  EXPECT_NE(r.error, Error::kNone);
  d = data_;
  d[19] = 0x7F;  // observed count far above the cells
  EXPECT_EQ(decode_resigned(d).error, Error::kCellCountMismatch);
}

// Header fields that disagree with the stream show up as decoded values out of range.
TEST(TileCodecVersions, Version3ValuesOutOfRangeAreRejected) {
  std::mt19937 rng(31);
  const TileLayers in = random_tile(rng, 16, 16, 0.8);  // variances up to 1e5.9 m²: codes > 425
  std::vector<std::uint8_t> data;
  std::uint32_t crc = 0;
  ASSERT_TRUE(encode(in, data, crc));
  auto resigned = [](const std::vector<std::uint8_t>& d) {
    TileLayers out;
    return decode(d, crc32c(d), out);
  };
  // base_mm raised to 1.9999·10⁹ mm: the tile spans ≈ 200 m, so elevations beyond 2·10⁶ m.
  auto d = data;
  const std::uint32_t base = 1'999'900'000U;
  for (int k = 0; k < 4; ++k) d[12 + static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(base >> (8 * k));
  Result r = resigned(d);
  EXPECT_EQ(r.error, Error::kValueOutOfRange) << r.detail;
  EXPECT_NE(r.detail.find("elevation"), std::string::npos) << r.detail;
  // 8 codes per octave claimed for codes of 16: variance codes above 425.
  d = data;
  d[5] = 8;
  r = resigned(d);
  EXPECT_EQ(r.error, Error::kValueOutOfRange) << r.detail;
  EXPECT_NE(r.detail.find("variance"), std::string::npos) << r.detail;
  // age_base at the saturation code: any age above it is out of range.
  d = data;
  d[10] = d[11] = 0xFF;
  r = resigned(d);
  EXPECT_EQ(r.error, Error::kValueOutOfRange) << r.detail;
  EXPECT_NE(r.detail.find("age"), std::string::npos) << r.detail;
}

TEST_F(Corrupt, Version3StreamEndsExactly) {
  auto d = data_;
  d.pop_back();
  Result r = decode_resigned(d);
  EXPECT_EQ(r.error, Error::kTruncatedFrame) << r.detail;
  d = data_;
  d.push_back(0);
  r = decode_resigned(d);
  EXPECT_EQ(r.error, Error::kTruncatedFrame) << r.detail;
  EXPECT_NE(r.detail.find("after"), std::string::npos) << r.detail;
  d = data_;
  d.resize(kHeaderBytes);  // no stream at all
  EXPECT_EQ(decode_resigned(d).error, Error::kTruncatedFrame);
}

}  // namespace
}  // namespace dozer::maptile
