// dozer::maptile — the compressed cell layers of one elevation-map tile
// (dozer_msgs::msg::MapTile ENCODING_Q_DELTA_ZSTD; docs/mapping.md §Tile codec).
//
// A tile is cells_x × cells_y cells, row-major with x fastest (cell (ix, iy) at iy·cells_x + ix),
// each holding elevation z [m] in I, variance [m²] of z and age [s] since its last update; a cell
// never observed has z = NaN (variance and age are then ignored).
//
// Quantization (what a round trip preserves):
//   z         q = round(z·1000) − base_mm, base_mm = round(1000·min observed z): |Δz| ≤ 0.5 mm;
//             |z| ≤ 2·10⁶ m.
//   variance  code = round(kVarCodesPerOctave · log2(var / kVarMin)), var clamped to
//             [kVarMin, kVarMax] = [1e-10, 1e6] m²: relative error ≤ 2^(1/32) − 1 ≈ 2.2 % (1.1 % in σ).
//   age       code = round(age / 0.1 s), saturating at 65535 (≥ 6553.5 s reads back as 6553.5 s).
// Coding (version 2, what encode() writes): four streams, all zigzag LEB128 varints after the
// bitmap, scanned row by row; an unobserved cell takes its prediction so that every predictor
// is defined everywhere:
//   1. presence bitmap, bit i = cell i observed;
//   2. elevation residuals [mm] against one of three predictors, chosen per tile (flags byte)
//      as the cheapest on the tile's fully observed interior:
//      0 plane-exact W + (SE − SW)/2, 1 row below (SW + 2S + SE)/4, 2 row left (W + WW)/2;
//   3. variance codes against the median of W, S, SW, SE, WW;
//   4. age codes − age_base (the tile's smallest) against the same median, as
//      (run of zero residuals, non-zero residual) pairs and a final run.
// The streams go into one zstd frame with a flush after each, so each gets its own block and
// entropy tables. Version 1 (planar elevation predictor, variance/age as differences to the
// previous observed cell, one block) is still decoded, for stores written before.
// Wire layout of `data` (little-endian): a 24-byte header
//   "DZMT" | version u8 (2) | z predictor u8 (v1: 0) | cells_x u16 | cells_y u16 |
//   age_base u16 (v1: 0) | base_mm i32 | observed u32 | raw_size u32
// followed by the zstd frame of the raw_size-byte body. The CRC-32C over all of `data` travels
// beside it (MapTile.checksum).
//
// decode() never trusts its input: any byte string gives either a tile or an error naming why.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace dozer::maptile {

inline constexpr double kVarMin = 1e-10;           // [m²]
inline constexpr double kVarMax = 1e6;             // [m²]
inline constexpr double kVarCodesPerOctave = 16.0;
inline constexpr double kAgeStep = 0.1;            // [s]
inline constexpr std::uint32_t kAgeCodeMax = 65535;
inline constexpr std::size_t kHeaderBytes = 24;
inline constexpr std::uint8_t kVersion = 2;  // encoder writes 2, decoder reads 1 and 2
inline constexpr std::size_t kMaxCells = 1U << 20;
// zstd level when the caller gives none: on mapped tiles level 1 is both smaller and faster
// than 3 (the streams are short and noise-like; docs/mapping.md §Tile codec).
inline constexpr int kDefaultZstdLevel = 1;

// Decoded or to-be-encoded layers of one tile.
struct TileLayers {
  std::uint16_t cells_x = 0;
  std::uint16_t cells_y = 0;
  std::vector<float> z;         // [m] NaN = never observed
  std::vector<float> variance;  // [m²]
  std::vector<float> age;       // [s] since the last update

  void resize(std::uint16_t nx, std::uint16_t ny);  // all cells unobserved
  std::size_t cells() const { return static_cast<std::size_t>(cells_x) * cells_y; }
};

enum class Error {
  kNone,
  kBadChecksum,        // CRC-32C of data differs from the checksum given
  kWrongSize,          // shorter than the header, or dimensions differ from the expected ones
  kBadHeader,          // magic wrong, unknown z predictor, v1 flags/reserved not zero, zero or too many cells
  kBadVersion,         // a version this decoder does not know
  kCellCountMismatch,  // observed count or body size inconsistent with the cells
  kTruncatedFrame,     // zstd frame truncated, corrupt, or of another size than raw_size
  kValueOutOfRange,    // a decoded code outside its range (variance code, elevation overflow)
  kBadInput,           // encode only: sizes of the layers differ from cells_x·cells_y, bad value
};
std::string_view to_string(Error e);

struct Result {
  Error error = Error::kNone;
  std::string detail;  // one line with the offending numbers, empty when ok
  explicit operator bool() const { return error == Error::kNone; }
};

// Where the bytes of one encoded tile went, per stream (bitmap, elevation, variance, age):
// before zstd and inside the zstd frame (each stream ends its own block). For benchmarks.
struct EncodeStats {
  std::size_t raw[4] = {};
  std::size_t compressed[4] = {};
  std::uint8_t z_predictor = 0;
};

// Encodes `tile` into `data` (replaced) and its CRC-32C into `checksum`. Fails with kBadInput
// when a layer's size is not cells_x·cells_y, a dimension is 0, an observed z is out of range
// or an observed variance/age is negative or NaN. `stats`, when given, receives the sizes.
Result encode(const TileLayers& tile, std::vector<std::uint8_t>& data, std::uint32_t& checksum,
              int zstd_level = kDefaultZstdLevel, EncodeStats* stats = nullptr);

// Decodes `data` after checking `checksum` and, when expected_x/expected_y are non-zero, that
// the header's dimensions match them. `out` is only meaningful when the result is ok.
Result decode(std::span<const std::uint8_t> data, std::uint32_t checksum, TileLayers& out,
              std::uint16_t expected_x = 0, std::uint16_t expected_y = 0);

// The variance and age quantizers (exposed for tests and docs).
std::uint32_t variance_code(double variance);
double variance_from_code(std::uint32_t code);
std::uint32_t variance_code_max();
std::uint32_t age_code(double age);
double age_from_code(std::uint32_t code);

}  // namespace dozer::maptile
