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
//   variance  code = round(K · log2(var / kVarMin)), var clamped to [kVarMin, kVarMax] =
//             [1e-10, 1e6] m², K codes per octave recorded in each v3 tile (EncodeOptions,
//             default 16): relative error ≤ 2^(1/(2K)) − 1, i.e. 2.2 % for K = 16 (1.1 % in σ),
//             4.4 % for K = 8 (2.2 % in σ). Versions 1 and 2 always use K = 16.
//   age       code = round(age / 0.1 s), saturating at 65535 (≥ 6553.5 s reads back as 6553.5 s).
//
// Coding, version 3 (what encode() writes by default): one adaptive binary range-coded stream
// (range_coder.hpp) with context modelling, in two passes over the cells, row by row:
//   1. presence bitmap, each bit in the context of its 8 causal neighbours W, S, SW, SE, WW,
//      SS, SWW, SEE (outside the tile = unobserved);
//   2. per observed cell: age code against the median of W, S, SW, SE, WW or against the
//      tile's base (flat; chosen per tile); variance code against a 12-tap linear predictor;
//      elevation [mm] against a second 12-tap predictor.
//      The taps are W, S, SW, SE, WW, SS, SWW, SEE, SSW, SSE, SSS, WWW with weights in 1/64
//      (int8) chosen per tile by the encoder (least squares on the tile constrained to sum to
//      1, or a fixed preset when that costs less), coded at the start of the stream after the
//      age predictor's bit. Each residual is binarized (zero flag,
//      sign, Exp-Golomb class in unary, the class's top mantissa bit context-coded, the rest
//      direct) with contexts: age — observed 8-neighbours (all of them: the bitmap is known)
//      and whether W and S had an age residual; variance — the cell's age residual magnitude;
//      elevation — the summed magnitude of the elevation residuals of W, S, SW, SE, WW. A cell whose age residual is not zero (updated at another time than
//      its neighbours, typically fewer hits) enters the variance predictor's grid with its
//      prediction instead of its code, so it does not pull its neighbours' predictions.
//   Unobserved cells take their prediction in every layer, so every predictor is defined
//   everywhere; rows below and columns beside the tile are padded from its edge cells.
// Versions 1 and 2 (zstd; see docs/mapping.md) are still decoded, for stores written before;
// version 2 can still be written (EncodeOptions::version = 2).
//
// Wire layout of `data` (little-endian), a 24-byte header common to all versions:
//   "DZMT" | version u8 | v1/v2: z predictor u8, v3: variance codes per octave u8 (8 or 16) |
//   cells_x u16 | cells_y u16 | age_base u16 (v1: 0) | base_mm i32 | observed u32 |
//   v1/v2: raw_size u32, v3: reserved u32 (0)
// then v1/v2: the zstd frame of the raw_size-byte body; v3: the range-coded stream (weights,
// bitmap, cells) to the end of `data`. The CRC-32C over all of
// `data` travels beside it (MapTile.checksum).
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
inline constexpr double kVarCodesPerOctave = 16.0;  // default, and always in v1/v2
inline constexpr double kAgeStep = 0.1;            // [s]
inline constexpr std::uint32_t kAgeCodeMax = 65535;
inline constexpr std::size_t kHeaderBytes = 24;  // the header of every version
inline constexpr std::uint8_t kVersion = 3;  // encoder writes 3 by default, decoder reads 1, 2, 3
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
  kBadHeader,          // magic wrong, unknown z predictor or codes per octave, reserved not zero, zero or too many cells
  kBadVersion,         // a version this decoder does not know
  kCellCountMismatch,  // observed count or body size inconsistent with the cells
  kTruncatedFrame,     // zstd frame / range-coded stream truncated, corrupt, or with bytes left over
  kValueOutOfRange,    // a decoded code outside its range (variance code, elevation overflow)
  kBadInput,           // encode only: sizes of the layers differ from cells_x·cells_y, bad value
};
std::string_view to_string(Error e);

struct Result {
  Error error = Error::kNone;
  std::string detail;  // one line with the offending numbers, empty when ok
  explicit operator bool() const { return error == Error::kNone; }
};

// Where the bytes of one encoded tile went, per stream (bitmap, elevation, variance, age).
// v2: before zstd (raw) and inside the zstd frame (each stream ends its own block).
// v3: raw = the number of binary decisions coded for the stream, compressed = its information
// content −Σ log2 p [bytes] (the streams share one range-coded stream; their sum is its size
// within a few bytes). For benchmarks.
struct EncodeStats {
  std::size_t raw[4] = {};
  double compressed[4] = {};
  std::size_t header = 0;     // [bytes] fixed header
  double header_coded = 0.0;  // [bytes] v3: the predictor weights inside the range-coded stream
  std::uint8_t z_predictor = 0;  // v2: predictor id; v3: 0 = least squares, else preset id
  std::uint8_t var_predictor = 0;  // v3: 0 = least squares, else preset id
  std::uint8_t age_predictor = 0;  // v3: 0 = median of W, S, SW, SE, WW; 1 = flat (the base)
};

struct EncodeOptions {
  std::uint8_t version = kVersion;       // 2 or 3
  std::uint8_t var_codes_per_octave = 16;  // v3: 8 or 16 (v2: must be 16)
  int zstd_level = kDefaultZstdLevel;    // v2 only
};

// Encodes `tile` into `data` (replaced) and its CRC-32C into `checksum`. Fails with kBadInput
// when a layer's size is not cells_x·cells_y, a dimension is 0, an observed z is out of range,
// an observed variance/age is negative or NaN, or the options are not supported. `stats`, when
// given, receives the sizes.
Result encode(const TileLayers& tile, std::vector<std::uint8_t>& data, std::uint32_t& checksum,
              const EncodeOptions& options, EncodeStats* stats = nullptr);
// The default format (version 3, 16 codes per octave). `zstd_level` is kept for callers of
// the version-2 API; version 3 has no zstd stage and ignores it.
Result encode(const TileLayers& tile, std::vector<std::uint8_t>& data, std::uint32_t& checksum,
              int zstd_level = kDefaultZstdLevel, EncodeStats* stats = nullptr);

// Decodes `data` after checking `checksum` and, when expected_x/expected_y are non-zero, that
// the header's dimensions match them. `out` is only meaningful when the result is ok.
Result decode(std::span<const std::uint8_t> data, std::uint32_t checksum, TileLayers& out,
              std::uint16_t expected_x = 0, std::uint16_t expected_y = 0);

// The variance and age quantizers (exposed for tests and docs); codes_per_octave 8 or 16.
std::uint32_t variance_code(double variance, unsigned codes_per_octave = 16);
double variance_from_code(std::uint32_t code, unsigned codes_per_octave = 16);
std::uint32_t variance_code_max(unsigned codes_per_octave = 16);
std::uint32_t age_code(double age);
double age_from_code(std::uint32_t code);

}  // namespace dozer::maptile
